//! The records the test kernels of `shaders/tests.wgsl` write into `test_out`, defined once
//! here: each is a `gpu_struct!` whose WGSL twin, float count (`POSE_OUT_FLOATS`, ...) and
//! `store_pose_out(o, r)` function (its fields, in order, at `test_out[o..]`) are written in
//! front of the test kernels ([`test_prelude`]); the host reads them back by the same layout
//! (`check::harness`). The inputs the kernels read from `test_in` are records too, read by
//! `load_pose_in(o)` functions and packed by the checks with bytemuck. A flag is 1.0 for true.

use super::prelude::write_struct;
use super::wgsl::{gpu_struct, Member, StructDef, WgslStruct};
use std::fmt::Write;

gpu_struct! {
    /// `test_trig`, per case: the device's sin(x), cos(x), atan2(y, x').
    pub struct GpuTrigOut => TrigOut {
        pub sin: f32,
        pub cos: f32,
        pub atan2: f32,
    }
}

gpu_struct! {
    /// `test_noise`, per case: the Philox block's two words as four 16-bit halves (x0 hi, x0 lo,
    /// x1 hi, x1 lo; exact in f32), then `normal_pair`'s two normals.
    pub struct GpuNoiseOut => NoiseOut {
        pub halves: [f32; 4],
        pub z: [f32; 2],
    }
}

gpu_struct! {
    /// `test_measure`, per case: `measure`'s value of the joint pair, then `quantise` of that
    /// value at the case's resolution (rad or rad/s).
    pub struct GpuMeasureOut => MeasureOut {
        pub measured: [f32; 2],
        pub quantised: [f32; 2],
    }
}

gpu_struct! {
    /// `test_forward_kinematics`, per case: P (m), theta3, theta4 (rad, from atan2), 1 where the
    /// robot assembles.
    pub struct GpuPoseOut => PoseOut {
        pub p: [f32; 2],
        pub theta3: f32,
        pub theta4: f32,
        pub assembles: f32,
    }
}

gpu_struct! {
    /// `test_reduced_dynamics`, per case: D, C and J_P row-major (as nalgebra's `(row, col)`),
    /// G, the passive rates, J_P_dot q_dot, and the kernel's singular flag.
    pub struct GpuDynamicsOut => DynamicsOut {
        pub d: [f32; 4],
        pub c: [f32; 4],
        pub g: [f32; 2],
        pub jp: [f32; 4],
        pub passive_rates: [f32; 2],
        pub jp_dot_q_dot: [f32; 2],
        pub singular: f32,
    }
}

gpu_struct! {
    /// `test_desired`, per case: P_des, q_des, q_des_dot, q_des_ddot, 1 where the point is
    /// reachable.
    pub struct GpuDesiredOut => DesiredOut {
        pub p: [f32; 2],
        pub q: [f32; 2],
        pub q_dot: [f32; 2],
        pub q_ddot: [f32; 2],
        pub reachable: f32,
    }
}

gpu_struct! {
    /// `test_network_accelerations`, per robot: q_ddot, tau, P.
    pub struct GpuAccelRobot => AccelRobot {
        pub q_ddot: [f32; 2],
        pub tau: [f32; 2],
        pub p: [f32; 2],
        /// The integral's rate `e` (rad; 0 where the network does not integrate).
        pub z_dot: [f32; 2],
    }
}

gpu_struct! {
    /// `test_network_accelerations`, per network: P_des, 1 where the evaluation succeeded.
    pub struct GpuAccelNet => AccelNet {
        pub p_des: [f32; 2],
        pub ok: f32,
    }
}

gpu_struct! {
    /// `test_rk_step`, per robot: the state after the step.
    pub struct GpuStepRobot => StepRobot {
        pub q_new: [f32; 2],
        pub q_dot_new: [f32; 2],
        /// The integral after the step (rad s; 0 where the network does not integrate).
        pub z_new: [f32; 2],
    }
}

gpu_struct! {
    /// `test_rk_step`, per network: 1 where the step succeeded; for an adaptive method the error
    /// norm (-1 where the end state is singular; 0 for the fixed-step methods).
    pub struct GpuStepNet => StepNet {
        pub ok: f32,
        pub err: f32,
    }
}

// ---- The inputs: what each test kernel reads from `test_in`, by the same kind of layout. ----

gpu_struct! {
    /// `test_trig`, per case: sin and cos are taken of `x`, atan2 of `(y, x_atan)`.
    pub struct GpuTrigIn => TrigIn {
        pub x: f32,
        pub y: f32,
        pub x_atan: f32,
    }
}

