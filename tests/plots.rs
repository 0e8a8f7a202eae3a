//! Figures: sizes, that they show what the trace CSV says, and the errors on bad input.
//!
//! Set `SYNCSWEEP_PLOT_DIR=/some/dir` to keep the rendered figures for a look.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use syncsweep::engine::cpu::simulate_observed;
use syncsweep::model::network::{Coupling, Scheme, Topology};
use syncsweep::model::robot::{Pose, RobotParams};
use syncsweep::model::trajectory::Trajectory;
use syncsweep::model::{Gains, Law, Method, MetricSettings, Network, Stepping};
use syncsweep::output::plots::{
    animate_trace, animation_frame, plot_sweep, plot_trace, trace_series, workspace_contains,
    workspace_outline, FIG_SIZE, GIF_SIZE,
};
use syncsweep::output::trace::{Trace, TraceCsv};
use syncsweep::real::Vec2;

/// The paper's network (Table II initial angles), laplacian ring coupling.
fn paper_network(q0: &[(f64, f64)], duration: f64) -> Network {
    let n = q0.len();
    let coupling = Coupling::new(Scheme::Laplacian, &Topology::Ring, 1.0, n)
        .unwrap()
        .into();
    Network {
        robot: RobotParams::default(),
        trajectory: Trajectory::default(),
        coupling,
        law: Law::ComputedTorque,
        gains: vec![
            Gains {
                kp: Vec2::new(100., 100.),
                kd: Vec2::new(20., 20.),
                ki: Vec2::zeros(),
                gamma: 0.0,
                payload_max: 0.0,
            };
            n
        ],
        wrap_errors: false,
        disturbances: vec![],
        stepping: Stepping {
            method: Method::Rk4,
            dt: 0.01,
            duration,
            rtol: 1e-6,
            atol: 1e-9,
        },
        metrics: MetricSettings::default(),
        q0: q0.iter().map(|&(a, b)| Vec2::new(a, b)).collect(),
        qd0: vec![Vec2::zeros(); n],
        lambda2: None,
        plant: None,
    }
}

const TABLE_II: [(f64, f64); 4] = [
    (0.0, 0.0),
    (1.5 * PI, 1.2 * PI),
    (PI, PI),
    (PI / 4.0, PI / 4.0),
];

fn trace_of(net: &Network) -> Trace {
    let mut trace = Trace::new(net);
    simulate_observed(net, &mut |s| trace.points.push(s.into()));
    trace
}

fn paper_trace() -> Trace {
    trace_of(&paper_network(&TABLE_II, 4.0))
}

/// Where figures go: `SYNCSWEEP_PLOT_DIR/<sub>` when set (kept), else a temp dir.
fn out_dir(sub: &str) -> (PathBuf, Option<tempfile::TempDir>) {
    match std::env::var_os("SYNCSWEEP_PLOT_DIR") {
        Some(d) => {
            let p = PathBuf::from(d).join(sub);
            std::fs::create_dir_all(&p).unwrap();
            (p, None)
        }
        None => {
            let t = tempfile::tempdir().unwrap();
            (t.path().to_path_buf(), Some(t))
        }
    }
}

/// Width and height from a PNG's IHDR chunk.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert!(b.len() > 33, "{} is too short for a PNG", path.display());
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    assert_eq!(&b[12..16], b"IHDR");
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

/// Width and height from a GIF's logical screen descriptor, and the number of frames.
fn gif_info(path: &Path) -> (u32, u32, usize) {
    let b = std::fs::read(path).unwrap();
    assert!(
        &b[..6] == b"GIF89a" || &b[..6] == b"GIF87a",
        "{} is not a GIF",
        path.display()
    );
    let w = u16::from_le_bytes([b[6], b[7]]) as u32;
    let h = u16::from_le_bytes([b[8], b[9]]) as u32;
    // Image descriptors (0x2C) each follow a graphic control extension (0x21 0xF9) here.
    let frames = b
        .windows(3)
        .filter(|w| w[0] == 0x21 && w[1] == 0xF9 && w[2] == 0x04)
        .count();
    (w, h, frames)
}

