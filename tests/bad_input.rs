//! Every bad sweep file gets a clear error naming the file, the key and what was expected,
//! before any work starts.

use syncsweep::sweep::Sweep;

fn error_of(toml: &str) -> String {
    match Sweep::from_toml_str(toml, "bad.toml") {
        Ok(s) => panic!("expected an error, got a sweep of {} rows", s.rows()),
        Err(e) => e.to_string(),
    }
}

fn assert_mentions(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "error {msg:?} should mention {p:?}");
    }
}

#[test]
fn unknown_key_names_the_key_and_the_known_ones() {
    let m = error_of("[network]\nrobot = 4\n");
    assert_mentions(&m, &["bad.toml", "network.robot", "unknown key", "robots"]);
}

#[test]
fn unknown_section() {
    let m = error_of("[netwrok]\nrobots = 4\n");
    assert_mentions(&m, &["bad.toml", "netwrok", "unknown section"]);
}

#[test]
fn unknown_topology_lists_the_topologies() {
    let m = error_of("[network]\ntopology = \"torus\"\n");
    assert_mentions(&m, &["network.topology", "torus", "ring", "small_world"]);
}

#[test]
fn unknown_law() {
    let m = error_of("[control]\nlaw = \"lqr\"\n");
    assert_mentions(&m, &["control.law", "lqr", "computed_torque", "pd_plus"]);
}

#[test]
fn negative_gain() {
    let m = error_of("[control]\nkp = -1.0\n");
    assert_mentions(&m, &["control.kp", ">= 0", "-1"]);
    let m = error_of("[control]\nkd = [20.0, -3.0]\n");
    assert_mentions(&m, &["control.kd", "item 2", ">= 0"]);
}

#[test]
fn negative_dt() {
    let m = error_of("[integrator]\ndt = -0.01\n");
    assert_mentions(&m, &["integrator.dt", "> 0"]);
}

#[test]
fn duration_shorter_than_dt() {
    let m = error_of("[integrator]\ndt = 0.1\nduration = 0.05\n");
    assert_mentions(&m, &["integrator.duration", "dt"]);
}

#[test]
fn paper_initial_conditions_need_four_robots() {
    let m = error_of("[network]\nrobots = 3\n[initial]\nkind = \"paper\"\n");
    assert_mentions(&m, &["initial.kind", "4 robots", "network.robots = 3"]);
}

#[test]
fn singular_coupling_is_rejected() {
    // Ring of 4: Laplacian eigenvalues 0, 2, 2, 4, so M = I + cL is singular at c = -1/4.
    let m = error_of("[network]\nrobots = 4\ntopology = \"ring\"\ncoupling = -0.25\n");
    assert_mentions(&m, &["network.coupling", "singular"]);
}

#[test]
fn explicit_initial_conditions_must_match_the_network_size() {
    let m = error_of(
        "[network]\nrobots = 3\n[initial]\nkind = \"explicit\"\nq = [[0.0, 0.0], [1.0, 1.0]]\n",
    );
    assert_mentions(&m, &["initial.q", "3 pairs", "got 2"]);
}

#[test]
fn custom_adjacency_must_match_the_network_size() {
    let m =
        error_of("[network]\nrobots = 4\ntopology = \"custom\"\nadjacency = [[0, 1], [1, 0]]\n");
    assert_mentions(&m, &["network.adjacency", "4 x 4"]);
}

#[test]
fn reversed_range_and_bad_steps() {
    let m = error_of("[control]\nkp = { from = 200.0, to = 100.0, steps = 3 }\n");
    assert_mentions(&m, &["control.kp", "reversed"]);
    let m = error_of("[control]\nkp = { from = 100.0, to = 200.0, steps = 0 }\n");
    assert_mentions(&m, &["control.kp", "steps"]);
    let m = error_of("[control]\nkp = { from = 0.0, to = 200.0, steps = 3, log = true }\n");
    assert_mentions(&m, &["control.kp", "log", "from > 0"]);
}

#[test]
fn sampling_designs_are_validated() {
    let m = error_of("[sweep]\ndesign = \"halton\"\n");
    assert_mentions(&m, &["sweep.design", "halton", "sobol"]);
    let m = error_of(
        "[sweep]\ndesign = \"lhs\"\nsamples = 0\n[control]\nkp = { from = 1.0, to = 2.0 }\n",
    );
    assert_mentions(&m, &["sweep.samples", ">= 1"]);
    let m = error_of("[sweep]\ndesign = \"sobol\"\n[control]\nkp = { from = 1.0, to = 2.0 }\n");
    assert_mentions(&m, &["sweep.samples", "count"]);
    let m = error_of("[control]\nkp = { from = 1.0, to = 2.0 }\n");
    assert_mentions(&m, &["control.kp", "sampling design"]);
    let m = error_of("[sweep]\ndesign = \"random\"\nsamples = 4\n[network]\ntopology = { from = 1.0, to = 2.0 }\n");
    assert_mentions(&m, &["network.topology", "numeric"]);
    let m = error_of(
        "[sweep]\ndesign = \"random\"\nsamples = 4\n[network]\nrobots = { from = 2, to = 8 }\n",
    );
    assert_mentions(&m, &["network.robots", "steps"]);
}

