//! The GPU engine: WGSL compute kernels (`shaders/*.wgsl`) driven by wgpu that step thousands of
//! networks at once in f32 and return the same metric rows as [`crate::engine::cpu`].
//!
//! Layout: one invocation steps one network (all its robots, the coupled solve included) for
//! `steps_per_dispatch` steps; the state stays in storage buffers between dispatches, and only
//! the metric rows come back, through a staging buffer, when the batch is done. Networks are
//! grouped by size into pipeline variants whose private arrays hold 4, 16 or 64 robots, and by
//! entry point: `step` for the fixed-step methods, `step_adaptive` for the adaptive ones, whose
//! networks each keep their own clock and step size on the device (the host reads the rows
//! back between rounds of dispatches only to learn whether any network is still running).
//! BENCHMARKS.md ("GPU kernel layout") has the measurements behind these choices.

mod buffers;
mod context;
pub(crate) mod layout;
mod options;
pub(crate) mod packing;
pub(crate) mod pipelines;
pub(crate) mod prelude;
pub(crate) mod test_records;
pub(crate) mod variant;
pub(crate) mod wgsl;

pub(crate) use buffers::{Buffers, Upload};
pub use context::{best_adapter, list_adapters, AdapterReport};
pub use options::GpuOptions;

use crate::model::{Law, Method, Network};
use crate::physics::metrics::Metrics;
use crate::physics::trace::{Trace, TracePoint};
use layout::*;
use packing::{finish, network_bytes, Packed};
use pipelines::Pipelines;
use std::fmt;
pub use variant::Spec;
pub(crate) use variant::MAX_LOOP_ROBOTS;
use variant::{CAPACITIES, MAX_ROBOTS};

/// Why the GPU engine cannot do what was asked: no adapter (or none of the name asked for), a
/// device that refuses, a row it cannot run, a shader that does not compile, a dispatch that
/// fails.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum GpuError {
    /// wgpu finds no adapter; its reason.
    #[error("no GPU adapter found: {0}")]
    NoAdapter(String),
    /// No adapter's name holds the text asked for.
    #[error("no GPU adapter matches {wanted:?}; found: {}", if .found.is_empty() { "none".to_string() } else { .found.join(", ") })]
    NoMatch {
        /// The text asked for (`--adapter`).
        wanted: String,
        /// The adapters' names.
        found: Vec<String>,
    },
    /// The device cannot be opened; wgpu's reason.
    #[error("cannot open the GPU device: {0}")]
    Device(String),
    /// A workgroup larger than the device takes.
    #[error("a workgroup of {asked} invocations is more than this device takes ({most})")]
    Workgroup {
        /// Invocations asked for.
        asked: u32,
        /// The device's most.
        most: u32,
    },
    /// A row the GPU engine cannot run (in a batch: its index), and why.
    #[error("{}{why}", .row.map_or(String::new(), |r| format!("row {r}: ")))]
    Unfit {
        /// Its index in the batch, if it is one row's.
        row: Option<usize>,
        /// What it needs that the GPU engine has not.
        why: String,
    },
    /// A WGSL shader that does not compile: naga's messages.
    #[error("WGSL shader {label} failed to compile:\n{}", .messages.join("\n"))]
    Shader {
        /// The shader.
        label: String,
        /// naga's messages.
        messages: Vec<String>,
    },
    /// A compute pipeline the device refuses.
    #[error("compute pipeline {entry} (MAX_ROBOTS = {capacity}, workgroup {workgroup}, {spec}): {message}")]
    Pipeline {
        /// The kernel.
        entry: String,
        /// The variant's robot capacity.
        capacity: u32,
        /// The workgroup size.
        workgroup: u32,
        /// The specialisation, or `generic`.
        spec: String,
        /// wgpu's message.
        message: String,
    },
    /// A dispatch, a wait or a read-back that failed: what was being done, wgpu's words.
    #[error("{what}: {message}")]
    Failed {
        /// What was being done (`GPU dispatch failed`, `cannot map the read-back buffer`).
        what: &'static str,
        /// wgpu's words.
        message: String,
    },
    /// A network that did not end on the device.
    #[error("a network did not finish on the device (status {status}, {steps} steps)")]
    Unfinished {
        /// Its status code.
        status: u32,
        /// The steps it took.
        steps: u32,
    },
    /// Adaptive networks still running after every try.
    #[error("adaptive networks still running on the device after {tries} tries each")]
    StillRunning {
        /// The tries each had.
        tries: u64,
    },
    /// The same error, in the context `what` (`--engine gpu`, `check`).
    #[error("{what}: {source}")]
    In {
        /// The context.
        what: String,
        /// The error.
        source: Box<GpuError>,
    },
}