#[test]
fn plot_trace_writes_four_pngs_of_the_stated_size() {
    let trace = paper_trace();
    let (dir, _keep) = out_dir("paper");
    let written = plot_trace(&trace, &dir.join("figs")).unwrap();
    let names: Vec<String> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        ["paths.png", "xy_time.png", "errors.png", "torques.png"]
    );
    for p in &written {
        assert!(
            std::fs::metadata(p).unwrap().len() > 10_000,
            "{} is nearly empty",
            p.display()
        );
        assert_eq!(png_size(p), FIG_SIZE, "{}", p.display());
    }
}

#[test]
fn trace_figures_as_svg_carry_the_row_under_their_titles_and_what_made_them() {
    use syncsweep::output::plots::{plot_trace_with, Format, TraceFigures};
    let trace = paper_trace();
    let (dir, _keep) = out_dir("paper");
    let opts = TraceFigures {
        subtitle: "sweeps/paper.toml, row 2: network.scheme = cascade".into(),
        made_by: "made by syncsweep 0.1.0 (commit x), engine cpu, precision f64".into(),
        format: Format::Svg,
    };
    let written = plot_trace_with(&trace, &dir.join("svg"), &opts).unwrap();
    let names: Vec<String> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        ["paths.svg", "xy_time.svg", "errors.svg", "torques.svg"]
    );
    for p in &written {
        let t = svg_texts(p);
        assert!(t.contains(&opts.subtitle), "{}: {t:?}", p.display());
        assert!(t.contains(&opts.made_by), "{}: {t:?}", p.display());
    }
}

#[test]
fn plotted_series_are_the_trace_csv() {
    let trace = trace_of(&paper_network(&TABLE_II, 1.0));
    let mut buf = Vec::new();
    trace.write_csv(&mut buf, "", false).unwrap();
    let mut rd = csv::Reader::from_reader(&buf[..]);
    let header: Vec<String> = rd.headers().unwrap().iter().map(str::to_string).collect();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let rows: Vec<Vec<f64>> = rd
        .records()
        .map(|r| {
            r.unwrap()
                .iter()
                .map(|c| c.parse::<f64>().unwrap())
                .collect()
        })
        .collect();
    let s = trace_series(&trace);
    assert_eq!(rows.len(), s.t.len());
    assert!(rows.len() > 50);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(s.t[k], r[col("t")]);
        assert_eq!(s.desired[k], [r[col("xd")], r[col("yd")]]);
        assert_eq!(s.sync_err[k], r[col("sync_err")]);
        assert_eq!(s.track_err_max[k], r[col("track_err")]);
        let mut worst = 0.0f64;
        for i in 0..trace.robots {
            let c = |n: &str| r[col(&format!("{n}_{}", i + 1))];
            assert_eq!(s.p[i][k], [c("x"), c("y")]);
            assert_eq!(s.tau[i][k], [c("tau1"), c("tau2")]);
            assert_eq!(s.q[i][k], [c("q1"), c("q2")]);
            let e = ((c("x") - r[col("xd")]).powi(2) + (c("y") - r[col("yd")]).powi(2)).sqrt();
            assert!((s.track_err[i][k] - e).abs() <= 1e-15);
            worst = worst.max(s.track_err[i][k]);
        }
        // The per-robot tracking errors drawn in Fig. 5 have the CSV's track_err as their max.
        assert!((worst - r[col("track_err")]).abs() <= 1e-14 * (1.0 + worst));
    }
}

#[test]
fn one_robot_with_zero_sync_error_plots_on_log_axes() {
    let trace = trace_of(&paper_network(&[(PI / 4.0, PI / 4.0)], 1.0));
    assert!(trace.points.iter().all(|p| p.sync_err == 0.0));
    let (dir, _keep) = out_dir("one_robot");
    for p in plot_trace(&trace, &dir).unwrap() {
        assert_eq!(png_size(&p), FIG_SIZE);
    }
}