#[test]
fn zip_needs_equal_lists() {
    let m = error_of("[sweep]\nzip = [[\"control.kp\", \"control.kd\"]]\n[control]\nkp = [1.0, 2.0]\nkd = [1.0, 2.0, 3.0]\n");
    assert_mentions(&m, &["sweep.zip", "equal length", "control.kd (3 values)"]);
}

#[test]
fn missing_file() {
    let e = Sweep::from_file(std::path::Path::new("sweeps/does-not-exist.toml"))
        .unwrap_err()
        .to_string();
    assert_mentions(&e, &["sweeps/does-not-exist.toml", "cannot read"]);
}

#[test]
fn not_toml() {
    let m = error_of("[network\nrobots = 4\n");
    assert_mentions(&m, &["bad.toml", "not valid TOML"]);
}

#[test]
fn disturbance_of_a_missing_robot() {
    let m = error_of("[[disturbance]]\nrobot = 7\nfx = 1.0\n");
    assert_mentions(&m, &["disturbance1.robot", "robot 7", "4 robots"]);
}

#[test]
fn window_reversed() {
    let m = error_of("[metrics]\nt_from = 3.0\nt_to = 1.0\n");
    assert_mentions(&m, &["metrics.t_from", "reversed"]);
}

#[test]
fn unreachable_circle() {
    let m = error_of("[trajectory]\ncenter_x = 2.0\n");
    assert_mentions(&m, &["trajectory", "reach"]);
}

#[test]
fn robot_plant_names_a_robot_that_is_not_there_and_its_keys() {
    let m = error_of("[[robot_plant]]\nrobot = 0\npayload = 0.1\n");
    assert_mentions(&m, &["bad.toml", "robot_plant1.robot", "[1, 1024]", "0"]);
    let m = error_of("[[robot_plant]]\nrobot = 5\npayload = 0.1\n");
    assert_mentions(
        &m,
        &["bad.toml", "robot_plant1.robot", "robot 5", "4 robots"],
    );
    let m = error_of(
        "[[robot_plant]]\nrobot = 2\npayload = 0.1\n[[robot_plant]]\nrobot = 1\nmass = 1.2\n",
    );
    assert_mentions(
        &m,
        &[
            "bad.toml",
            "robot_plant2.mass",
            "unknown key",
            "[[robot_plant]] takes",
            "mass_scale",
            "tau_max",
        ],
    );
    // The network's stream and mode are the network's.
    let m = error_of("[[robot_plant]]\nrobot = 2\nseed = 3\n");
    assert_mentions(&m, &["robot_plant1.seed", "unknown key"]);
    let m = error_of("[[robot_plant]]\nrobot = 2\npayload = -0.1\n");
    assert_mentions(&m, &["robot_plant1.payload", ">= 0"]);
    // An exact-mode file refuses a robot's own plant as it refuses the network's.
    let m = error_of("[plant]\nmode = \"exact\"\n[[robot_plant]]\nrobot = 2\npayload = 0.1\n");
    assert_mentions(&m, &["plant.mode", "[[robot_plant]]"]);
}

#[test]
fn misspelt_and_misplaced_keys_say_what_was_meant() {
    // A slip within a section: the closest key.
    let m = error_of("[control]\nwrap_error = true\n");
    assert_mentions(&m, &["control.wrap_error", "did you mean wrap_errors?"]);
    // A key of another section: that section.
    let m = error_of("[network]\nkp = 100.0\n");
    assert_mentions(&m, &["network.kp", "[network] takes no `kp`", "[control]"]);
    // A key above every section header.
    let m = error_of("kp = 100.0\n");
    assert_mentions(&m, &["kp", "outside any section", "[control]"]);
    // A misspelt section, a [sweep] key, a [[table]] key.
    let m = error_of("[netwrok]\nrobots = 4\n");
    assert_mentions(&m, &["netwrok", "unknown section", "did you mean network?"]);
    let m = error_of("[sweep]\nreplicate = 2\n");
    assert_mentions(&m, &["sweep.replicate", "did you mean replicates?"]);
    let m = error_of("[[robot_gains]]\nrobot = 2\nkpp = 50.0\n");
    assert_mentions(&m, &["robot_gains1.kpp", "did you mean kp?"]);
}

#[test]
fn a_shard_that_is_not_k_of_n_says_the_forms() {
    let e = syncsweep::Shard::parse("3-16", &|_| None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("expected K/N") && e.contains("3/16"), "{e}");
}

#[test]
fn a_misspelt_name_says_which_was_meant() {
    let m = error_of("[network]\ntopology = \"rnig\"\n");
    assert_mentions(
        &m,
        &[
            "network.topology",
            "unknown value \"rnig\"",
            "did you mean \"ring\"?",
            "small_world",
        ],
    );
}