impl GpuError {
    /// The same error in the context `what`.
    pub fn context(self, what: impl fmt::Display) -> GpuError {
        GpuError::In {
            what: what.to_string(),
            source: Box::new(self),
        }
    }
}

/// The GPU engine: one device, its pipelines, reused for every batch.
pub struct GpuEngine {
    adapter: wgpu::Adapter,
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    pub(crate) pipelines: Pipelines,
    options: GpuOptions,
    /// Device buffers kept from chunk to chunk.
    pool: buffers::SharedPool,
}

const NAN_BITS: u32 = 0x7fc0_0000;

/// Mesa's llvmpipe/lavapipe (gallivm `LP_MAX_TGSI_LOOP_ITERATIONS`) gives each invocation one
/// loop limiter shared by all its loops: after 65535 loop iterations in total, every loop exits at
/// once and the kernel silently computes garbage. An "invocation" there is a SIMD group of 8
/// lanes, whose every loop runs until its last lane is done. A dispatch therefore takes no more steps than
/// fit in this budget (with a margin); other drivers lose nothing but a few dispatches.
pub(crate) const LOOP_BUDGET: u64 = 65535 * 9 / 10;

/// An over-estimate of the loop iterations (all loops of the kernel) of one step of a network of
/// `n` robots, `n_dist` pulses and `stages` stages: per evaluation `tracking_errors` and
/// `coupled_accelerations` (n^2 each) plus per-robot loops; the stage sums of `rk_step`; the
/// pairwise `sample`.
pub(crate) fn loop_iterations_per_step(n: u64, n_dist: u64, stages: u64) -> u64 {
    stages * (2 * n * n + (6 + n_dist) * n) + stages * (stages + 3) * n + n * n + 16 * n + 8
}

/// As [`loop_iterations_per_step`] for a network in the plant mode (plant.wgsl): per stage the
/// plants (n robots, their pulses), the stage sums of `rk_step`, and per step end one control
/// instant at most (measurement with two 10-round Philox blocks per robot, each robot's row
/// over its neighbours), the evaluation and the sample.
pub(crate) fn plant_loop_iterations_per_step(n: u64, n_dist: u64, stages: u64) -> u64 {
    stages * (2 + n_dist) * n + stages * (stages + 3) * n + 3 * n * n + 48 * n + 8
}

/// The loop iterations of one evaluation's dense solve under the adaptive law in the exact mode
/// (`solve_augmented` of `2n` unknowns: the row exchanges and the elimination, `(2n)^3 / 3`
/// each at most, the back substitution, and filling the system).
pub(crate) fn dense_loop_iterations(n: u64) -> u64 {
    let m = 2 * n;
    2 * m * m * m / 3 + 3 * m * m + 4 * n + 8
}

/// As [`loop_iterations_per_step`] for one try of `step_adaptive` with a pair of `stages`
/// stages: its inner stages, the end evaluation and, on a pulse edge, one more (counted as
/// `stages + 1` stages), the error norm and the search for the next edge.
pub(crate) fn loop_iterations_per_try(n: u64, n_dist: u64, stages: u64) -> u64 {
    loop_iterations_per_step(n, n_dist, stages + 1) + stages * n + 2 * n_dist + 2
}

