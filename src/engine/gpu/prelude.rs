//! The WGSL prelude, written from the Rust definitions: every struct the host shares with the
//! kernels, the bindings, the codes (status, law, method, pulse side), the capacities, the trace
//! record layout, the Butcher tableaux and the adaptive controller's constants. The kernels in
//! `shaders/*.wgsl` are compiled after it, so a field, code or coefficient is edited in Rust
//! only and both sides change together. `shaders/prelude.wgsl` is a copy for readers, kept
//! current by a test (it is never compiled).
//!
//! A struct gets its WGSL twin by being declared through `wgsl::gpu_struct!`: the macro writes
//! the `#[repr(C)]` Pod struct and a `WgslStruct` description of it (names, WGSL types, byte
//! offsets, doc comments). A naga reflection test checks that WGSL lays each one out at the
//! offsets Rust gives it (`tests::wgsl_layout_matches_rust`).

use super::layout::{self, Access, BINDINGS};
use super::variant::{loop_cache, loop_robots, mat_cache, Spec, ANY};
use super::wgsl::StructDef;
use crate::model::{Law, Method};
use crate::physics::integrate::{tableau, MAX_STAGES};
use crate::physics::sensing::Measured;
use std::fmt::Write;

fn comment(out: &mut String, indent: &str, doc: &[&str]) {
    for line in doc {
        match line.strip_prefix(' ').unwrap_or(line) {
            "" => {
                let _ = writeln!(out, "{indent}//");
            }
            text => {
                let _ = writeln!(out, "{indent}// {text}");
            }
        }
    }
}

/// `s` as a WGSL struct, its doc comments as `//` lines.
pub(super) fn write_struct(out: &mut String, s: &StructDef) {
    comment(out, "", s.doc);
    let _ = writeln!(out, "struct {} {{", s.name);
    for m in &s.members {
        match m.doc {
            // A unit or a code name reads best beside its field.
            [one] if one.len() <= 24 => {
                let _ = writeln!(out, "    {}: {}, // {}", m.name, m.wgsl, one.trim());
            }
            doc => {
                comment(out, "    ", doc);
                let _ = writeln!(out, "    {}: {},", m.name, m.wgsl);
            }
        }
    }
    out.push_str("}\n\n");
}

/// `doc` as `//` lines of at most 100 columns.
fn wrapped(out: &mut String, doc: &str) {
    let mut line = String::from("//");
    for word in doc.split_whitespace() {
        if line.len() + 1 + word.len() > 100 {
            let _ = writeln!(out, "{line}");
            line = String::from("//");
        }
        line.push(' ');
        line.push_str(word);
    }
    if line.len() > 2 {
        let _ = writeln!(out, "{line}");
    }
}

fn write_u32(out: &mut String, name: &str, v: u32, doc: &str) {
    wrapped(out, doc);
    let _ = writeln!(out, "const {name}: u32 = {v}u;");
}

/// An f32 literal WGSL parses to the f32 nearest the f64 (Rust's shortest round-trip digits of
/// the f64; WGSL rounds the literal once, as `as f32` does).
fn f32_literal(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains(['.', 'e']) {
        s
    } else {
        format!("{s}.0")
    }
}

fn write_f32_array(out: &mut String, name: &str, rows: &[Vec<f64>], doc: &str) {
    let len: usize = rows.iter().map(Vec::len).sum();
    wrapped(out, doc);
    let _ = writeln!(
        out,
        "var<private> {name}: array<f32, {len}> = array<f32, {len}>("
    );
    for r in rows {
        let items: Vec<String> = r.iter().map(|&x| f32_literal(x)).collect();
        let _ = writeln!(out, "    {},", items.join(", "));
    }
    out.push_str(");\n");
}

/// Every struct shared with the host, in declaration order (a struct after those it contains).
pub fn structs() -> Vec<StructDef> {
    use layout::*;
    vec![
        StructDef::of::<GpuRobotParams>(),
        StructDef::of::<GpuTrajectory>(),
        StructDef::of::<GpuMetricSettings>(),
        StructDef::of::<GpuNetParams>(),
        StructDef::of::<GpuRobotIn>(),
        StructDef::of::<GpuDisturbance>(),
        StructDef::of::<GpuPlantRobot>(),
        StructDef::of::<GpuRobotState>(),
        StructDef::of::<GpuMetricAccumulator>(),
        StructDef::of::<GpuNetState>(),
        StructDef::of::<GpuDispatch>(),
    ]
}

/// Stages to which every tableau is padded on the device (the most of any method).
pub(crate) const PADDED_STAGES: usize = MAX_STAGES;

