// Buffer layouts shared with the host. Every struct here has exactly one #[repr(C)] twin in
// src/engine/gpu/layout.rs with the same name prefixed `Gpu`, the same fields in the same order;
// only 4-byte scalars, f32 arrays and vec2<f32> are used so that WGSL and C agree on offsets.

// Twin of RobotParams (src/robot/params.rs).
struct RobotParams {
    m: array<f32, 4>,
    l: array<f32, 5>,
    lc: array<f32, 4>,
    inertia: array<f32, 4>,
    g: f32,
}

// Twin of Trajectory (src/trajectory.rs).
struct Trajectory {
    center_x: f32,
    center_y: f32,
    radius: f32,
    t_final: f32,
}

// Twin of MetricSettings (src/model.rs); t_to = INFINITY arrives as f32::MAX.
struct MetricSettings {
    eps_sync: f32,
    eps_track: f32,
    t_from: f32,
    t_to: f32,
    speed_limit: f32,
    singular_tol: f32,
}

// The immutable model of one network (src/model.rs Network), its robots, coupling rows and
// pulses found through offsets into the flat buffers below.
struct NetParams {
    robot: RobotParams,
    trajectory: Trajectory,
    metrics: MetricSettings,
    law: u32,          // 0 computed_torque, 1 pd_plus
    wrap_errors: u32,
    method: u32,       // METHOD_* of integrate.wgsl
    n_robots: u32,
    robot_offset: u32, // into robots[] and state[]
    mat_offset: u32,   // into coupling[]: M (n x n, row-major), then M^{-1}
    dist_offset: u32,  // into dists[]
    n_dist: u32,
    n_steps: u32,      // fixed-step methods; dopri5: ceil(duration / dt), an estimate
    dt: f32,           // the step; dopri5: the first and the largest step
    h_last: f32,       // the last step, shortened to end on duration (host f64)
    duration: f32,
    rtol: f32,         // dopri5 tolerances (Stepping::rtol, atol)
    atol: f32,
    trace_offset: u32, // into trace[]; samples of (3 + 8 n) floats
    trace_every: u32,  // 0: no trace
}

// Per robot: gains (Gains), b_i of the coupling, initial state.
struct RobotIn {
    kp: vec2<f32>,
    kd: vec2<f32>,
    q0: vec2<f32>,
    qd0: vec2<f32>,
    b: f32,
    pad: f32,
}

// Twin of Disturbance (src/model.rs); robot is 0-based within its network.
struct Disturbance {
    force: vec2<f32>,
    t0: f32,
    duration: f32,
    robot: u32,
    pad: u32,
}

// Per robot state kept between dispatches: q, q_dot, and q_ddot of the last sample evaluation
// (the first stage of the next step, as data.now.q_ddot on the CPU).
struct RobotState {
    q: vec2<f32>,
    q_dot: vec2<f32>,
    q_ddot: vec2<f32>,
}

// Twin of MetricAccumulator (src/metrics.rs). Options become flags: `samples` counts window
// samples (sync_max, sync_last, track_last, tau_peak are Some once it is > 0).
struct MetricAccumulator {
    samples: u32,
    sync_settled: u32,
    track_settled: u32,
    tau_count: u32,
    sync_max: f32,
    sync_last: f32,
    track_last: f32,
    sync_since: f32,
    track_since: f32,
    sync_iae: f32,
    tau_peak: f32,
    tau_sq: f32,
    effort: f32,
}

// Per network run state; this is the row that is read back. `t`, `h`, `rejected` are the
// adaptive run's clock, next step and rejections in a row (adaptive.rs keeps them per lane).
struct NetState {
    status: u32, // STATUS_* below
    steps: u32,  // accepted steps
    acc: MetricAccumulator,
    t: f32,
    h: f32,
    rejected: u32,
}

// Per dispatch: how many networks, how many steps each may take.
struct Dispatch {
    n_nets: u32,
    steps_per_dispatch: u32,
    n_cases: u32,      // test kernels: cases in this dispatch
    total_robots: u32, // test kernels: robots of all cases
}

const STATUS_FRESH: u32 = 0u;
const STATUS_RUNNING: u32 = 1u;
const STATUS_OK: u32 = 2u;
const STATUS_DIVERGED: u32 = 3u;
const STATUS_SINGULAR: u32 = 4u;

@group(0) @binding(0) var<uniform> dispatch: Dispatch;
@group(0) @binding(1) var<storage, read> nets: array<NetParams>;
@group(0) @binding(2) var<storage, read> robots: array<RobotIn>;
@group(0) @binding(3) var<storage, read> coupling: array<f32>;
@group(0) @binding(4) var<storage, read> dists: array<Disturbance>;
@group(0) @binding(5) var<storage, read_write> state: array<RobotState>;
@group(0) @binding(6) var<storage, read_write> net_state: array<NetState>;
@group(0) @binding(7) var<storage, read_write> trace: array<f32>;
@group(0) @binding(8) var<storage, read> test_in: array<f32>;
@group(0) @binding(9) var<storage, read_write> test_out: array<f32>;

// Capacity of the per-network private arrays; the host substitutes the value per pipeline
// variant (small networks need far less private memory per invocation).
const MAX_ROBOTS: u32 = 64u;
// Length of the private copies of M and M^-1 (control.wgsl::load_network): MAX_ROBOTS^2 at
// capacity 4, else 1 and the kernels read storage (pipelines.rs::mat_cache).
const MAT_CACHE: u32 = 1u;

// The network this invocation works on (a private copy: read once, used by every function).
var<private> net: NetParams;

// Pipeline specialisation (src/engine/gpu/pipelines.rs::Spec). A value other than SPEC_ANY
// fixes a setting for every network of the dispatch, and the compiler drops the code of the
// other values. That matters on lavapipe, which runs both sides of every branch (masked): there
// the inner RK stages of computed torque without pulses skip D, C, G only when the compiler
// knows it. The test kernels leave every setting to the network (SPEC_ANY).
const SPEC_ANY: u32 = 255u;
// The robots of every network of the dispatch: loops over robots get a constant trip count,
// which lets the compiler unroll them and index the private arrays by constants.
override SPEC_ROBOTS: u32 = 255u;
override SPEC_LAW: u32 = 255u;
override SPEC_WRAP: u32 = 255u;
override SPEC_METHOD: u32 = 255u;
// 0: no network of the dispatch has a pulse.
override SPEC_PULSES: u32 = 255u;
// 0: the dispatch traces nothing.
override SPEC_TRACE: u32 = 255u;

fn net_robots() -> u32 {
    if SPEC_ROBOTS != SPEC_ANY {
        return SPEC_ROBOTS;
    }
    return net.n_robots;
}

fn net_law() -> u32 {
    if SPEC_LAW != SPEC_ANY {
        return SPEC_LAW;
    }
    return net.law;
}

fn net_wrap_errors() -> bool {
    if SPEC_WRAP != SPEC_ANY {
        return SPEC_WRAP != 0u;
    }
    return net.wrap_errors != 0u;
}

fn net_method() -> u32 {
    if SPEC_METHOD != SPEC_ANY {
        return SPEC_METHOD;
    }
    return net.method;
}

fn net_has_pulses() -> bool {
    return SPEC_PULSES != 0u && net.n_dist > 0u;
}

fn net_traced() -> bool {
    return SPEC_TRACE != 0u && net.trace_every != 0u;
}
