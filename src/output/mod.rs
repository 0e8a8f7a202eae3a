//! What leaves the engine: results files (one [`sink`] owns each from open to finish), traces,
//! merges, summaries and figures.

pub mod batch;
pub mod compare;
pub mod csv;
pub mod damage;
pub mod error;
pub(crate) mod journal;
pub mod merge;
pub mod parquet;
pub mod plots;
pub(crate) mod provenance;
pub mod results;
pub mod schema;
pub mod search_file;
pub mod sink;
pub mod summary;
pub mod trace;

pub use error::OutputError;
pub use provenance::{comment, fields, CommentKind, Maker, RunRecord, COMMIT, VERSION};
