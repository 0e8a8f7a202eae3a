//! The real binary, for the tests that drive it as a user does.

use std::path::{Path, PathBuf};
use std::process::Command;

pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_syncsweep"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c.env("XDG_RUNTIME_DIR", runtime_dir());
    c
}

pub fn runtime_dir() -> PathBuf {
    let d = std::env::temp_dir().join("syncsweep-xdg");
    std::fs::create_dir_all(&d).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o700)).unwrap();
    }
    d
}

/// A results file without its run records (`# run` lines: start time, command line, threads),
/// which are all that differs between runs of the same rows.
pub fn results(path: &Path) -> Vec<u8> {
    let text = std::fs::read_to_string(path).unwrap();
    text.split_inclusive('\n')
        .filter(|l| !l.starts_with("# run "))
        .collect::<String>()
        .into_bytes()
}

/// A results file's header and rows (comment lines skipped).
pub fn read_rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut r = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}
