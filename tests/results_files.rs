//! Results files as users keep them: Parquet beside CSV, the same rows either way, and a killed
//! Parquet run resumed to the uninterrupted file.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_syncsweep"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    let xdg = std::env::temp_dir().join("syncsweep-xdg");
    std::fs::create_dir_all(&xdg).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&xdg, std::fs::Permissions::from_mode(0o700)).unwrap();
    }
    c.env("XDG_RUNTIME_DIR", xdg);
    c
}

/// The lines of a CSV that are not comments: header and rows.
fn data_lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(String::from)
        .collect()
}

/// A Parquet results file back as CSV, through `merge`.
fn as_csv(parquet: &Path, dir: &Path) -> PathBuf {
    let out = dir.join(format!(
        "{}.back.csv",
        parquet.file_name().unwrap().to_string_lossy()
    ));
    let o = bin()
        .arg("merge")
        .arg(parquet)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

fn run(sweep: &str, out: &Path, extra: &[&str]) -> std::process::Output {
    bin()
        .args(["run", sweep, "--engine", "cpu", "-q", "-o"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn parquet_holds_the_csv_rows_typed_and_small() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("t.csv");
    let pq = dir.path().join("t.parquet");
    for p in [&csv, &pq] {
        let o = run("sweeps/topology.toml", p, &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let bytes = std::fs::read(&pq).unwrap();
    assert_eq!(&bytes[..4], b"PAR1");
    assert_eq!(&bytes[bytes.len() - 4..], b"PAR1");
    assert!(
        !dir.path().join("t.parquet.partial.rows").exists(),
        "the journal is gone"
    );
    let back = as_csv(&pq, dir.path());
    assert_eq!(
        data_lines(&back),
        data_lines(&csv),
        "same cells, same order"
    );
    // The identity line travels in the metadata.
    let tag = |p: &Path| {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .to_string()
    };
    assert_eq!(tag(&back), tag(&csv));
    // Constant parameter columns cost nearly nothing: 3,000 one-step rows.
    let many = dir.path().join("many.toml");
    std::fs::write(
        &many,
        "[sweep]\nname = \"many\"\nseed = 7\ndesign = \"random\"\nsamples = 3000\n[network]\ncoupling = { from = 0.0, to = 2.0 }\n[control]\nkp = { from = 50.0, to = 200.0 }\n[integrator]\nmethod = \"rk4\"\ndt = 0.01\nduration = 0.01\n",
    )
    .unwrap();
    let (mc, mp) = (dir.path().join("many.csv"), dir.path().join("many.parquet"));
    for p in [&mc, &mp] {
        let o = run(many.to_str().unwrap(), p, &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let (cb, pb) = (
        std::fs::metadata(&mc).unwrap().len(),
        std::fs::metadata(&mp).unwrap().len(),
    );
    assert!(pb * 3 < cb, "parquet {pb} bytes, csv {cb}");
    assert_eq!(data_lines(&as_csv(&mp, dir.path())), data_lines(&mc));
    // summary reads both, with the provenance.
    for p in [&csv, &pq] {
        let o = bin().arg("summary").arg(p).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s = String::from_utf8_lossy(&o.stdout);
        assert!(
            s.contains("made by  syncsweep") && s.contains("engine cpu"),
            "{s}"
        );
    }
    // plot reads it as it reads the CSV.
    let png = dir.path().join("t.png");
    let o = bin()
        .arg("plot")
        .arg(&pq)
        .args(["--x", "network.coupling", "--color", "sync_iae", "-o"])
        .arg(&png)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    // Shards in Parquet merge to the whole.
    let mut parts = Vec::new();
    for k in 0..2 {
        let p = dir.path().join(format!("s{k}.parquet"));
        let o = run("sweeps/topology.toml", &p, &["--shard", &format!("{k}/2")]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        parts.push(p);
    }
    let merged = dir.path().join("m.parquet");
    let o = bin()
        .arg("merge")
        .args(&parts)
        .arg("-o")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(data_lines(&as_csv(&merged, dir.path())), data_lines(&csv));
    // Overwriting is refused here too.
    let o = run("sweeps/topology.toml", &pq, &[]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
}

/// 9,000 rows of 4,000 steps: long enough (4.5 s on one AVX-512 thread) that its journal
/// holds several frames of rows, each a chunk of about 0.5 s, before the run ends.
const LONGER: &str = "[sweep]\nname = \"longer\"\n[control]\nkp = { from = 50.0, to = 200.0, steps = 1500 }\nkd = [10.0, 15.0, 20.0, 25.0, 30.0, 40.0]\n[integrator]\nmethod = \"rk4\"\ndt = 0.001\nduration = 4.0\n";

/// Frames of rows in the journal `path` (0 while there is none): each frame is a kind byte,
/// its length (u64, little-endian) and that many bytes, after the journal's first line.
fn row_frames(path: &Path) -> usize {
    let Ok(bytes) = std::fs::read(path) else {
        return 0;
    };
    let Some(mut at) = bytes.iter().position(|&b| b == b'\n').map(|i| i + 1) else {
        return 0;
    };
    let mut rows = 0;
    while at + 9 <= bytes.len() {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if at + 9 + len > bytes.len() {
            break;
        }
        rows += usize::from(bytes[at] == b'R');
        at += 9 + len;
    }
    rows
}

/// The sweep [`LONGER`], written into `dir`; its path.
fn longer(dir: &Path) -> String {
    let sweep = dir.join("longer.toml");
    std::fs::write(&sweep, LONGER).unwrap();
    sweep.to_str().unwrap().to_string()
}

/// Starts a Parquet run of `sweep` into `out` and kills it (`kill -9`) once its journal holds
/// three frames of rows; returns the journal's path.
#[cfg(unix)]
fn killed_parquet_run(sweep: &str, out: &Path) -> PathBuf {
    let mut journal = out.as_os_str().to_owned();
    journal.push(".partial.rows");
    let journal = PathBuf::from(journal);
    let mut child = bin()
        .args([
            "run",
            sweep,
            "--engine",
            "cpu",
            "-q",
            "--threads",
            "1",
            "-o",
        ])
        .arg(out)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while row_frames(&journal) < 3 {
        // Chunks take about 0.5 s each whatever the machine, so a machine fast enough to run
        // the whole sweep in under 1.5 s would finish it first: say so rather than wait.
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before its journal held three frames of rows: {sweep} is too \
             short for this machine (make LONGER longer)"
        );
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "rows appear in the journal"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    Command::new("kill")
        .arg("-KILL")
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(!child.wait().unwrap().success());
    journal
}

#[cfg(unix)]
#[test]
fn a_journal_of_another_maker_is_continued_only_with_allow_mixed_which_the_file_records() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = &longer(dir.path());
    let out = dir.path().join("mixed.parquet");
    let journal = killed_parquet_run(sweep, &out);
    // As if an f32 engine had made the rows so far: the identity frame edited in place.
    let mut bytes = std::fs::read(&journal).unwrap();
    let at = bytes
        .windows(13)
        .position(|w| w == b"precision=f64")
        .expect("the identity frame names the precision");
    bytes[at..at + 13].copy_from_slice(b"precision=f32");
    std::fs::write(&journal, &bytes).unwrap();
    let o = run(sweep, &out, &["--resume"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--allow-mixed"));
    assert_eq!(
        std::fs::read(&journal).unwrap(),
        bytes,
        "refused, left as it was"
    );
    let o = run(sweep, &out, &["--resume", "--allow-mixed"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let back = std::fs::read_to_string(as_csv(&out, dir.path())).unwrap();
    let tag = back.lines().next().unwrap();
    assert!(tag.contains("mixed=precision:f32+f64"), "{tag}");
}

#[cfg(unix)]
#[test]
fn a_killed_parquet_run_resumes_to_the_uninterrupted_file() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = &longer(dir.path());
    let whole = dir.path().join("whole.csv");
    assert!(run(sweep, &whole, &[]).status.success());
    let out = dir.path().join("cut.parquet");
    let journal = killed_parquet_run(sweep, &out);
    assert!(!out.exists(), "no Parquet file until every row is in");
    assert!(journal.exists());
    assert!(
        !dir.path().join("cut.parquet.partial.csv").exists(),
        "no CSV copy of the rows"
    );
    // A kill during a write leaves a frame cut short: --resume drops it.
    let f = std::fs::OpenOptions::new()
        .append(true)
        .open(&journal)
        .unwrap();
    (&f).write_all(b"R\x40\x00\x00\x00\x00\x00\x00\x00torn")
        .unwrap();
    // Another block's --resume is refused, and leaves the journal as it was.
    let before = std::fs::read(&journal).unwrap();
    let o = run(sweep, &out, &["--resume", "--shard", "1/2"]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("cut.parquet.partial.rows") && e.contains("is not"),
        "{e}"
    );
    assert_eq!(std::fs::read(&journal).unwrap(), before);
    assert!(!dir.path().join("cut.parquet.tmp").exists() && !out.exists());
    // Without --resume the interrupted rows are not thrown away.
    let o = run(sweep, &out, &[]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"));
    let o = run(sweep, &out, &["--resume"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.exists() && !journal.exists());
    let back = as_csv(&out, dir.path());
    assert_eq!(data_lines(&back), data_lines(&whole));
    let back = std::fs::read_to_string(back).unwrap();
    assert_eq!(
        back.lines().filter(|l| l.starts_with("# run ")).count(),
        2,
        "a run record for each session:\n{}",
        &back[..back.len().min(2000)]
    );
    // Resuming a complete file does nothing; a journal a kill left beside it (between the
    // file's rename and the journal's removal) goes.
    std::fs::write(&journal, b"left over").unwrap();
    let before = std::fs::read(&out).unwrap();
    let o = run(sweep, &out, &["--resume"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!journal.exists());
    assert_eq!(
        std::fs::read(&out).unwrap(),
        before,
        "the file is left as it was"
    );
}