gpu_struct! {
    /// `test_noise`, per case: the key as two 16-bit halves (hi, lo), the robot, what is
    /// measured (MEASURED_*) and the control instant m (integers, exact in f32).
    pub struct GpuNoiseIn => NoiseIn {
        pub key_hi: f32,
        pub key_lo: f32,
        pub robot: f32,
        pub what: f32,
        pub m: f32,
    }
}

gpu_struct! {
    /// `test_measure`, per case: the true joint pair x (rad or rad/s), the noise level sigma,
    /// noisy (1 or 0), then the key, robot, what and m as `NoiseIn`, and the encoder's
    /// resolution delta (0: none).
    pub struct GpuMeasureIn => MeasureIn {
        pub x: [f32; 2],
        pub sigma: f32,
        pub noisy: f32,
        pub key_hi: f32,
        pub key_lo: f32,
        pub robot: f32,
        pub what: f32,
        pub m: f32,
        pub delta: f32,
    }
}

gpu_struct! {
    /// `test_forward_kinematics`, per case: the active joint angles q (rad).
    pub struct GpuPoseIn => PoseIn {
        pub q: [f32; 2],
    }
}

gpu_struct! {
    /// A robot's joint state: q (rad), q_dot (rad/s). `test_reduced_dynamics` reads one per
    /// case, `test_network_accelerations` one per robot.
    pub struct GpuJointStateIn => JointStateIn {
        pub q: [f32; 2],
        pub q_dot: [f32; 2],
        /// The exact mode's `pid` integral (rad s; read where the network integrates).
        pub z: [f32; 2],
    }
}

gpu_struct! {
    /// `test_desired`, per case: the time t (s).
    pub struct GpuDesiredIn => DesiredIn {
        pub t: f32,
    }
}

gpu_struct! {
    /// `test_network_accelerations`, per network: the stage time t (s) and the side its
    /// pulses are seen from (SIDE_*). Every network's record comes first, then each robot's
    /// `JointStateIn` in robot order.
    pub struct GpuAccelIn => AccelIn {
        pub t: f32,
        pub side: f32,
    }
}

gpu_struct! {
    /// `test_rk_step`, per network: the step's start t and length h (s). Every network's
    /// record comes first, then each robot's `StepStateIn` in robot order.
    pub struct GpuStepIn => StepIn {
        pub t: f32,
        pub h: f32,
    }
}

gpu_struct! {
    /// `test_rk_step`, per robot: q (rad), q_dot (rad/s) and q_ddot (rad/s^2) at the step's
    /// start.
    pub struct GpuStepStateIn => StepStateIn {
        pub q: [f32; 2],
        pub q_dot: [f32; 2],
        pub q_ddot: [f32; 2],
        /// The exact mode's `pid` integral (rad s) and its rate (rad).
        pub z: [f32; 2],
        pub z_dot: [f32; 2],
    }
}

gpu_struct! {
    /// `test_metrics`, per recorded sample (from the network's `trace_offset`): its time t and
    /// step length dt (s), P_des (m); each robot's `SampleRobotIn` follows.
    pub struct GpuSampleIn => SampleIn {
        pub t: f32,
        pub dt: f32,
        pub p_des: [f32; 2],
    }
}

gpu_struct! {
    /// `test_metrics`, per robot of a sample: P (m), tau (N m).
    pub struct GpuSampleRobotIn => SampleRobotIn {
        pub p: [f32; 2],
        pub tau: [f32; 2],
    }
}

/// Every output record, as the generator reads it.
pub fn outputs() -> Vec<StructDef> {
    vec![
        StructDef::of::<GpuTrigOut>(),
        StructDef::of::<GpuNoiseOut>(),
        StructDef::of::<GpuMeasureOut>(),
        StructDef::of::<GpuPoseOut>(),
        StructDef::of::<GpuDynamicsOut>(),
        StructDef::of::<GpuDesiredOut>(),
        StructDef::of::<GpuAccelRobot>(),
        StructDef::of::<GpuAccelNet>(),
        StructDef::of::<GpuStepRobot>(),
        StructDef::of::<GpuStepNet>(),
    ]
}

/// Every input record.
pub fn inputs() -> Vec<StructDef> {
    vec![
        StructDef::of::<GpuTrigIn>(),
        StructDef::of::<GpuNoiseIn>(),
        StructDef::of::<GpuMeasureIn>(),
        StructDef::of::<GpuPoseIn>(),
        StructDef::of::<GpuJointStateIn>(),
        StructDef::of::<GpuDesiredIn>(),
        StructDef::of::<GpuAccelIn>(),
        StructDef::of::<GpuStepIn>(),
        StructDef::of::<GpuStepStateIn>(),
        StructDef::of::<GpuSampleIn>(),
        StructDef::of::<GpuSampleRobotIn>(),
    ]
}