#[test]
fn sixteen_robots_have_a_capped_legend_and_still_plot() {
    let q0: Vec<(f64, f64)> = (0..16)
        .map(|i| TABLE_II[i % 4])
        .map(|(a, b)| (a + 0.01, b))
        .collect();
    let trace = trace_of(&paper_network(&q0, 1.0));
    let (dir, _keep) = out_dir("sixteen");
    for p in plot_trace(&trace, &dir).unwrap() {
        assert_eq!(png_size(&p), FIG_SIZE);
    }
}

#[test]
fn animation_is_a_gif_with_the_frames_asked_for() {
    let trace = trace_of(&paper_network(&TABLE_II, 4.0));
    let (dir, _keep) = out_dir("anim");
    let path = dir.join("robots.gif");
    animate_trace(&trace, &path, 12).unwrap();
    let (w, h, frames) = gif_info(&path);
    assert_eq!((w, h), GIF_SIZE);
    assert_eq!(frames, 12);
    let err = animate_trace(&trace, &dir.join("none.gif"), 0).unwrap_err();
    assert!(err.to_string().contains("frame"), "{err}");
    // Stills of the same frames.
    for f in [0, 3, 11] {
        let p = dir.join(format!("frame_{f:02}.png"));
        animation_frame(&trace, &p, 12, f).unwrap();
        assert_eq!(png_size(&p), GIF_SIZE);
    }
    assert!(animation_frame(&trace, &dir.join("x.png"), 12, 12).is_err());
}

#[test]
fn empty_trace_is_an_error() {
    let net = paper_network(&TABLE_II, 1.0);
    let trace = Trace::new(&net);
    let dir = tempfile::tempdir().unwrap();
    let err = plot_trace(&trace, dir.path()).unwrap_err();
    assert!(err.to_string().contains("no samples"), "{err}");
}

