//! The sink's rules, on rows given typed: refusals, resume after a stop, keeping only some of
//! a resumed file's rows (a search's cut generation), and a whole file that a failure leaves
//! no trace of.

use super::*;
use crate::output::provenance::Maker;
use crate::output::schema::{Column, ColumnType};

fn schema() -> Vec<Column> {
    ["row", "control.kp", "status"]
        .iter()
        .zip([ColumnType::Int64, ColumnType::Float64, ColumnType::Name])
        .map(|(n, ty)| Column {
            name: n.to_string(),
            ty,
        })
        .collect()
}

fn tag(engine: &str) -> FileTag {
    FileTag {
        name: "t".into(),
        hash: "ab".into(),
        total: 10,
        start: 0,
        end: 10,
        maker: Maker::this_build(engine, "f64"),
        mixed: None,
        searches: None,
    }
}

fn layout(restore: bool) -> Layout {
    let mut l = Layout::of_rows(Contents::Rows, tag("cpu"), schema(), Durability::Resumable);
    l.restore = restore;
    l
}

fn rows(from: u64, n: u64) -> RowBatch {
    let mut b = RowBatch::new(&schema());
    for r in from..from + n {
        let (row, kp) = (r.to_string(), format!("{}", 0.5 * r as f64));
        b.push_cells([row.as_str(), &kp, "ok"]).unwrap();
    }
    b
}

/// Every row of a finished file, typed.
fn read_back(path: &Path) -> RowBatch {
    if crate::output::csv::is_parquet(path) {
        let mut all = RowBatch::new(&schema());
        for b in crate::output::results::ParquetBatches::open(path).unwrap() {
            let b = b.unwrap();
            all.append_rows(&b, 0..b.len());
        }
        all
    } else {
        crate::output::results::read_csv_batch(path).unwrap().0
    }
}

fn resume() -> Policy {
    Policy {
        resume: true,
        ..Policy::default()
    }
}

#[test]
fn a_stopped_file_resumes_to_the_rows_of_an_uninterrupted_one() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["r.csv", "r.parquet"] {
        let path = dir.path().join(name);
        let target = || Target::File(path.clone());
        let mut s = Sink::open(target(), layout(false), Policy::default()).unwrap();
        s.begin(0, Some("# run 1")).unwrap();
        s.write_batch(&rows(0, 4)).unwrap();
        s.stop().unwrap();
        // Refused without --resume, whichever way the rows were kept.
        let e = Sink::open(target(), layout(false), Policy::default())
            .err()
            .unwrap();
        assert!(matches!(e, OutputError::Refused(_)), "{name}: {e}");
        let mut s = Sink::open(target(), layout(false), resume()).unwrap();
        assert_eq!(s.done(), 4, "{name}");
        s.begin(4, Some("# run 2")).unwrap();
        s.write_batch(&rows(4, 6)).unwrap();
        let f = s.finish().unwrap();
        assert_eq!(f.rows, 6, "{name}");
        assert_eq!(f.comments.len(), 3, "{name}: identity and two records");
        assert_eq!(read_back(&path), rows(0, 10), "{name}");
    }
}

#[test]
fn a_resumed_file_keeps_only_the_rows_begin_keeps() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["e.csv", "e.parquet"] {
        let path = dir.path().join(name);
        let target = || Target::File(path.clone());
        let mut s = Sink::open(target(), layout(true), Policy::default()).unwrap();
        s.begin(0, Some("# run 1")).unwrap();
        for from in [0, 3, 6] {
            s.write_batch(&rows(from, 3)).unwrap();
        }
        s.stop().unwrap();
        let mut s = Sink::open(target(), layout(true), resume()).unwrap();
        assert_eq!(s.restored(), Some(&rows(0, 9)), "{name}: handed back typed");
        // Inside the second write's rows: they are written again up to the cut.
        s.begin(5, Some("# run 2")).unwrap();
        s.write_batch(&rows(5, 5)).unwrap();
        s.finish().unwrap();
        assert_eq!(read_back(&path), rows(0, 10), "{name}");
    }
}

#[test]
fn a_file_of_another_maker_is_continued_only_with_allow_mixed_and_records_it() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["m.csv", "m.parquet"] {
        let path = dir.path().join(name);
        let target = || Target::File(path.clone());
        let mut s = Sink::open(target(), layout(false), Policy::default()).unwrap();
        s.begin(0, None).unwrap();
        s.write_batch(&rows(0, 2)).unwrap();
        s.stop().unwrap();
        let mut gpu = layout(false);
        gpu.tag = tag("gpu");
        let e = Sink::open(target(), gpu.clone(), resume()).err().unwrap();
        assert!(
            matches!(e, OutputError::Refused(Refusal::OtherMaker { .. })),
            "{name}: {e}"
        );
        let policy = Policy {
            allow_mixed: true,
            ..resume()
        };
        let mut s = Sink::open(target(), gpu, policy).unwrap();
        s.begin(2, None).unwrap();
        s.write_batch(&rows(2, 8)).unwrap();
        let f = s.finish().unwrap();
        assert!(
            f.comments[0].contains("mixed=engine:cpu+gpu"),
            "{name}: {f:?}"
        );
        assert_eq!(read_back(&path), rows(0, 10), "{name}");
    }
}

#[test]
fn a_whole_file_is_there_complete_or_not_at_all() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["w.csv", "w.parquet"] {
        let path = dir.path().join(name);
        let whole = || Layout::of_rows(Contents::Rows, tag("cpu"), schema(), Durability::Whole);
        let mut s = Sink::open(Target::File(path.clone()), whole(), Policy::default()).unwrap();
        s.begin(0, None).unwrap();
        s.write_batch(&rows(0, 5)).unwrap();
        drop(s); // a failure on the way
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert!(left.is_empty(), "{name}: {left:?}");
        let mut s = Sink::open(Target::File(path.clone()), whole(), Policy::default()).unwrap();
        s.begin(0, None).unwrap();
        s.record("# run of a shard").unwrap();
        s.write_batch(&rows(0, 10)).unwrap();
        s.retag(&format!("{} holds=0..10", tag("cpu").line().trim_end()));
        let f = s.finish().unwrap();
        assert!(f.comments[0].ends_with("holds=0..10"), "{name}");
        assert_eq!(read_back(&path), rows(0, 10), "{name}");
        std::fs::remove_file(&path).unwrap();
    }
}

#[test]
fn resume_without_a_file_and_resume_with_force_are_refused() {
    for target in [Target::Stdout, Target::Memory] {
        let e = Sink::open(target, layout(false), resume()).err().unwrap();
        assert!(matches!(e, OutputError::ResumeWithoutFile), "{e}");
    }
    assert!(matches!(
        Policy::new(true, true, false),
        Err(OutputError::ResumeAndForce)
    ));
}
