//! The vector engine against the `f64` reference: every row of every instruction set this CPU
//! has equals the reference's bit for bit, on fresh random batches that hold both laws, every
//! scheme and topology, pushes on and off step edges, metric windows, lanes that go singular or
//! diverge in the middle of a pack, packs only partly filled, mixed robot counts, every
//! integrator (the adaptive one included), and networks that share a desired table with others
//! and networks that do not.
//!
//! The bound is 0, not a tolerance: a lane type applies exactly the `f64` operations lane by
//! lane (no fused or reordered arithmetic, the same branch-free `sin_cos`), so a lane can only
//! differ from the reference if the engine mishandles the pack itself (a mask, a gather, a
//! lane's table or step), which is what this test is for.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use syncsweep::check::{random_network, RandomNet};
use syncsweep::engine::cpu::IsaError;
use syncsweep::engine::cpu::{run_batch_with, simulate, Isa};
use syncsweep::model::{Law, Method, Network};
use syncsweep::physics::metrics::{Metrics, Status};

#[path = "common/seed.rs"]
mod seed;

fn fresh_seed(name: &str) -> u64 {
    let seed = seed::run_seed();
    eprintln!("{name}: seed {seed} (SYNCSWEEP_TEST_SEED={seed} repeats it)");
    seed
}

/// A batch of `count` random networks, many of them made to fail part-way.
fn batch(seed: u64, count: usize) -> Vec<Network> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut nets = Vec::new();
    // A few shared robots, so that some networks share desired tables and some do not.
    let shared = random_network(
        &mut rng,
        &RandomNet {
            max_robots: 4,
            duration: 0.6,
            spread: 0.3,
            shapes: true,
        },
    );
    for k in 0..count {
        let o = RandomNet {
            max_robots: [2, 4, 6, 9][k % 4],
            duration: rng.random_range(0.2..0.8),
            spread: 0.4,
            shapes: true,
        };
        let mut net = random_network(&mut rng, &o);
        if rng.random_bool(0.4) {
            net.robot = shared.robot;
            net.trajectory = shared.trajectory.clone();
        }
        match rng.random_range(0..10) {
            // The adaptive integrator, with its own step sizes per lane.
            0 | 1 => {
                net.stepping.method = Method::Dopri5;
                net.stepping.dt = 0.05;
                net.stepping.rtol = [1e-6, 1e-9][rng.random_range(0..2)];
                net.stepping.atol = net.stepping.rtol * 1e-3;
            }
            // PD+ at a step it cannot take: diverges part-way.
            2 => {
                net.law = Law::PdPlus;
                net.stepping.method = Method::Ode3;
                net.stepping.dt = 0.01;
            }
            // A low speed limit: diverges when the robot speeds up.
            3 => net.metrics.speed_limit = rng.random_range(0.5..3.0),
            // A hard push: some of these reach a singularity or leave the workspace.
            4 => {
                for d in net.disturbances.iter_mut() {
                    d.force = d.force * 40.0;
                }
            }
            // A strict singularity threshold: singular part-way where the robot nears one.
            5 => net.metrics.singular_tol = rng.random_range(0.9..0.9999),
            _ => {}
        }
        nets.push(net);
    }
    nets
}

fn same(a: &Metrics, b: &Metrics) -> bool {
    let o = |x: Option<f64>| x.map(f64::to_bits);
    a.status == b.status
        && a.steps == b.steps
        && o(a.sync_err_max) == o(b.sync_err_max)
        && o(a.sync_err_final) == o(b.sync_err_final)
        && o(a.sync_time) == o(b.sync_time)
        && o(a.track_err_final) == o(b.track_err_final)
        && o(a.track_time) == o(b.track_time)
        && a.sync_iae.to_bits() == b.sync_iae.to_bits()
        && o(a.tau_peak) == o(b.tau_peak)
        && o(a.tau_rms) == o(b.tau_rms)
        && a.effort.to_bits() == b.effort.to_bits()
}