#[test]
fn workspace_outline_bounds_what_forward_kinematics_reaches() {
    let robot = RobotParams::default();
    // Every point forward kinematics reaches passes the membership test.
    for i in 0..60 {
        for j in 0..60 {
            let q = Vec2::new(i as f64 * PI / 30.0, j as f64 * PI / 30.0);
            let p = Pose::checked(&robot, &q, 0.0).unwrap().p;
            assert!(
                workspace_contains(&robot, [p[0], p[1]]),
                "q = {q:?}, P = {p:?}"
            );
        }
    }
    // The paper's circle lies inside it; points far away do not.
    assert!(workspace_contains(&robot, [0.14, 0.21]));
    assert!(!workspace_contains(&robot, [0.14, -0.3]));
    assert!(!workspace_contains(&robot, [1.0, 0.0]));
    // The outline is a few long polylines, its points on the boundary.
    let lines = workspace_outline(&robot, 80);
    assert!(
        !lines.is_empty() && lines.len() <= 4,
        "{} polylines",
        lines.len()
    );
    assert!(lines.iter().map(Vec::len).sum::<usize>() > 100);
    for p in lines.iter().flatten() {
        let near = |dx: f64, dy: f64| workspace_contains(&robot, [p[0] + dx, p[1] + dy]);
        let h = 1e-6;
        let inside = [near(h, 0.), near(-h, 0.), near(0., h), near(0., -h)];
        assert!(
            inside.iter().any(|&b| b) && inside.iter().any(|&b| !b),
            "{p:?} is not on the boundary"
        );
    }
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const METRICS: &str = "sync_err_max,sync_err_final,sync_time,track_err_final,track_time,sync_iae,tau_peak,tau_rms,effort,tau_sat_frac,lambda2,steps,status";

/// A 3x3 grid of (kp, coupling) with a duplicate cell, a diverged and a singular row and an
/// empty sync_time.
fn grid_csv(dir: &Path) -> PathBuf {
    let mut s = format!("# syncsweep 0.1.0 sweep test\nrow,control.kp,network.coupling,network.topology,{METRICS}\n");
    let mut row = 0;
    for (a, kp) in [10.0, 100.0, 1000.0].iter().enumerate() {
        for (b, c) in [0.5, 1.0, 2.0].iter().enumerate() {
            let v = 1e-2 / kp * (1.0 + *c);
            let topo = ["ring", "star", "complete"][(a + b) % 3];
            let (st, val, time) = match (a, b) {
                (0, 2) => ("diverged", String::new(), String::new()),
                (2, 0) => ("singular", format!("{v}"), String::new()),
                (1, 1) => ("ok", format!("{v}"), String::new()),
                _ => ("ok", format!("{v}"), format!("{}", 1.0 / kp)),
            };
            s += &format!(
                "{row},{kp},{c},{topo},{val},{val},{time},{val},{time},0.1,1,0.5,2,0,1.0,400,{st}\n"
            );
            row += 1;
        }
    }
    // A second row in cell (100, 1.0), and a diverged one beside an ok one in (1000, 2.0).
    s += &format!("{row},100,1.0,ring,3e-4,3e-4,0.2,3e-4,0.2,0.1,1,0.5,2,0,1.0,400,ok\n");
    s += &format!(
        "{},1000,2.0,ring,,,,,,0.1,1,0.5,2,0,1.0,40,diverged\n",
        row + 1
    );
    write(dir, "runs.csv", &s)
}

#[test]
fn sweep_heatmap_and_line_plots_are_pngs_of_the_stated_size() {
    let (dir, _keep) = out_dir("sweep");
    let csv = grid_csv(&dir);
    let cases: [(&str, Option<&str>, &str, &str); 6] = [
        (
            "control.kp",
            Some("network.coupling"),
            "sync_err_max",
            "heat_numeric.png",
        ),
        (
            "network.topology",
            Some("control.kp"),
            "sync_time",
            "heat_categorical.png",
        ),
        ("control.kp", None, "sync_err_max", "line_numeric.png"),
        (
            "network.topology",
            None,
            "sync_time",
            "line_categorical.png",
        ),
        ("network.coupling", None, "tau_rms", "line_dup.png"),
        (
            "control.kp",
            Some("network.coupling"),
            "sync_time",
            "heat_time.png",
        ),
    ];
    for (x, y, c, name) in cases {
        let out = dir.join(name);
        plot_sweep(&csv, x, y, c, &out).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(png_size(&out), FIG_SIZE, "{name}");
        assert!(std::fs::metadata(&out).unwrap().len() > 5_000, "{name}");
    }
}

#[test]
fn sweep_scatter_for_sampled_designs() {
    let (dir, _keep) = out_dir("sweep");
    let mut s = format!("row,control.kp,network.coupling,{METRICS}\n");
    for r in 0..64 {
        let kp = 10f64.powf(1.0 + 2.0 * ((r * 37 % 64) as f64 / 64.0));
        let c = (r * 11 % 64) as f64 / 32.0;
        let st = if r % 17 == 3 { "diverged" } else { "ok" };
        let v = 1.0 / kp + 0.001 * c;
        s += &format!("{r},{kp},{c},{v},{v},,{v},,0.1,1,0.5,2,0,1.0,400,{st}\n");
    }
    let csv = write(&dir, "sampled.csv", &s);
    let out = dir.join("heat_scatter.png");
    plot_sweep(
        &csv,
        "control.kp",
        Some("network.coupling"),
        "sync_err_final",
        &out,
    )
    .unwrap();
    assert_eq!(png_size(&out), FIG_SIZE);
    let out = dir.join("line_scatter.png");
    plot_sweep(&csv, "control.kp", None, "sync_err_final", &out).unwrap();
    assert_eq!(png_size(&out), FIG_SIZE);
}

#[test]
fn sweep_unknown_column_names_file_and_columns() {
    let dir = tempfile::tempdir().unwrap();
    let csv = grid_csv(dir.path());
    let out = dir.path().join("x.png");
    for (x, y, c) in [
        ("foo", None, "sync_err_max"),
        ("control.kp", Some("foo"), "sync_err_max"),
        ("control.kp", None, "foo"),
    ] {
        let e = plot_sweep(&csv, x, y, c, &out).unwrap_err().to_string();
        assert!(e.contains("no column 'foo'"), "{e}");
        assert!(e.contains("runs.csv"), "{e}");
        assert!(
            e.contains("columns are: row, control.kp, network.coupling"),
            "{e}"
        );
    }
    assert!(!out.exists());
}

#[test]
fn sweep_non_numeric_colour_column_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let csv = grid_csv(dir.path());
    let out = dir.path().join("x.png");
    let e = plot_sweep(&csv, "control.kp", None, "network.topology", &out)
        .unwrap_err()
        .to_string();
    assert!(e.contains("column 'network.topology'"), "{e}");
    assert!(e.contains("runs.csv"), "{e}");
    assert!(e.contains("not numeric"), "{e}");
    assert!(e.contains("'ring'"), "{e}");
    let e = plot_sweep(&csv, "control.kp", Some("network.coupling"), "status", &out)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("column 'status'") && e.contains("not numeric"),
        "{e}"
    );
}

