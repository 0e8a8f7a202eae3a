//! The kernel harness: runs a test entry point of shaders/tests.wgsl over packed cases and
//! decodes its `test_out` records.

use crate::engine::gpu::layout::{GpuDispatch, GpuNetState};
use crate::engine::gpu::packing::Packed;
use crate::engine::gpu::test_records::*;
use crate::engine::gpu::variant::CAPACITIES;
use crate::engine::gpu::wgsl::WgslStruct;
use crate::engine::gpu::{GpuEngine, GpuError, Upload};
use crate::real::Vec2;

pub(super) fn f32v(v: &Vec2<f64>) -> [f32; 2] {
    [v[0] as f32, v[1] as f32]
}

/// Input records as the f32s of `test_in`.
pub(super) fn as_floats<T: WgslStruct>(records: &[T]) -> &[f32] {
    bytemuck::cast_slice(records)
}

/// f32 round trip: the CPU reference is fed exactly the inputs the GPU sees.
pub(super) fn r32(v: Vec2<f64>) -> Vec2<f64> {
    Vec2::new(v[0] as f32 as f64, v[1] as f32 as f64)
}

impl GpuEngine {
    /// Runs test entry point `entry` over `n_cases` cases; returns `test_out` (NaN-poisoned
    /// before the dispatch) and the net states.
    pub(crate) fn run_test_kernel(
        &self,
        entry: &str,
        packed: &Packed,
        test_in: &[f32],
        out_floats: usize,
        net_state: Option<&[GpuNetState]>,
    ) -> Result<(Vec<f32>, Vec<GpuNetState>), GpuError> {
        let n_cases = packed.nets.len() as u32;
        let bufs = self.upload(&Upload {
            packed,
            net_state,
            trace_floats: 0,
            test_in,
            test_out_floats: out_floats,
            dispatch: GpuDispatch {
                n_nets: 0,
                steps_per_dispatch: 0,
                n_cases,
                total_robots: packed.robots.len() as u32,
            },
        });
        let cap = packed.nets.iter().map(|n| n.n_robots).max().unwrap_or(1);
        let cap = *CAPACITIES.iter().find(|&&c| c >= cap).unwrap_or(&64);
        let p = self.pipelines.get(&self.device, entry, cap, 64, None)?;
        self.dispatch(&p, &bufs, n_cases.div_ceil(64), 1)?;
        let out = self.read_back(&bufs.test_out)?;
        let st = self.read_back(&bufs.net_state)?;
        Ok((out, st))
    }

    /// Runs per-case test kernel `entry`, one case per network of `packed`; returns its `R`
    /// records, one per case.
    pub(super) fn run_per_case<R: Record>(
        &self,
        entry: &str,
        packed: &Packed,
        test_in: &[f32],
    ) -> Result<Vec<R>, GpuError> {
        let floats = R::FLOATS * packed.nets.len();
        let (out, _) = self.run_test_kernel(entry, packed, test_in, floats, None)?;
        Ok(records(&out[..floats]))
    }

    /// Runs per-network test kernel `entry`, one case per network of `packed`; returns its `R`
    /// records, one per robot, and its `N` records, one per network.
    pub(super) fn run_per_network<R: Record, N: Record>(
        &self,
        entry: &str,
        packed: &Packed,
        test_in: &[f32],
    ) -> Result<PerNetwork<R, N>, GpuError> {
        let robot_floats = R::FLOATS * packed.robots.len();
        let floats = robot_floats + N::FLOATS * packed.nets.len();
        let (out, _) = self.run_test_kernel(entry, packed, test_in, floats, None)?;
        Ok(PerNetwork {
            robots: records(&out[..robot_floats]),
            nets: records(&out[robot_floats..floats]),
        })
    }
}

impl GpuNetState {
    /// A fresh row.
    pub(crate) fn zeroed_state() -> Self {
        bytemuck::Zeroable::zeroed()
    }
}

// ---------------------------------------------------------------------------------------------
// The test kernels' output records, decoded: their layouts are `engine::gpu::test_records`'s
// structs, whose WGSL twins and store functions the kernels write with.

/// One record of a test kernel's `test_out`, read as f64 (the checks compare in f64) and flags
/// (`1.0` is true).
pub(super) trait Record: Sized {
    /// The record as the kernel writes it.
    type Gpu: WgslStruct;
    /// f32s per record.
    const FLOATS: usize = floats::<Self::Gpu>();
    /// The decoded record.
    fn from_gpu(r: &Self::Gpu) -> Self;
    /// Decodes one record from `o`, `FLOATS` long.
    fn from_slice(o: &[f32]) -> Self {
        let r: Self::Gpu = bytemuck::pod_read_unaligned(bytemuck::cast_slice(&o[..Self::FLOATS]));
        Self::from_gpu(&r)
    }
}

/// `out` as consecutive records.
fn records<R: Record>(out: &[f32]) -> Vec<R> {
    out.chunks_exact(R::FLOATS).map(R::from_slice).collect()
}

fn pair(v: [f32; 2]) -> [f64; 2] {
    [v[0] as f64, v[1] as f64]
}

/// A 2x2 matrix written row-major, indexed `[row][col]` as nalgebra's `(row, col)`.
fn matrix(m: [f32; 4]) -> [[f64; 2]; 2] {
    [pair([m[0], m[1]]), pair([m[2], m[3]])]
}

/// What a per-network kernel writes: one `R` per robot, at its network's `robot_offset`, then
/// one `N` per network.
pub(super) struct PerNetwork<R, N> {
    pub robots: Vec<R>,
    pub nets: Vec<N>,
}

/// `test_trig`, per case of input `[x, y, x']`: `sin(x)`, `cos(x)`, `atan2(y, x')`.
pub(super) struct TrigOut {
    pub sin: f64,
    pub cos: f64,
    pub atan2: f64,
}

