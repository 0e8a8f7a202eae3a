//! The desired trajectory at the times a fixed-step run evaluates it, computed once for every
//! network of a batch that shares the robot, the circle and the steps.

use crate::model::robot::RobotParams;
use crate::model::trajectory::{Desired, Trajectory};
use crate::model::{Network, Stepping};
use crate::physics::integrate::tableau;
use crate::real::{Mask, Real};

/// What a desired table depends on, bit for bit (robot, path, step, duration, method):
/// networks with equal keys share one table.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct TableKey(Vec<u64>);

impl TableKey {
    /// The key of `net`'s fixed-step run.
    pub fn of(net: &Network) -> TableKey {
        let r = &net.robot;
        let tr = &net.trajectory;
        let st = &net.stepping;
        // A spline's knots and its flag too: the same numbers may be a series or a spline.
        let series = tr
            .series
            .iter()
            .flat_map(|h| [h.a.x, h.a.y, h.b.x, h.b.y])
            .chain(tr.knots.iter().copied())
            .chain([tr.spline]);
        let values =
            r.m.iter()
                .chain(&r.l)
                .chain(&r.lc)
                .chain(&r.inertia)
                .chain([&r.g, &tr.center.x, &tr.center.y, &tr.laps, &tr.t_final])
                .chain([&st.dt, &st.duration])
                .map(|x| x.to_bits())
                .chain(series.map(f64::to_bits));
        TableKey(values.chain([st.method as u64]).collect())
    }
}

/// One desired state and whether the path is out of the robot's reach there.
#[derive(Clone, Copy, Debug, Default)]
pub struct Entry {
    /// The desired state.
    pub des: Desired,
    /// The desired point is out of reach: the run is `singular` there.
    pub out_of_reach: bool,
}

/// The desired state (MODEL.md 2) at `t = 0` and, for a block of steps, at each step's inner
/// stages `t_k + c_s h` and its end `t_{k+1}`, each time formed exactly as the run forms it, so
/// that a run reading it gets the bits it would compute itself.
#[derive(Clone, Debug)]
pub struct DesiredTable {
    robot: RobotParams,
    trajectory: Trajectory,
    stepping: Stepping,
    /// Entries per step: the stages after the first, then the end.
    per_step: usize,
    /// Steps of the run (`Stepping::fixed_steps`, a division: formed once, not per entry).
    steps: u64,
    initial: Entry,
    first_step: u64,
    entries: Vec<Entry>,
}

impl DesiredTable {
    /// An empty table for `net`'s fixed-step run (`dopri5` has none).
    pub fn new(net: &Network) -> DesiredTable {
        let (des, out_of_reach) = net.trajectory.desired(&net.robot, 0.0);
        DesiredTable {
            robot: net.robot,
            trajectory: net.trajectory.clone(),
            stepping: net.stepping,
            per_step: tableau(net.stepping.method).b.len(),
            steps: net.stepping.fixed_steps() as u64,
            initial: Entry { des, out_of_reach },
            first_step: 0,
            entries: Vec::new(),
        }
    }

    /// Entries per step.
    pub fn per_step(&self) -> usize {
        self.per_step
    }

    /// Steps of the run.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The times of step `k`'s entries (s): its inner stages, then its end.
    fn times(&self, k: u64, out: &mut Vec<f64>) {
        let st = &self.stepping;
        let n = st.fixed_steps() as u64;
        let t_k = if k == 0 { 0.0 } else { k as f64 * st.dt };
        let t_new = if k + 1 == n {
            st.duration
        } else {
            (k + 1) as f64 * st.dt
        };
        let h = st.fixed_dt(k as usize);
        for &c in &tableau(st.method).c[1..] {
            out.push(t_k + h * c);
        }
        out.push(t_new);
    }

    /// Fills the entries of steps `k0..k1` (clipped to the run), `R::LANES` times at once.
    #[inline(always)]
    pub fn fill<R: Real>(&mut self, k0: u64, k1: u64) {
        let k1 = k1.min(self.steps());
        let mut times = Vec::with_capacity((k1.saturating_sub(k0)) as usize * self.per_step);
        for k in k0..k1 {
            self.times(k, &mut times);
        }
        let robot = RobotParams::<R>::gather(|_| &self.robot);
        let trajectory = Trajectory::<R>::gather(|_| &self.trajectory);
        self.first_step = k0;
        self.entries.clear();
        for chunk in times.chunks(R::LANES) {
            let t = R::from_fn(|i| chunk[i.min(chunk.len() - 1)]);
            let (des, out) = trajectory.desired(&robot, t);
            for i in 0..chunk.len() {
                self.entries.push(Entry {
                    des: des.lane(i),
                    out_of_reach: out.lane(i),
                });
            }
        }
    }

    /// The entry at `t = 0`.
    #[inline(always)]
    pub fn initial(&self) -> &Entry {
        &self.initial
    }

    /// Entry `j` of step `k` (`j < per_step - 1`: inner stage `j + 1`; `per_step - 1`: the
    /// end); past the run's last step, the last entry.
    #[inline(always)]
    pub fn entry(&self, k: u64, j: usize) -> &Entry {
        let k = k.min(self.steps() - 1);
        let at = (k - self.first_step) as usize * self.per_step + j;
        &self.entries[at.min(self.entries.len() - 1)]
    }
}

/// The tables of the lanes of one pack.
pub struct LaneTables<'a> {
    lanes: Vec<&'a DesiredTable>,
    shared: bool,
}

impl<'a> LaneTables<'a> {
    /// Lane `i` reads `lanes[i]`.
    pub fn new(lanes: Vec<&'a DesiredTable>) -> Self {
        let shared = lanes.iter().all(|t| std::ptr::eq(*t, lanes[0]));
        LaneTables { lanes, shared }
    }

    #[inline(always)]
    fn gather<R: Real>(
        &self,
        get: impl Fn(&'a DesiredTable) -> &'a Entry,
    ) -> (Desired<R>, R::Mask) {
        if self.shared {
            let e = get(self.lanes[0]);
            return (Desired::splat(&e.des), R::Mask::splat(e.out_of_reach));
        }
        (
            Desired::from_fn(|i| get(self.lanes[i]).des),
            R::Mask::from_fn(|i| get(self.lanes[i]).out_of_reach),
        )
    }

    /// Every lane's desired state at `t = 0`.
    #[inline(always)]
    pub fn initial<R: Real>(&self) -> (Desired<R>, R::Mask) {
        self.gather(|t| t.initial())
    }

    /// Every lane's entry `j` of step `k` (see [`DesiredTable::entry`]).
    #[inline(always)]
    pub fn entry<R: Real>(&self, k: u64, j: usize) -> (Desired<R>, R::Mask) {
        self.gather(|t| t.entry(k, j))
    }
}