#[test]
fn sweep_missing_or_empty_file_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.csv");
    let e = plot_sweep(&missing, "a", None, "b", &dir.path().join("x.png"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope.csv"), "{e}");
    assert!(e.contains("No such file"), "{e}");
    let empty = write(
        dir.path(),
        "empty.csv",
        &format!("# syncsweep\nrow,control.kp,{METRICS}\n"),
    );
    let e = plot_sweep(
        &empty,
        "control.kp",
        None,
        "sync_err_max",
        &dir.path().join("x.png"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("empty.csv") && e.contains("no rows"), "{e}");
}

#[test]
fn plot_error_is_a_std_error() {
    fn takes(_: &dyn std::error::Error) {}
    let dir = tempfile::tempdir().unwrap();
    let e = plot_sweep(
        &dir.path().join("a.csv"),
        "a",
        None,
        "b",
        &dir.path().join("x.png"),
    )
    .unwrap_err();
    takes(&e);
    assert!(!format!("{e:?}").is_empty());
}

/// The texts of an SVG figure, unescaped.
fn svg_texts(path: &Path) -> Vec<String> {
    let svg = std::fs::read_to_string(path).unwrap();
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = t.split_once('>')?.1;
            Some(body.split("</text>").next()?.to_string())
        })
        .map(|t| {
            t.replace("&lt;", "<")
                .replace("&gt;", ">")
                .replace("&quot;", "\"")
                .replace("&#39;", "'")
                .replace("&amp;", "&")
                .trim()
                .to_string()
        })
        .collect()
}

#[test]
fn sweep_figures_carry_units_on_every_axis_and_the_colour_bar_and_say_what_made_them() {
    let (dir, _keep) = out_dir("sweep");
    let csv = grid_csv(&dir);
    let heat = dir.join("units_heat.svg");
    plot_sweep(
        &csv,
        "control.kp",
        Some("network.coupling"),
        "sync_time",
        &heat,
    )
    .unwrap();
    let t = svg_texts(&heat);
    for want in [
        "control.kp (1/s^2)",
        // A ratio's unit, "1", is left off.
        "network.coupling",
        "sync_time (s)",
    ] {
        assert!(t.iter().any(|x| x == want), "{want} not among {t:?}");
    }
    // A file without an identity line says so in the foot (tests/cli.rs checks the foot of
    // a real run's figure).
    assert!(
        t.iter()
            .any(|x| x.contains("runs.csv (no identity line); figure by syncsweep")),
        "no foot: {t:?}"
    );
    let line = dir.join("units_line.svg");
    plot_sweep(&csv, "control.kp", None, "tau_rms", &line).unwrap();
    let t = svg_texts(&line);
    // kp spans two decades: its axis is logarithmic, and says so after the unit.
    for want in ["control.kp (1/s^2), log scale", "tau_rms (N m)"] {
        assert!(t.iter().any(|x| x == want), "{want} not among {t:?}");
    }
}