/// The most dispatches of `step_adaptive` between two read-backs of the rows (a read-back is
/// 72 bytes per network; 256 dispatches are 16,000 tries of a 4-robot network).
pub(crate) const ADAPTIVE_ROUND: u32 = 256;

/// The entry point that steps `net`: `step_adaptive` for an adaptive method, `step` for the
/// others.
pub(crate) fn entry_point(net: &Network) -> &'static str {
    if net.stepping.method.is_adaptive() {
        "step_adaptive"
    } else {
        "step"
    }
}

/// The tightest relative tolerance the f32 engine takes for an adaptive method. Below it the
/// error estimate of a step measures the rounding of the f32 stages (sin/cos on the device err
/// by up to 5e-6 on lavapipe), not truncation: on 1,000 random paper networks under `dopri5`
/// rtol 1e-6 took 19 % more steps than the f64 CPU engine and moved tau_rms by 12 %, 1e-7 four
/// times the steps, against 0.3 % and 0.5 % at 1e-5 (BENCHMARKS.md).
pub const ADAPTIVE_MIN_RTOL: f64 = 1e-5;

/// The tightest absolute tolerance the f32 engine takes for an adaptive method (rad, rad/s):
/// about half an f32 ulp of an angle of pi. At 1e-10 robots coming to rest gave up (rounding
/// read as error).
pub const ADAPTIVE_MIN_ATOL: f64 = 1e-7;

/// Why the GPU engine does not run the adaptive `method` at these tolerances (`None`: it does).
pub(crate) fn adaptive_unfit(method: Method, rtol: f64, atol: f64) -> Option<String> {
    // Compared as the device sees them: 1e-5 itself rounds to just below 1e-5 in f32.
    let below = |x: f64, floor: f64| (x as f32) < (floor as f32);
    (below(rtol, ADAPTIVE_MIN_RTOL) || below(atol, ADAPTIVE_MIN_ATOL)).then(|| {
        format!(
            "{} at integrator.rtol = {rtol:e}, integrator.atol = {atol:e} asks for more than \
             the f32 GPU engine resolves (it takes rtol >= {ADAPTIVE_MIN_RTOL:e}, atol >= \
             {ADAPTIVE_MIN_ATOL:e}: below them its error estimate measures rounding, not \
             truncation); use --engine cpu (f64), or loosen the tolerances",
            method.name()
        )
    })
}

