//! The library's errors come by kind ([`syncsweep::error::Error`]), each with the message a
//! user reads: a caller can tell a bad sweep file from a results file it cannot read or a
//! command that refuses without matching on text. Each layer's own error (`OutputError`,
//! `EngineError`, ...) converts into it with its kind.

use std::path::{Path, PathBuf};
use syncsweep::error::Error;
use syncsweep::output::error::{OutputError, Refusal};
use syncsweep::output::merge::{merge, MergeOptions};
use syncsweep::output::results::Table;
use syncsweep::runner::Shard;
use syncsweep::sweep::Sweep;

#[test]
fn a_missing_results_file_is_an_io_error_that_names_it() {
    let e = Error::from(
        Table::read(Path::new("/nonexistent/r.csv"))
            .err()
            .expect("no such file"),
    );
    assert!(matches!(e, Error::Output(OutputError::Io { .. })), "{e:?}");
    assert!(
        e.to_string()
            .starts_with("cannot open /nonexistent/r.csv: "),
        "{e}"
    );
    assert!(
        std::error::Error::source(&e).is_some(),
        "the system's error is its source"
    );
}

#[test]
fn merge_refuses_to_overwrite_and_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    std::fs::write(&out, "kept\n").unwrap();
    let e =
        Error::from(merge(std::slice::from_ref(&out), &out, MergeOptions::default()).unwrap_err());
    // The refusal carries the file it refuses, not only words.
    match &e {
        Error::Output(OutputError::Refused(Refusal::Exists { path, resumable })) => {
            assert_eq!(path, &out);
            assert!(
                !resumable,
                "a merge's output is written whole, never resumed"
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(
        e.to_string().contains("already exists and is not empty"),
        "{e}"
    );
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "kept\n");
}

#[test]
fn a_file_that_is_not_a_syncsweep_output_is_a_results_error() {
    let dir = tempfile::tempdir().unwrap();
    let input: PathBuf = dir.path().join("other.csv");
    std::fs::write(&input, "x,y\n1,2\n").unwrap();
    let e = Error::from(
        merge(
            &[input],
            &dir.path().join("out.csv"),
            MergeOptions::default(),
        )
        .unwrap_err(),
    );
    assert!(matches!(e, Error::Output(OutputError::Results(_))), "{e:?}");
    assert!(e.to_string().contains("not a syncsweep output"), "{e}");
}

#[test]
fn a_shard_that_does_not_exist_is_invalid() {
    let e = Shard::parse("3/2", &|_| None).unwrap_err();
    assert!(matches!(e, Error::Invalid(_)), "{e:?}");
    assert_eq!(
        e.to_string(),
        "--shard: shard 3 of 2 does not exist (shards are 0..2)"
    );
}

#[test]
fn a_bad_key_stays_a_spec_error_with_its_file_and_key() {
    let spec = Sweep::from_toml_str("[control]\nkp = -1.0\n", "bad.toml").unwrap_err();
    let e = Error::from(spec);
    match &e {
        Error::Spec(s) => {
            assert_eq!(s.file, "bad.toml");
            assert_eq!(s.key, "control.kp");
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().starts_with("bad.toml: control.kp: "), "{e}");
}

#[test]
fn context_prefixes_the_message_and_keeps_the_kind() {
    let e = Shard::parse("x", &|_| None).unwrap_err().context("run");
    assert!(matches!(e, Error::Invalid(_)), "{e:?}");
    assert!(e.to_string().starts_with("run: --shard x: "), "{e}");
}