fn tableaux(out: &mut String) {
    let s = PADDED_STAGES;
    write_u32(
        out,
        "PADDED_STAGES",
        s as u32,
        "Stages of every padded tableau below.",
    );
    let tabs: Vec<_> = Method::ALL.iter().map(|&m| tableau(m)).collect();
    // A FSAL pair's last stage is the end state's evaluation, which the kernels keep apart.
    let kept = tabs
        .iter()
        .map(|t| t.b.len() - usize::from(t.fsal))
        .max()
        .unwrap_or(0);
    write_u32(
        out,
        "KEPT_STAGES",
        kept as u32,
        "Stages rk_step keeps in kq, kv: every method's but a FSAL pair's last, which is the \
         end state's evaluation (qd_new, out_q_ddot).",
    );
    let u32s = |f: &dyn Fn(&crate::physics::integrate::Tableau) -> u32| -> String {
        let v: Vec<String> = tabs.iter().map(|t| format!("{}u", f(t))).collect();
        v.join(", ")
    };
    let _ = writeln!(
        out,
        "// Butcher tableaux of integrate.rs padded to {s} stages, indexed at run time by method\n\
         // (METHOD_*) and stage: c[m * {s} + i], a[m * {} + i * {s} + j], b[m * {s} + i], and\n\
         // the error weights e[m * {s} + i] (zero for fixed-step methods); per method its stages,\n\
         // order (the step-size controller's exponent) and 1 where it is FSAL.",
        s * s
    );
    for (name, values) in [
        ("STAGES", u32s(&|t| t.b.len() as u32)),
        ("TAB_ORDER", u32s(&|t| t.order)),
        ("TAB_FSAL", u32s(&|t| u32::from(t.fsal))),
    ] {
        let _ = writeln!(
            out,
            "var<private> {name}: array<u32, {n}> = array<u32, {n}>({values});",
            n = tabs.len()
        );
    }
    let pad = |v: &[f64]| {
        let mut r = v.to_vec();
        r.resize(s, 0.0);
        r
    };
    let c: Vec<Vec<f64>> = tabs.iter().map(|t| pad(t.c)).collect();
    let mut a = Vec::new();
    for t in &tabs {
        for i in 0..s {
            a.push(pad(t.a.get(i).copied().unwrap_or(&[])));
        }
    }
    let b: Vec<Vec<f64>> = tabs.iter().map(|t| pad(t.b)).collect();
    let e: Vec<Vec<f64>> = tabs.iter().map(|t| pad(t.e)).collect();
    write_f32_array(out, "TAB_C", &c, "Nodes.");
    write_f32_array(
        out,
        "TAB_A",
        &a,
        "Coupling coefficients, a row per stage (a FSAL pair's last row equals its b).",
    );
    write_f32_array(out, "TAB_B", &b, "Weights.");
    write_f32_array(out, "TAB_E", &e, "Error weights b - b_hat.");
}