#[test]
fn a_figure_is_png_or_svg_by_its_extension_and_other_extensions_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let csv = grid_csv(dir.path());
    let svg = dir.path().join("x.svg");
    plot_sweep(&csv, "control.kp", None, "sync_err_max", &svg).unwrap();
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    for bad in ["x.pdf", "x"] {
        let e = plot_sweep(
            &csv,
            "control.kp",
            None,
            "sync_err_max",
            &dir.path().join(bad),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains(".png or .svg") && e.contains(bad), "{e}");
        assert!(!dir.path().join(bad).exists());
    }
}

/// Rows whose metric spans `decades` decades, five per kp, on a grid of kp x c.
fn spanning_csv(dir: &Path, decades: f64) -> PathBuf {
    let mut s = format!("row,control.kp,network.coupling,sweep.replicate,{METRICS}\n");
    let mut row = 0;
    for (i, kp) in [10.0, 100.0, 1000.0].iter().enumerate() {
        for (j, c) in [0.5, 1.0].iter().enumerate() {
            for rep in 1..=5 {
                let v = 1e-4
                    * 10f64.powf(decades * (i * 2 + j) as f64 / 5.0)
                    * (1.0 + 0.1 * rep as f64);
                s +=
                    &format!("{row},{kp},{c},{rep},{v},{v},0.5,{v},0.5,0.1,1,0.5,2,0,1.0,400,ok\n");
                row += 1;
            }
        }
    }
    write(dir, &format!("span{decades}.csv"), &s)
}

#[test]
fn colour_scale_is_log_when_values_span_more_than_two_decades_and_the_legend_says_so() {
    use syncsweep::output::plots::{plot_sweep_styled, ColorScale, PlotStyle};
    let (dir, _keep) = out_dir("sweep");
    // The texts of the heatmap of control.kp x network.coupling, coloured by `color` of `csv`
    // on `scale`, drawn into `name`.
    let heat = |csv: &Path, color: &str, scale: ColorScale, name: &str| {
        let out = dir.join(name);
        let style = PlotStyle {
            scale,
            ..PlotStyle::default()
        };
        let kp_c = ("control.kp", Some("network.coupling"));
        plot_sweep_styled(csv, kp_c.0, kp_c.1, color, style, &out).map(|()| svg_texts(&out))
    };
    let wide = spanning_csv(&dir, 3.0);
    let t = heat(&wide, "sync_err_max", ColorScale::Auto, "log_auto.svg").unwrap();
    assert!(t.iter().any(|x| x.contains("log scale")), "{t:?}");
    assert!(
        t.iter()
            .any(|x| x.starts_with("colour: log scale") && x.contains("decades")),
        "{t:?}"
    );
    let narrow = spanning_csv(&dir, 1.0);
    let t = heat(&narrow, "sync_err_max", ColorScale::Auto, "lin_auto.svg").unwrap();
    assert!(!t.iter().any(|x| x.contains("log scale")));
    // Asked for, linear and log hold whatever the span.
    let t = heat(&wide, "sync_err_max", ColorScale::Linear, "lin_forced.svg").unwrap();
    assert!(!t.iter().any(|x| x.contains("log scale")));
    let t = heat(&narrow, "sync_err_max", ColorScale::Log, "log_forced.svg").unwrap();
    assert!(t.iter().any(|x| x == "sync_err_max (m)"), "{t:?}");
    assert!(t.iter().any(|x| x == "log scale"), "{t:?}");
    assert!(
        !t.iter().any(|x| x.starts_with("colour: log scale")),
        "asked, not chosen: {t:?}"
    );
    // A log scale of values that are not all positive is refused, naming the column.
    let e = heat(
        &grid_csv(&dir),
        "tau_sat_frac",
        ColorScale::Log,
        "never.svg",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("tau_sat_frac") && e.contains("positive"), "{e}");
}