/// Networks (indices) by the step pipeline that runs them: (capacity, entry point,
/// specialisation).
type Groups = std::collections::BTreeMap<(u32, &'static str, Option<Spec>), Vec<usize>>;

/// Robot-stage evaluations of a run of `net`: robots x steps x stages (for an adaptive method,
/// of a run at its largest step, the fewest it may take).
pub(crate) fn stage_evaluations(net: &Network) -> u64 {
    (net.robots() * net.stepping.fixed_steps() * net.stepping.method.stages()) as u64
}

impl GpuEngine {
    /// Opens the best adapter, or the first whose name contains `adapter`. Err when no adapter
    /// exists (the CPU fallback's cue) or the name matches none.
    pub fn new(adapter: Option<&str>) -> Result<GpuEngine, GpuError> {
        Self::with_options(adapter, GpuOptions::default())
    }

    /// As [`GpuEngine::new`] with explicit tuning.
    pub fn with_options(adapter: Option<&str>, options: GpuOptions) -> Result<GpuEngine, GpuError> {
        let inst = context::instance();
        let adapter = context::pick(&inst, adapter)?;
        let (device, queue) = context::device(&adapter)?;
        let l = device.limits();
        let most = l
            .max_compute_invocations_per_workgroup
            .min(l.max_compute_workgroup_size_x);
        if options.workgroup_size > most {
            return Err(GpuError::Workgroup {
                asked: options.workgroup_size,
                most,
            });
        }
        let pipelines = Pipelines::new(&device, options.shader_checks);
        let engine = GpuEngine {
            adapter,
            device,
            queue,
            pipelines,
            options,
            pool: Default::default(),
        };
        // Compile the common variant now so that a broken shader fails here, with naga's text.
        engine.pipelines.get(
            &engine.device,
            "step",
            CAPACITIES[0],
            options.workgroup_size,
            None,
        )?;
        Ok(engine)
    }

    /// Seconds spent compiling shaders and pipelines so far (at its creation, and of each
    /// variant on first use).
    pub(crate) fn compile_s(&self) -> f64 {
        self.pipelines.compile_s()
    }

    /// The tuning it runs with.
    pub fn options(&self) -> GpuOptions {
        self.options
    }

    /// "name (backend, device type)".
    pub fn adapter_summary(&self) -> String {
        let i = self.adapter.get_info();
        format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
    }

    /// The adapter's full report.
    pub(crate) fn adapter_report(&self) -> AdapterReport {
        context::report(&self.adapter)
    }

    /// Compiles a WGSL source on this device (for tests of the error path).
    #[doc(hidden)]
    pub fn compile_wgsl_for_test(&self, src: &str) -> Result<(), GpuError> {
        pipelines::compile(&self.device, "test source", src).map(|_| ())
    }

    fn validate(nets: &[Network]) -> Result<(), GpuError> {
        for (i, n) in nets.iter().enumerate() {
            let st = &n.stepping;
            if st.method.is_adaptive() {
                if let Some(why) = adaptive_unfit(st.method, st.rtol, st.atol) {
                    return Err(GpuError::Unfit { row: Some(i), why });
                }
            }
            let r = n.robots();
            if n.law == Law::Adaptive && n.plant.is_none() && r > MAX_LOOP_ROBOTS {
                return Err(GpuError::Unfit {
                    row: Some(i),
                    why: format!(
                        "the GPU engine runs the adaptive law's exact mode (a dense loop of 2n \
                         unknowns per evaluation) for networks of at most {MAX_LOOP_ROBOTS} \
                         robots, got {r}; use --engine cpu or plant.mode = \"plant\""
                    ),
                });
            }
            if r == 0 || r > MAX_ROBOTS {
                return Err(GpuError::Unfit {
                    row: Some(i),
                    why: format!(
                        "the GPU engine takes networks of 1 to {MAX_ROBOTS} robots, got {r}; use --engine cpu"
                    ),
                });
            }
            if n.stepping.fixed_steps() > u32::MAX as usize / 2 {
                return Err(GpuError::Unfit {
                    row: Some(i),
                    why: "too many steps for the GPU engine".into(),
                });
            }
        }
        Ok(())
    }

    fn capacity_for(&self, robots: usize) -> u32 {
        if let Some(c) = self.options.capacity {
            if robots <= c as usize {
                return c;
            }
        }
        *CAPACITIES
            .iter()
            .find(|&&c| c as usize >= robots)
            .expect("validated")
    }

    /// The networks of `nets` by the pipeline that runs them: capacity and specialisation
    /// (for groups of at least `min_work` stage evaluations).
    fn groups(&self, nets: &[Network], min_work: u64) -> Groups {
        let mut by_spec = Groups::new();
        for (i, n) in nets.iter().enumerate() {
            let cap = self.capacity_for(n.robots());
            by_spec
                .entry((cap, entry_point(n), Some(Spec::of(n, cap))))
                .or_default()
                .push(i);
        }
        // Groups too small to pay for their own compilation share the generic pipeline.
        let mut groups = Groups::new();
        for ((cap, entry, spec), idx) in by_spec {
            let work: u64 = idx.iter().map(|&i| stage_evaluations(&nets[i])).sum();
            let spec = spec.filter(|_| work >= min_work);
            groups.entry((cap, entry, spec)).or_default().extend(idx);
        }
        groups
    }

    /// Compiles every pipeline that [`GpuEngine::run_batch`] will use for `nets` (a benchmark
    /// calls this so that it times the running, not the compiling).
    pub fn prepare(&self, nets: &[Network]) -> Result<(), GpuError> {
        Self::validate(nets)?;
        for (cap, entry, spec) in self
            .groups(nets, self.options.specialise_min_work)
            .into_keys()
        {
            self.pipelines
                .get(&self.device, entry, cap, self.options.workgroup_size, spec)?;
        }
        Ok(())
    }

    /// Runs a batch; rows in input order. f32 on the device.
    pub fn run_batch(&self, nets: &[Network]) -> Result<Vec<Metrics>, GpuError> {
        self.run_batch_with(nets, self.options.specialise_min_work)
    }

    /// [`GpuEngine::run_batch`] with specialised pipelines for every group of at least
    /// `min_work` stage evaluations (0: every group; `u64::MAX`: none).
    pub fn run_batch_with(
        &self,
        nets: &[Network],
        min_work: u64,
    ) -> Result<Vec<Metrics>, GpuError> {
        Self::validate(nets)?;
        let mut out: Vec<Option<Metrics>> = vec![None; nets.len()];
        for ((cap, entry, spec), idx) in self.groups(nets, min_work) {
            // Plant-mode and exact networks run through different loops: in one SIMD group
            // every lane would wait through both, on the group's one loop budget (LOOP_BUDGET).
            let (plant, exact): (Vec<usize>, Vec<usize>) =
                idx.iter().partition(|&&i| nets[i].plant.is_some());
            for part in [exact, plant].iter().filter(|p| !p.is_empty()) {
                for chunk in self.split(nets, part) {
                    let rows = self.run_chunk(nets, &chunk, entry, cap, spec, None)?.0;
                    for (k, &i) in chunk.iter().enumerate() {
                        out[i] = Some(rows[k]);
                    }
                }
            }
        }
        Ok(out.into_iter().map(|m| m.expect("every row run")).collect())
    }

    /// The metric samples of one network, every `every`-th (sample 0 at t = 0 included), as
    /// [`Trace`]; torques, positions and states are the kernel's f32 values widened.
    pub fn trace(&self, net: &Network, every: usize) -> Result<Trace, GpuError> {
        Self::validate(std::slice::from_ref(net))?;
        let every = every.max(1);
        let cap = self.capacity_for(net.robots());
        let entry = entry_point(net);
        // Room for the samples of a run at the largest step; an adaptive run that took more
        // steps runs again with room for all of them (it is deterministic).
        let mut samples = net.stepping.fixed_steps() / every + 1;
        let (rows, tr) = loop {
            // One network never pays for a specialised compilation.
            let (rows, tr) = self.run_chunk(
                std::slice::from_ref(net),
                &[0],
                entry,
                cap,
                None,
                Some((every, samples)),
            )?;
            let needed = rows[0].steps as usize / every + 1;
            if needed <= samples {
                break (rows, tr);
            }
            samples = needed;
        };
        let n = net.robots();
        let rec = trace_record(n);
        let taken = rows[0].steps as usize + 1; // samples 0..=steps were taken
        let mut trace = Trace::new(net);
        for k in (0..taken).step_by(every) {
            let r = &tr[(k / every) * rec..(k / every + 1) * rec];
            let pair = |at: usize| [r[at] as f64, r[at + 1] as f64];
            let robots = |field: usize| -> Vec<[f64; 2]> {
                (0..n)
                    .map(|i| pair(TRACE_HEAD + TRACE_ROBOT * i + field))
                    .collect()
            };
            // A slot the controller has not written yet reads as the estimate's start, 0.
            let m_hat: Vec<f64> = match trace.estimates() {
                true => (0..n)
                    .map(|i| r[TRACE_HEAD + TRACE_ROBOT * i + TRACE_M_HAT] as f64)
                    .map(|m| if m.is_finite() { m } else { 0.0 })
                    .collect(),
                false => Vec::new(),
            };
            trace.points.push(
                TracePoint::new(
                    r[0] as f64,
                    pair(TRACE_P_DES),
                    robots(TRACE_Q),
                    robots(TRACE_Q_DOT),
                    robots(TRACE_P),
                    robots(TRACE_TAU),
                )
                .with_estimate(m_hat),
            );
        }
        Ok(trace)
    }

    /// Splits `idx` into chunks that fit the device's buffer and dispatch limits.
    fn split(&self, nets: &[Network], idx: &[usize]) -> Vec<Vec<usize>> {
        let l = self.device.limits();
        let cap_bytes = (l.max_storage_buffer_binding_size).min(l.max_buffer_size);
        let max_nets =
            l.max_compute_workgroups_per_dimension as u64 * self.options.workgroup_size as u64;
        let mut chunks = Vec::new();
        let mut cur = Vec::new();
        let mut used = [0u64; 9];
        for &i in idx {
            let add = network_bytes(&nets[i]);
            let fits = (0..used.len()).all(|k| used[k] + add[k] <= cap_bytes)
                && (cur.len() as u64) < max_nets;
            if !fits && !cur.is_empty() {
                chunks.push(std::mem::take(&mut cur));
                used = [0; 9];
            }
            for k in 0..used.len() {
                used[k] += add[k];
            }
            cur.push(i);
        }
        if !cur.is_empty() {
            chunks.push(cur);
        }
        chunks
    }

    /// Runs `entry` over `groups` workgroups `repeat` times (no read-back in between).
    pub(crate) fn dispatch(
        &self,
        pipeline: &wgpu::ComputePipeline,
        bufs: &Buffers,
        groups: u32,
        repeat: u32,
    ) -> Result<(), GpuError> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let per_submit = self.options.dispatches_per_submit.max(1);
        let mut left = repeat;
        while left > 0 {
            let now = left.min(per_submit);
            let mut enc = self.device.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &bufs.bind_group, &[]);
                for _ in 0..now {
                    // Consecutive dispatches in a pass see each other's storage writes.
                    pass.dispatch_workgroups(groups, 1, 1);
                }
            }
            self.queue.submit([enc.finish()]);
            left -= now;
        }
        match pollster::block_on(scope.pop()) {
            Some(e) => Err(GpuError::Failed {
                what: "GPU dispatch failed",
                message: e.to_string(),
            }),
            None => Ok(()),
        }
    }

    /// Runs one chunk of networks (indices into `nets`) to the end with entry point `entry`;
    /// `trace` is (every how many samples, room for how many) for a chunk of one network.
    fn run_chunk(
        &self,
        nets: &[Network],
        chunk: &[usize],
        entry: &str,
        capacity: u32,
        spec: Option<Spec>,
        trace: Option<(usize, usize)>,
    ) -> Result<(Vec<Metrics>, Vec<f32>), GpuError> {
        let mut packed = Packed::default();
        let mut max_steps = 0u32;
        for &i in chunk {
            let k = packed.push_run(&nets[i]);
            max_steps = max_steps.max(packed.nets[k].n_steps);
        }
        let mut trace_floats = 0;
        if let Some((every, samples)) = trace {
            let p = &mut packed.nets[0];
            p.trace_every = every as u32;
            p.trace_offset = 0;
            trace_floats = samples * trace_record(p.n_robots as usize);
        }
        let wg = self.options.workgroup_size;
        // Lanes of one SIMD group run each loop as long as any of them needs it, so the budget
        // is spent at the largest size, pulse count and stage count in the chunk, together.
        let largest = |f: &dyn Fn(&Network) -> usize| {
            chunk.iter().map(|&i| f(&nets[i]) as u64).max().unwrap_or(1)
        };
        let adaptive = entry == "step_adaptive";
        let (robots, pulses) = (largest(&|n| n.robots()), largest(&|n| n.disturbances.len()));
        let stages = largest(&|n| n.stepping.method.stages());
        // The adaptive law's exact-mode loop: its elimination at every evaluation.
        let dense = if chunk
            .iter()
            .any(|&i| nets[i].law == Law::Adaptive && nets[i].plant.is_none())
        {
            dense_loop_iterations(robots)
        } else {
            0
        };
        let per_step = (stages + 1) * dense
            + if adaptive {
                loop_iterations_per_try(robots, pulses, stages)
            } else if chunk.iter().any(|&i| nets[i].plant.is_some()) {
                plant_loop_iterations_per_step(robots, pulses, stages)
                    .max(loop_iterations_per_step(robots, pulses, stages))
            } else {
                loop_iterations_per_step(robots, pulses, stages)
            };
        // The first dispatch also evaluates and samples t = 0: one step's worth of slack.
        let spd = ((LOOP_BUDGET / per_step).saturating_sub(1) as u32)
            .clamp(1, self.options.steps_per_dispatch.max(1));
        let bufs = self.upload(&Upload {
            packed: &packed,
            net_state: None,
            trace_floats,
            test_in: &[],
            test_out_floats: 0,
            dispatch: GpuDispatch {
                n_nets: chunk.len() as u32,
                steps_per_dispatch: spd,
                n_cases: 0,
                total_robots: 0,
            },
        });
        let pipeline = self
            .pipelines
            .get(&self.device, entry, capacity, wg, spec)?;
        let groups = (chunk.len() as u32).div_ceil(wg);
        let states = if adaptive {
            self.run_adaptive(chunk, nets, &pipeline, &bufs, groups, spd, max_steps)?
        } else {
            self.dispatch(&pipeline, &bufs, groups, max_steps.div_ceil(spd) + 1)?;
            self.read_back(&bufs.net_state)?
        };
        let mut rows = Vec::with_capacity(chunk.len());
        for (s, &i) in states[..chunk.len()].iter().zip(chunk) {
            if s.status < STATUS_OK {
                return Err(GpuError::Unfinished {
                    status: s.status,
                    steps: s.steps,
                });
            }
            rows.push(finish(s, Some(&nets[i])));
        }
        let tr = if trace.is_some() {
            self.read_back(&bufs.trace)?
        } else {
            Vec::new()
        };
        Ok((rows, tr))
    }

    /// Dispatches `step_adaptive` over a chunk until every network has finished: first as many
    /// dispatches as a run at the largest step needs (`max_steps` accepted steps, `spd` tries
    /// per dispatch), then, after each read-back, as many as the slowest running network needs
    /// at its present step size; never more than [`ADAPTIVE_ROUND`] between read-backs, so that
    /// networks that finish (or give up) early leave no long tail of idle dispatches. Returns
    /// the rows read back last.
    #[allow(clippy::too_many_arguments)]
    fn run_adaptive(
        &self,
        chunk: &[usize],
        nets: &[Network],
        pipeline: &wgpu::ComputePipeline,
        bufs: &Buffers,
        groups: u32,
        spd: u32,
        max_steps: u32,
    ) -> Result<Vec<GpuNetState>, GpuError> {
        // Every try either moves the clock by at least h_min = 2^-20 max(duration, 1) (8 ulps
        // of the end) or is one of at most MAX_REJECTED + 1 rejections in a row, so no network
        // takes more tries than this; a chunk past it is a kernel bug, not a slow run.
        const MOST_TRIES: u64 = (1 << 20) * 61;
        let mut rounds = (max_steps.div_ceil(spd) + 1).min(ADAPTIVE_ROUND);
        let mut tries = 0u64;
        loop {
            self.dispatch(pipeline, bufs, groups, rounds)?;
            tries += rounds as u64 * spd as u64;
            let states: Vec<GpuNetState> = self.read_back(&bufs.net_state)?;
            let (mut need, mut running) = (0f64, false);
            for (s, &i) in states[..chunk.len()].iter().zip(chunk) {
                if s.status < STATUS_OK {
                    running = true;
                    let st = &nets[i].stepping;
                    let h = (s.h as f64).min(st.dt).max(1e-9);
                    let edges = 2 * nets[i].disturbances.len();
                    need = need.max((st.duration - s.t as f64) / h + edges as f64 + 1.0);
                }
            }
            if !running {
                return Ok(states);
            }
            if tries > MOST_TRIES {
                return Err(GpuError::StillRunning { tries });
            }
            rounds = ((need * 1.1 / spd as f64).ceil() as u32).clamp(1, ADAPTIVE_ROUND);
        }
    }
}