#[test]
fn every_instruction_set_gives_the_references_rows_bit_for_bit() {
    let seed = fresh_seed("every_instruction_set_gives_the_references_rows_bit_for_bit");
    // 301: no width divides it, so every instruction set's last pack is partly filled.
    let nets = batch(seed, 301);
    let reference: Vec<Metrics> = nets.iter().map(simulate).collect();
    let count = |s: Status| reference.iter().filter(|m| m.status == s).count();
    let stopped_early = reference
        .iter()
        .zip(&nets)
        .filter(|(m, n)| {
            m.status != Status::Ok && m.steps > 0 && n.stepping.method != Method::Dopri5
        })
        .count();
    eprintln!(
        "reference: {} ok, {} diverged, {} singular, {stopped_early} fixed-step lanes stopped part-way",
        count(Status::Ok),
        count(Status::Diverged),
        count(Status::Singular)
    );
    assert!(
        count(Status::Ok) > 100,
        "the batch should mostly run to the end"
    );
    assert!(
        // Singular lanes are the rarest (about 2 % of a batch; a fresh seed gave 2 of 301).
        count(Status::Diverged) > 5 && count(Status::Singular) >= 1 && stopped_early > 5,
        "the batch should hold lanes that stop in the middle of a run"
    );
    let isas = Isa::available();
    eprintln!("instruction sets on this CPU: {isas:?}");
    for isa in isas {
        let rows = run_batch_with(&nets, isa);
        assert_eq!(rows.len(), nets.len());
        for (k, (r, m)) in rows.iter().zip(&reference).enumerate() {
            assert!(
                same(r, m),
                "{isa}: row {k} differs from the reference (seed {seed}):\n  {isa}: {r:?}\n  reference: {m:?}\n  network: {:?}",
                nets[k]
            );
        }
    }
}

#[test]
fn a_lone_network_and_a_full_pack_of_one_shape_agree() {
    // The same network alone, and as every lane of a pack next to copies of itself, and as
    // the last, partly filled pack: each lane's row is the same.
    let seed = fresh_seed("a_lone_network_and_a_full_pack_of_one_shape_agree");
    let nets = batch(seed, 3);
    for net in &nets {
        let alone = simulate(net);
        for isa in Isa::available() {
            for copies in [1, isa.lanes(), isa.lanes() + 1] {
                let rows = run_batch_with(&vec![net.clone(); copies], isa);
                for r in &rows {
                    assert!(
                        same(r, &alone),
                        "{isa}, {copies} copies: {r:?} vs {alone:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn instruction_sets_are_named_and_refused_when_absent() {
    for isa in Isa::ALL {
        assert_eq!(Isa::parse(isa.name()), Some(isa));
        match Isa::from_name(isa.name()) {
            Ok(i) => assert!(i.is_available()),
            Err(e) => {
                assert!(!isa.is_available());
                assert!(matches!(e, IsaError::Unavailable { .. }), "{e:?}");
                assert!(e.to_string().contains("this CPU cannot run it"), "{e}");
            }
        }
    }
    let unknown = Isa::from_name("avx9000").unwrap_err();
    assert!(matches!(unknown, IsaError::Unknown { .. }), "{unknown:?}");
    assert!(unknown.to_string().contains("unknown"));
    assert!(Isa::available().contains(&Isa::Scalar));
    #[cfg(target_arch = "x86_64")]
    {
        assert!(
            Isa::available().contains(&Isa::Sse2),
            "every x86-64 CPU has SSE2"
        );
        assert_eq!(
            Isa::Avx512.is_available(),
            is_x86_feature_detected!("avx512f")
                && is_x86_feature_detected!("avx512dq")
                && is_x86_feature_detected!("avx512bw")
                && is_x86_feature_detected!("avx512vl")
                && Isa::Avx2.is_available()
        );
        assert_eq!(Isa::widest(), *Isa::available().last().unwrap());
    }
}
