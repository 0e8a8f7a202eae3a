//! The GPU engine's tuning: workgroup size, steps per dispatch, dispatches per submission,
//! private capacity and the specialisation threshold, from `bench --engines gpu:TUNING`.

use super::variant::CAPACITIES;
#[cfg(doc)]
use super::Spec;

/// Tuning knobs (the defaults are the measured best on lavapipe; see BENCHMARKS.md).
#[derive(Clone, Copy, Debug)]
pub struct GpuOptions {
    /// Invocations (networks) per workgroup.
    pub workgroup_size: u32,
    /// Integrator steps each network takes per dispatch.
    pub steps_per_dispatch: u32,
    /// Dispatches per queue submission (none of them reads anything back).
    pub dispatches_per_submit: u32,
    /// Force one private-array capacity for every network (`None`: smallest that fits).
    pub capacity: Option<u32>,
    /// Keep naga's runtime bounds checks and loop bounding in the kernels.
    pub shader_checks: bool,
    /// Work (robot-stage evaluations: robots x steps x stages, summed) from which a group of
    /// networks that share a [`Spec`] gets its own specialised step pipeline; smaller groups
    /// run in the generic one. A specialised pipeline costs about 0.5 to 1.5 s to compile on
    /// lavapipe and runs 1.5x to 2.5x faster there (BENCHMARKS.md). 0: always specialise.
    pub specialise_min_work: u64,
}

impl Default for GpuOptions {
    fn default() -> Self {
        Self {
            workgroup_size: 64,
            steps_per_dispatch: 100,
            dispatches_per_submit: 8,
            capacity: None,
            shader_checks: std::env::var_os("SYNCSWEEP_UNCHECKED").is_none(),
            specialise_min_work: 8_000_000,
        }
    }
}

impl GpuOptions {
    /// The defaults with the settings of `spec`, `key=value` pairs joined by `:`
    /// (`wg=128:spd=400`): `wg` invocations (networks) per workgroup, 1 to 1024; `spd` steps
    /// per dispatch, `dps` dispatches per submission, both at least 1; `cap` the private-array
    /// capacity, one of `CAPACITIES` (4, 16, 64) (networks larger than it take the smallest that fits);
    /// `spec` the work (robot-stage evaluations) from which a group gets its own specialised
    /// pipeline, 0 for always. `bench --engines gpu:SPEC` measures a tuning.
    pub fn parse(spec: &str) -> Result<GpuOptions, crate::engine::EngineError> {
        let bad = |what: String| crate::engine::EngineError::Tuning {
            spec: spec.to_string(),
            what,
        };
        let mut o = GpuOptions::default();
        for pair in spec.split(':').filter(|p| !p.is_empty()) {
            let (key, value) = pair
                .split_once('=')
                .ok_or_else(|| bad(format!("'{pair}' is not key=value")))?;
            let n: u64 = value
                .parse()
                .map_err(|_| bad(format!("{key} = '{value}' is not a whole number")))?;
            let at_least_1 = |n: u64| {
                u32::try_from(n)
                    .ok()
                    .filter(|&n| n >= 1)
                    .ok_or_else(|| bad(format!("{key} = {n}: expected 1 to {}", u32::MAX)))
            };
            match key {
                "wg" if (1..=1024).contains(&n) => o.workgroup_size = n as u32,
                "wg" => return Err(bad(format!("wg = {n}: expected 1 to 1024"))),
                "spd" => o.steps_per_dispatch = at_least_1(n)?,
                "dps" => o.dispatches_per_submit = at_least_1(n)?,
                "cap" if CAPACITIES.iter().any(|&c| c as u64 == n) => o.capacity = Some(n as u32),
                "cap" => return Err(bad(format!("cap = {n}: expected one of {CAPACITIES:?}"))),
                "spec" => o.specialise_min_work = n,
                other => {
                    return Err(bad(format!(
                        "unknown key '{other}' (wg, spd, dps, cap, spec)"
                    )))
                }
            }
        }
        Ok(o)
    }

    /// The settings that differ from the defaults, as [`GpuOptions::parse`] reads them
    /// (`wg=128:spd=400`); empty for the defaults.
    pub fn label(&self) -> String {
        let d = GpuOptions::default();
        let mut parts = Vec::new();
        if self.workgroup_size != d.workgroup_size {
            parts.push(format!("wg={}", self.workgroup_size));
        }
        if self.steps_per_dispatch != d.steps_per_dispatch {
            parts.push(format!("spd={}", self.steps_per_dispatch));
        }
        if self.dispatches_per_submit != d.dispatches_per_submit {
            parts.push(format!("dps={}", self.dispatches_per_submit));
        }
        if let Some(c) = self.capacity {
            parts.push(format!("cap={c}"));
        }
        if self.specialise_min_work != d.specialise_min_work {
            parts.push(format!("spec={}", self.specialise_min_work));
        }
        parts.join(":")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tuning_reads_back_as_its_label() {
        let o = GpuOptions::parse("wg=128:spd=400:cap=16").unwrap();
        assert_eq!(
            (o.workgroup_size, o.steps_per_dispatch, o.capacity),
            (128, 400, Some(16))
        );
        assert_eq!(o.label(), "wg=128:spd=400:cap=16");
        assert_eq!(GpuOptions::parse("").unwrap().label(), "");
        let all = GpuOptions::parse("dps=3:spec=0:wg=1").unwrap();
        assert_eq!(
            GpuOptions::parse(&all.label()).unwrap().label(),
            all.label()
        );
    }

    #[test]
    fn a_bad_tuning_names_the_setting_and_what_it_takes() {
        let err = |s: &str| GpuOptions::parse(s).unwrap_err().to_string();
        assert!(
            err("wg=0").contains("wg = 0: expected 1 to 1024"),
            "{}",
            err("wg=0")
        );
        assert!(err("wg=2048").contains("expected 1 to 1024"));
        assert!(err("spd=0").contains("spd = 0: expected 1 to"));
        assert!(err("cap=8").contains("cap = 8: expected one of [4, 16, 64]"));
        assert!(err("spd=ten").contains("spd = 'ten' is not a whole number"));
        assert!(err("speed=1").contains("unknown key 'speed' (wg, spd, dps, cap, spec)"));
        assert!(err("wg").contains("'wg' is not key=value"));
    }
}