/// The prelude of the variant whose private arrays hold `capacity` robots.
pub fn prelude(capacity: u32) -> String {
    let mut out = String::from(
        "// Generated by src/engine/gpu/prelude.rs from the Rust definitions (layout.rs, \
         integrate.rs,\n// model, sensing.rs): edit those, not this. Every struct has a \
         #[repr(C)] twin named\n// with a `Gpu` prefix; tests::wgsl_layout_matches_rust checks \
         their offsets with naga.\n\n",
    );
    for s in structs() {
        write_struct(&mut out, &s);
    }

    out.push_str("// How a network's run stands (NetState::status).\n");
    for (name, v) in layout::STATUS_CODES {
        write_u32(&mut out, &format!("STATUS_{name}"), v, "");
    }
    out.push_str("// Control laws (NetParams::law), model::Law.\n");
    for law in Law::ALL {
        write_u32(
            &mut out,
            &format!("LAW_{}", law.name().to_uppercase()),
            layout::law_code(law),
            "",
        );
    }
    // Law::cancels_dynamics, for the inner stages' shortcut (control.wgsl).
    let cancel: Vec<String> = Law::ALL
        .iter()
        .filter(|l| l.cancels_dynamics())
        .map(|l| format!("law == LAW_{}", l.name().to_uppercase()))
        .collect();
    out.push_str(&format!(
        "// model::Law::cancels_dynamics: the error acceleration is -Kp e - Kd e_dot whatever the\n\
         // robot's dynamics.\nfn law_cancels_dynamics(law: u32) -> bool {{\n    return {};\n}}\n",
        if cancel.is_empty() { "false".to_string() } else { cancel.join(" || ") }
    ));
    out.push_str("// Integration methods (NetParams::method), model::Method.\n");
    for m in Method::ALL {
        write_u32(
            &mut out,
            &format!("METHOD_{}", m.name().to_uppercase()),
            layout::method_code(m),
            "",
        );
    }
    // Method::is_adaptive, for the kernels that take an error estimate (a code of no adaptive
    // method, known or not, has none).
    let adaptive: Vec<String> = Method::ALL
        .iter()
        .filter(|m| m.is_adaptive())
        .map(|m| format!("method == METHOD_{}", m.name().to_uppercase()))
        .collect();
    out.push_str(&format!(
        "// model::Method::is_adaptive: an embedded pair with its error estimate and step-size\n\
         // controller (step_adaptive).\nfn method_is_adaptive(method: u32) -> bool {{\n    return {};\n}}\n",
        if adaptive.is_empty() { "false".to_string() } else { adaptive.join(" || ") }
    ));
    out.push_str(
        "// Which one-sided value of a pulse a stage sees at an edge (disturbance::Side).\n",
    );
    for (name, side) in layout::SIDES {
        write_u32(
            &mut out,
            &format!("SIDE_{name}"),
            layout::side_code(side),
            "",
        );
    }
    out.push_str("// What a sensor-noise draw measures (sensing::Measured).\n");
    for (name, what) in Measured::ALL {
        write_u32(&mut out, &format!("MEASURED_{name}"), what as u32, "");
    }
    out.push('\n');

    write_u32(
        &mut out,
        "MAX_ROBOTS",
        capacity,
        "Robots the private arrays of this pipeline variant hold (pipelines.rs::CAPACITIES).",
    );
    write_u32(
        &mut out,
        "MAT_CACHE",
        mat_cache(capacity),
        "Floats of the private copies of M and M^-1 (pipelines.rs::mat_cache): the whole \
         matrix at capacity 4, else 1 and the kernels read storage.",
    );
    write_u32(
        &mut out,
        "LOOP_ROBOTS",
        loop_robots(capacity),
        "Robots the adaptive law's exact-mode loop holds in this variant (variant.rs::loop_robots).",
    );
    write_u32(
        &mut out,
        "LOOP_CACHE",
        loop_cache(capacity),
        "Floats of that loop's dense system, 2n rows of 2n + 1 (control.rs::adaptive_loop).",
    );
    let _ = writeln!(
        out,
        "// dense.rs: a pivot at most this marks the adaptive law's exact-mode loop singular.\n\
         const LOOP_PIVOT_TOL: f32 = {};",
        f32_literal(crate::physics::dense::LOOP_PIVOT_TOL)
    );
    write_u32(
        &mut out,
        "SPEC_ANY",
        ANY,
        "A SPEC_* value that leaves the setting to each network.",
    );
    write_u32(
        &mut out,
        "MAX_REJECTED",
        crate::physics::integrate::MAX_REJECTED,
        "integrate.rs: rejections in a row after which a network counts as diverged.",
    );
    let _ = writeln!(
        out,
        "// integrate.rs: a step under H_MIN_FRACTION max(duration, 1) s gives up.\n\
         const H_MIN_FRACTION: f32 = {};",
        f32_literal(crate::physics::integrate::H_MIN_FRACTION)
    );
    let ctl = crate::physics::integrate::CONTROLLER;
    let _ = writeln!(
        out,
        "// integrate.rs::next_step: safety factor, and the least and largest step ratios.\n\
         const STEP_SAFETY: f32 = {};\nconst STEP_SHRINK: f32 = {};\nconst STEP_GROW: f32 = {};",
        f32_literal(ctl.safety),
        f32_literal(ctl.min_ratio),
        f32_literal(ctl.max_ratio)
    );
    out.push_str(
        "// A trace sample: TRACE_HEAD floats (t, then p_des), then TRACE_ROBOT floats per robot\n\
         // at the offsets TRACE_Q, TRACE_Q_DOT, TRACE_P, TRACE_TAU (each an x, y pair).\n",
    );
    for (name, v) in layout::TRACE_OFFSETS {
        write_u32(&mut out, &format!("TRACE_{name}"), v as u32, "");
    }
    out.push('\n');
    tableaux(&mut out);
    out.push('\n');

    out.push_str(
        "// Bindings (layout.rs::BINDINGS): `_in` the kernels only read, `_out` they only write,\n\
         // `_io` they read and write (a network's state, kept between dispatches).\n",
    );
    for (i, b) in BINDINGS.iter().enumerate() {
        let space = match b.access {
            Access::Uniform => "uniform".to_string(),
            Access::Read => "storage, read".to_string(),
            Access::ReadWrite => "storage, read_write".to_string(),
        };
        let ty = if b.access == Access::Uniform {
            (b.element)()
        } else {
            format!("array<{}>", (b.element)())
        };
        let _ = writeln!(
            out,
            "@group(0) @binding({i}) var<{space}> {}: {ty};",
            b.name
        );
    }
    out.push('\n');

    out.push_str(
        "// Pipeline specialisation (pipelines.rs::Spec): a value other than SPEC_ANY fixes a\n\
         // setting for every network of the dispatch, and the compiler drops the code of the\n\
         // other values.\n",
    );
    for (name, doc) in Spec::OVERRIDES {
        wrapped(&mut out, doc);
        let _ = writeln!(out, "override {name}: u32 = {ANY}u;");
    }
    out
}

// The prelude against the whole source the pipelines compile (which holds it), in a file
// of its own below this one.
#[cfg(test)]
mod tests;
