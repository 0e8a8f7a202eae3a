//! The scaffold every check shares: random cases drawn from a seeded stream, each a network
//! packed for the device, its `test_in` records and its CPU reference result; one dispatch of a
//! test kernel over them; the reference results paired with the decoded records, case by case.

use super::harness::{as_floats, PerNetwork, Record};
use crate::engine::gpu::layout::GpuNetState;
use crate::engine::gpu::packing::Packed;
use crate::engine::gpu::wgsl::WgslStruct;
use crate::engine::gpu::{GpuEngine, GpuError};
use crate::model::Network;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// A batch of test cases: the networks packed, the `test_in` floats (the per-case records, or
/// the traces, network after network, then the per-robot records) and, per case, the CPU
/// reference result `C`.
pub(super) struct Cases<C> {
    packed: Packed,
    input: Vec<f32>,
    robots: Vec<f32>,
    cpu: Vec<C>,
}

impl<C> Cases<C> {
    /// Draws up to `n` cases from a ChaCha8 stream seeded with `seed`: `draw(rng, k, cases)`
    /// draws case `k` and pushes it (or, to skip it, nothing).
    pub fn draw(
        seed: u64,
        n: usize,
        mut draw: impl FnMut(&mut ChaCha8Rng, usize, &mut Self),
    ) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut cases = Cases {
            packed: Packed::default(),
            input: Vec::new(),
            robots: Vec::new(),
            cpu: Vec::new(),
        };
        for k in 0..n {
            draw(&mut rng, k, &mut cases);
        }
        cases
    }

    /// One case of a per-case kernel: `net`, its input record, its reference result.
    pub fn push<I: WgslStruct>(&mut self, net: &Network, input: I, cpu: C) {
        self.packed.push(net);
        self.input.extend_from_slice(as_floats(&[input]));
        self.cpu.push(cpu);
    }

    /// One case of a per-network kernel: `net`, its input record, one record per robot (read
    /// after every case's input record), its reference result.
    pub(crate) fn push_network<I: WgslStruct, S: WgslStruct>(
        &mut self,
        net: &Network,
        input: I,
        robots: &[S],
        cpu: C,
    ) {
        self.push(net, input, cpu);
        self.robots.extend_from_slice(as_floats(robots));
    }

    /// One case of a kernel that reads a trace: `net`, with its `trace_offset` at `trace`, the
    /// case's floats of `test_in`, its reference result.
    pub(crate) fn push_trace(&mut self, net: &Network, trace: &[f32], cpu: C) {
        let k = self.packed.push(net);
        self.packed.nets[k].trace_offset = self.input.len() as u32;
        self.input.extend_from_slice(trace);
        self.cpu.push(cpu);
    }

    /// `test_in`: the per-case floats, then the per-robot records.
    fn test_in(&self) -> Vec<f32> {
        [&self.input[..], &self.robots[..]].concat()
    }

    /// Runs per-case kernel `entry`; returns each case's reference result with its `O` record.
    pub(crate) fn run_per_case<O: Record>(
        self,
        e: &GpuEngine,
        entry: &str,
    ) -> Result<Vec<(C, O)>, GpuError> {
        let out: Vec<O> = e.run_per_case(entry, &self.packed, &self.test_in())?;
        Ok(self.cpu.into_iter().zip(out).collect())
    }

    /// Runs per-network kernel `entry`; returns each case's reference result with its
    /// network's `N` record and its robots' `R` records.
    pub(crate) fn run_per_network<R: Record, N: Record>(
        self,
        e: &GpuEngine,
        entry: &str,
    ) -> Result<Vec<(C, N, Vec<R>)>, GpuError> {
        let out: PerNetwork<R, N> = e.run_per_network(entry, &self.packed, &self.test_in())?;
        let mut robots = out.robots.into_iter();
        let mut taken = 0;
        let mut cases = Vec::with_capacity(self.cpu.len());
        for ((c, g), p) in self.cpu.into_iter().zip(out.nets).zip(&self.packed.nets) {
            // Each network's robots, from its `robot_offset`: network after network.
            let n = p.n_robots as usize;
            assert_eq!(
                p.robot_offset as usize, taken,
                "robots network after network"
            );
            let rs: Vec<R> = robots.by_ref().take(n).collect();
            assert_eq!(rs.len(), n, "one record per robot");
            taken += n;
            cases.push((c, g, rs));
        }
        Ok(cases)
    }

    /// Runs kernel `entry`, which writes no `test_out`, from zeroed net states; returns each
    /// case's reference result with its network's state after the kernel.
    pub(crate) fn run_net_states(
        self,
        e: &GpuEngine,
        entry: &str,
    ) -> Result<Vec<(C, GpuNetState)>, GpuError> {
        let init = vec![GpuNetState::zeroed_state(); self.packed.nets.len()];
        let (_, st) = e.run_test_kernel(entry, &self.packed, &self.test_in(), 0, Some(&init))?;
        assert!(st.len() >= self.cpu.len(), "one net state per case");
        Ok(self.cpu.into_iter().zip(st).collect())
    }
}
