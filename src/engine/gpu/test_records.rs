//! The records the test kernels of `shaders/tests.wgsl` write into `test_out`, defined once
//! here: each is a `gpu_struct!` whose WGSL twin, float count (`POSE_OUT_FLOATS`, ...) and
//! `store_pose_out(o, r)` function (its fields, in order, at `test_out[o..]`) are written in
//! front of the test kernels ([`test_prelude`]); the host reads them back by the same layout
//! (`check::harness`). A flag is 1.0 for true.

use super::prelude::write_struct;
use super::wgsl::{gpu_struct, StructDef, WgslStruct};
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
    /// G, the passive rates, and the kernel's singular flag.
    pub struct GpuDynamicsOut => DynamicsOut {
        pub d: [f32; 4],
        pub c: [f32; 4],
        pub g: [f32; 2],
        pub jp: [f32; 4],
        pub passive_rates: [f32; 2],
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
    }
}

gpu_struct! {
    /// `test_rk_step`, per network: 1 where the step succeeded; for dopri5 the error norm (-1
    /// where the end state is singular; 0 for the other methods).
    pub struct GpuStepNet => StepNet {
        pub ok: f32,
        pub err: f32,
    }
}

/// Every record, as the generator reads it.
pub fn records() -> Vec<StructDef> {
    vec![
        StructDef::of::<GpuTrigOut>(),
        StructDef::of::<GpuNoiseOut>(),
        StructDef::of::<GpuPoseOut>(),
        StructDef::of::<GpuDynamicsOut>(),
        StructDef::of::<GpuDesiredOut>(),
        StructDef::of::<GpuAccelRobot>(),
        StructDef::of::<GpuAccelNet>(),
        StructDef::of::<GpuStepRobot>(),
        StructDef::of::<GpuStepNet>(),
    ]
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

/// The WGSL of every record: its struct, its float count and its store function, which writes
/// the fields in Rust's order at the Rust offsets (a record is a run of f32s in `test_out`).
pub fn test_prelude() -> String {
    let mut out = String::from(
        "// ---- test records (generated from src/engine/gpu/test_records.rs) ----\n\n",
    );
    for r in records() {
        write_struct(&mut out, &r);
        let snake = snake(r.name);
        let floats = r.size / 4;
        let _ = writeln!(
            out,
            "const {}_FLOATS: u32 = {floats}u;\n",
            snake.to_ascii_uppercase()
        );
        let _ = writeln!(
            out,
            "// Writes a {} at test_out[o], {floats} floats.\nfn store_{snake}(o: u32, r: {}) {{",
            r.name, r.name
        );
        for m in &r.members {
            let at = m.offset / 4;
            let parts: Vec<String> = match m.size / 4 {
                1 => vec![format!("r.{}", m.name)],
                2 if m.wgsl == "vec2<f32>" => {
                    vec![format!("r.{}.x", m.name), format!("r.{}.y", m.name)]
                }
                n => (0..n).map(|k| format!("r.{}[{k}]", m.name)).collect(),
            };
            for (k, p) in parts.iter().enumerate() {
                let _ = writeln!(out, "    test_out[o + {}u] = {p};", at + k);
            }
        }
        out.push_str("}\n\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn store_functions_write_every_float_once_in_order() {
        let text = test_prelude();
        for r in records() {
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
    fn names_become_snake_case() {
        assert_eq!(snake("PoseOut"), "pose_out");
        assert_eq!(snake("AccelRobot"), "accel_robot");
    }
}
