// The network this invocation works on, and its settings as the pipeline specialises them.
// The structs, bindings, codes and capacities come before this file, in the prelude that
// src/engine/gpu/prelude.rs writes from the Rust definitions (a copy: shaders/prelude.wgsl).

// The network this invocation works on (a private copy: read once, used by every function).
var<private> net: NetParams;

// Pipeline specialisation: lavapipe runs both sides of every branch (masked), so there the
// inner RK stages of computed torque without pulses skip D, C, G only when the compiler knows
// it. The test kernels leave every setting to the network (SPEC_ANY).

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