/// The floats of a record's field as a store function names them: `r.p.x`, `r.p.y`,
/// `r.theta3`, `r.d[0]`, ...
fn parts(m: &Member) -> Vec<String> {
    match m.size / 4 {
        1 => vec![format!("r.{}", m.name)],
        2 if m.wgsl == "vec2<f32>" => {
            vec![format!("r.{}.x", m.name), format!("r.{}.y", m.name)]
        }
        n => (0..n).map(|k| format!("r.{}[{k}]", m.name)).collect(),
    }
}

/// f32s in one record of `T`.
pub const fn floats<T: WgslStruct>() -> usize {
    std::mem::size_of::<T>() / 4
}

/// `PoseOut` -> `pose_out`.
fn snake(name: &str) -> String {
    let mut s = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_ascii_uppercase() {
            if i > 0 {
                s.push('_');
            }
            s.push(c.to_ascii_lowercase());
        } else {
            s.push(c);
        }
    }
    s
}

/// Writes a record's WGSL struct and its `*_FLOATS` count; returns its snake-case name and
/// the count.
fn write_record(out: &mut String, r: &StructDef) -> (String, usize) {
    write_struct(out, r);
    let snake = snake(r.name);
    let floats = r.size / 4;
    let _ = writeln!(
        out,
        "const {}_FLOATS: u32 = {floats}u;\n",
        snake.to_ascii_uppercase()
    );
    (snake, floats)
}

/// The WGSL of every record: its struct, its float count, and for an output its store
/// function, for an input its load function, which write or read the fields in Rust's order
/// at the Rust offsets (a record is a run of f32s in `test_out` or `test_in`).
pub fn test_prelude() -> String {
    let mut out = String::from(
        "// ---- test records (generated from src/engine/gpu/test_records.rs) ----\n\n",
    );
    for r in outputs() {
        let (snake, floats) = write_record(&mut out, &r);
        let _ = writeln!(
            out,
            "// Writes a {} at test_out[o], {floats} floats.\nfn store_{snake}(o: u32, r: {}) {{",
            r.name, r.name
        );
        for m in &r.members {
            let at = m.offset / 4;
            for (k, p) in parts(m).iter().enumerate() {
                let _ = writeln!(out, "    test_out[o + {}u] = {p};", at + k);
            }
        }
        out.push_str("}\n\n");
    }
    for r in inputs() {
        let (snake, floats) = write_record(&mut out, &r);
        let _ = writeln!(
            out,
            "// Reads a {} from test_in[o], {floats} floats.\nfn load_{snake}(o: u32) -> {} {{\n    return {}(",
            r.name, r.name, r.name
        );
        for m in &r.members {
            let at = m.offset / 4;
            let n = m.size / 4;
            let floats: Vec<String> = (0..n)
                .map(|k| format!("test_in[o + {}u]", at + k))
                .collect();
            let value = if n == 1 {
                floats[0].clone()
            } else {
                format!("{}({})", m.wgsl, floats.join(", "))
            };
            let _ = writeln!(out, "        {value},");
        }
        out.push_str("    );\n}\n\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn store_functions_write_every_float_once_in_order() {
        let text = test_prelude();
        for r in outputs() {
            let name = format!("fn store_{}(", snake(r.name));
            let body = &text[text.find(&name).expect("a store function")..];
            let body = &body[..body.find("\n}\n").unwrap()];
            let written: Vec<usize> = body
                .lines()
                .filter_map(|l| l.trim().strip_prefix("test_out[o + "))
                .map(|l| l[..l.find('u').unwrap()].parse().unwrap())
                .collect();
            assert_eq!(written, (0..r.size / 4).collect::<Vec<_>>(), "{}", r.name);
        }
    }

    #[test]
    fn load_functions_read_every_float_once_in_order() {
        let text = test_prelude();
        for r in inputs() {
            let name = format!("fn load_{}(", snake(r.name));
            let body = &text[text.find(&name).expect("a load function")..];
            let body = &body[..body.find("\n}\n").unwrap()];
            let read: Vec<usize> = body
                .split("test_in[o + ")
                .skip(1)
                .map(|l| l[..l.find('u').unwrap()].parse().unwrap())
                .collect();
            assert_eq!(read, (0..r.size / 4).collect::<Vec<_>>(), "{}", r.name);
        }
    }

    #[test]
    fn names_become_snake_case() {
        assert_eq!(snake("PoseOut"), "pose_out");
        assert_eq!(snake("AccelRobot"), "accel_robot");
    }
}
