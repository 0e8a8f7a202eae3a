//! What this machine offers the engines: the CPU's threads and vector instructions, the GPU
//! adapters wgpu finds, and which engine `--engine auto` would take (`syncsweep devices`,
//! `syncsweep.devices()`).

use super::{auto_choice, cpu::Isa, gpu, Result};
use std::fmt;

/// The engines' view of this machine.
#[derive(Clone, Debug)]
pub struct Devices {
    /// CPU threads.
    pub threads: usize,
    /// The widest vector instructions the CPU engine uses here.
    pub isa: Isa,
    /// Every instruction set this CPU can run.
    pub available: Vec<Isa>,
    /// The GPU adapters wgpu finds, best first.
    pub adapters: Vec<gpu::AdapterReport>,
    /// Which engine `auto` would take, and why.
    pub auto: String,
}

impl Devices {
    /// Looks at this machine.
    pub fn probe() -> Result<Devices> {
        let isa = Isa::best()?;
        let adapters = gpu::list_adapters();
        let best = gpu::best_adapter(None).map_err(|e| e.to_string());
        let (_, auto) = auto_choice(best.as_ref().map_err(|e| e.as_str()), false);
        Ok(Devices {
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            isa,
            available: Isa::available(),
            adapters,
            auto,
        })
    }
}

impl fmt::Display for Devices {
    /// The lines `syncsweep devices` prints.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let others: Vec<String> = self.available.iter().map(|i| i.to_string()).collect();
        writeln!(
            f,
            "cpu: {} threads; f64 vectors {} ({} networks per vector; available: {})",
            self.threads,
            self.isa,
            self.isa.lanes(),
            others.join(", ")
        )?;
        if self.adapters.is_empty() {
            writeln!(f, "gpu: no adapter found (install a Vulkan driver, e.g. Debian's mesa-vulkan-drivers for lavapipe); auto runs the CPU engine")?;
        }
        for a in &self.adapters {
            let tag = if a.is_cpu {
                " [CPU adapter: auto prefers the CPU engine]"
            } else {
                ""
            };
            writeln!(f, "gpu: {a}{tag}")?;
        }
        writeln!(f, "{}", self.auto)
    }
}