impl Record for TrigOut {
    type Gpu = GpuTrigOut;
    fn from_gpu(r: &GpuTrigOut) -> Self {
        TrigOut {
            sin: r.sin as f64,
            cos: r.cos as f64,
            atan2: r.atan2 as f64,
        }
    }
}

/// `test_noise`, per case: the Philox block's two words, and the two normals of `normal_pair`.
pub(super) struct NoiseOut {
    pub words: [u32; 2],
    pub z: [f64; 2],
}

impl Record for NoiseOut {
    type Gpu = GpuNoiseOut;
    fn from_gpu(r: &GpuNoiseOut) -> Self {
        let word = |hi: f32, lo: f32| ((hi as u32) << 16) | lo as u32;
        let h = r.halves;
        NoiseOut {
            words: [word(h[0], h[1]), word(h[2], h[3])],
            z: pair(r.z),
        }
    }
}

/// `test_measure`, per case: the measured joint pair and its quantised value.
pub(super) struct MeasureOut {
    pub measured: [f64; 2],
    pub quantised: [f64; 2],
}

impl Record for MeasureOut {
    type Gpu = GpuMeasureOut;
    fn from_gpu(r: &GpuMeasureOut) -> Self {
        MeasureOut {
            measured: pair(r.measured),
            quantised: pair(r.quantised),
        }
    }
}

/// `test_forward_kinematics`, per case: P (m), theta3, theta4 (rad, from atan2), whether the
/// robot assembles.
pub(super) struct PoseOut {
    pub p: [f64; 2],
    pub theta3: f64,
    pub theta4: f64,
    pub assembles: bool,
}

impl Record for PoseOut {
    type Gpu = GpuPoseOut;
    fn from_gpu(r: &GpuPoseOut) -> Self {
        PoseOut {
            p: pair(r.p),
            theta3: r.theta3 as f64,
            theta4: r.theta4 as f64,
            assembles: r.assembles == 1.0,
        }
    }
}

/// `test_reduced_dynamics`, per case: D, C, G, J_P, the passive rates, `J_P_dot q_dot` (the
/// kernel's singular flag is not compared: the cases keep `kappa <= 10`).
pub(super) struct DynamicsOut {
    pub d: [[f64; 2]; 2],
    pub c: [[f64; 2]; 2],
    pub g: [f64; 2],
    pub jp: [[f64; 2]; 2],
    pub passive_rates: [f64; 2],
    pub jp_dot_q_dot: [f64; 2],
}

impl Record for DynamicsOut {
    type Gpu = GpuDynamicsOut;
    fn from_gpu(r: &GpuDynamicsOut) -> Self {
        DynamicsOut {
            d: matrix(r.d),
            c: matrix(r.c),
            g: pair(r.g),
            jp: matrix(r.jp),
            passive_rates: pair(r.passive_rates),
            jp_dot_q_dot: pair(r.jp_dot_q_dot),
        }
    }
}

/// `test_desired`, per case: P_des, q_des, q_des_dot, q_des_ddot, whether the point is
/// reachable.
pub(super) struct DesiredOut {
    pub p: [f64; 2],
    pub q: [f64; 2],
    pub q_dot: [f64; 2],
    pub q_ddot: [f64; 2],
    pub reachable: bool,
}

impl Record for DesiredOut {
    type Gpu = GpuDesiredOut;
    fn from_gpu(r: &GpuDesiredOut) -> Self {
        DesiredOut {
            p: pair(r.p),
            q: pair(r.q),
            q_dot: pair(r.q_dot),
            q_ddot: pair(r.q_ddot),
            reachable: r.reachable == 1.0,
        }
    }
}

/// `test_network_accelerations`, per robot: q_ddot, tau, P.
pub(super) struct AccelRobot {
    pub q_ddot: [f64; 2],
    pub tau: [f64; 2],
    pub p: [f64; 2],
    pub z_dot: [f64; 2],
}

impl Record for AccelRobot {
    type Gpu = GpuAccelRobot;
    fn from_gpu(r: &GpuAccelRobot) -> Self {
        AccelRobot {
            q_ddot: pair(r.q_ddot),
            tau: pair(r.tau),
            p: pair(r.p),
            z_dot: pair(r.z_dot),
        }
    }
}

/// `test_network_accelerations`, per network: P_des, whether the evaluation succeeded.
pub(super) struct AccelNet {
    pub p_des: [f64; 2],
    pub ok: bool,
}

impl Record for AccelNet {
    type Gpu = GpuAccelNet;
    fn from_gpu(r: &GpuAccelNet) -> Self {
        AccelNet {
            p_des: pair(r.p_des),
            ok: r.ok == 1.0,
        }
    }
}

/// `test_rk_step`, per robot: the state after the step.
pub(super) struct StepRobot {
    pub q_new: [f64; 2],
    pub q_dot_new: [f64; 2],
    pub z_new: [f64; 2],
}

impl Record for StepRobot {
    type Gpu = GpuStepRobot;
    fn from_gpu(r: &GpuStepRobot) -> Self {
        StepRobot {
            q_new: pair(r.q_new),
            q_dot_new: pair(r.q_dot_new),
            z_new: pair(r.z_new),
        }
    }
}

/// `test_rk_step`, per network: whether the step succeeded, and for an adaptive method the
/// error norm (-1 where the end state is singular; 0 for the fixed-step methods).
pub(super) struct StepNet {
    pub ok: bool,
    pub err: f64,
}

impl Record for StepNet {
    type Gpu = GpuStepNet;
    fn from_gpu(r: &GpuStepNet) -> Self {
        StepNet {
            ok: r.ok == 1.0,
            err: r.err as f64,
        }
    }
}