#[test]
fn spread_is_drawn_in_cells_and_as_bars_and_named_in_the_legend() {
    use syncsweep::output::plots::{plot_sweep_styled, PlotStyle, Spread};
    let (dir, _keep) = out_dir("sweep");
    let csv = spanning_csv(&dir, 1.0);
    for (spread, cell) in [
        (Spread::Std, "\u{b1} "),
        (Spread::Iqr, " to "),
        (Spread::MinMax, " to "),
    ] {
        let style = PlotStyle {
            spread: Some(spread),
            ..PlotStyle::default()
        };
        let heat = dir.join(format!("spread_{spread:?}.svg"));
        plot_sweep_styled(
            &csv,
            "control.kp",
            Some("network.coupling"),
            "sync_err_max",
            style,
            &heat,
        )
        .unwrap();
        let t = svg_texts(&heat);
        let in_cells = t.iter().filter(|x| match spread {
            Spread::Std => x.starts_with(cell),
            _ => x.contains(cell) && !x.contains("ok rows"),
        });
        assert_eq!(in_cells.count(), 6, "{spread:?}: {t:?}");
        assert!(
            t.iter().any(|x| x.starts_with("second line of a cell")),
            "{t:?}"
        );
        let line = dir.join(format!("spread_line_{spread:?}.svg"));
        plot_sweep_styled(&csv, "control.kp", None, "sync_err_max", style, &line).unwrap();
        assert!(svg_texts(&line).iter().any(|x| x.starts_with("bars: ")));
    }
    // The standard deviation written in a cell is that of its rows: kp = 10, c = 0.5 holds
    // 1e-4 * (1.1, 1.2, ..., 1.5), whose sample standard deviation is 1e-4 * 0.158.
    let style = PlotStyle {
        spread: Some(Spread::Std),
        ..PlotStyle::default()
    };
    let heat = dir.join("spread_value.svg");
    plot_sweep_styled(
        &csv,
        "control.kp",
        Some("network.coupling"),
        "sync_err_max",
        style,
        &heat,
    )
    .unwrap();
    assert!(
        svg_texts(&heat).iter().any(|x| x == "\u{b1} 1.58e-5"),
        "{:?}",
        svg_texts(&heat)
    );
}

#[test]
fn long_titles_are_wrapped_to_fit_the_figure() {
    let (dir, _keep) = out_dir("sweep");
    let long = "a_results_file_with_a_name_long_enough_to_push_any_title_past_the_edge_of_a_figure";
    let csv = write(
        &dir,
        &format!("{long}.csv"),
        &std::fs::read_to_string(grid_csv(&dir)).unwrap(),
    );
    let out = dir.join("long_title.svg");
    plot_sweep(
        &csv,
        "control.kp",
        Some("network.coupling"),
        "sync_err_max",
        &out,
    )
    .unwrap();
    let t = svg_texts(&out);
    let title: Vec<&String> = t
        .iter()
        .filter(|x| x.starts_with("sync_err_max over") || x.contains(long))
        .filter(|x| !x.contains("figure by"))
        .collect();
    assert!(title.len() >= 2, "the title is not wrapped: {t:?}");
    // The file name alone is 86 characters: it cannot share a line with much else.
    assert!(title.iter().all(|l| l.chars().count() < 140), "{title:?}");
}

#[test]
fn a_trace_figure_caption_names_the_row_and_the_parameters_that_vary() {
    let sweep = syncsweep::sweep::Sweep::from_file(Path::new("sweeps/gains.toml")).unwrap();
    let c = syncsweep::output::trace::row_caption(&sweep, 7);
    let vals = sweep.assignment(7);
    let kp = &vals[sweep.param_index("control.kp").unwrap()];
    let kd = &vals[sweep.param_index("control.kd").unwrap()];
    assert_eq!(
        c,
        format!(
            "{}, row 7: control.kp = {kp} 1/s^2, control.kd = {kd} 1/s",
            sweep.file
        )
    );
    // The paper's sweep varies the scheme alone, a choice without a unit.
    let paper = syncsweep::sweep::Sweep::from_file(Path::new("sweeps/paper.toml")).unwrap();
    assert_eq!(
        syncsweep::output::trace::row_caption(&paper, 1),
        format!("{}, row 1: network.scheme = laplacian", paper.file)
    );
}
