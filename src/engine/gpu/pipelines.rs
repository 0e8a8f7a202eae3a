//! Shader assembly and the compute pipelines, created once per variant and reused.

use super::layout::{Access, BINDINGS};
use super::variant::Spec;
use super::GpuError;
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// Runs a compile of `what`, saying on stderr when it took long (on a CPU adapter a pipeline
/// takes from half a second to a minute), and letting Ctrl-C end the process while it runs.
fn compiling<T>(what: &str, f: impl FnOnce() -> T) -> T {
    let t0 = std::time::Instant::now();
    let announce = std::thread::scope(|s| {
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        // Say so only when it lasts: a fast compile prints nothing.
        let notice = s.spawn(move || {
            if rx.recv_timeout(std::time::Duration::from_secs(1)).is_err() {
                eprintln!("gpu: compiling the {what} (Ctrl-C stops) ...");
                return true;
            }
            false
        });
        let out = crate::interrupt::immediately(f);
        let _ = tx.send(());
        (out, notice.join().unwrap_or(false))
    });
    let (out, announced) = announce;
    if announced {
        eprintln!(
            "gpu: compiled the {what} in {:.1} s",
            t0.elapsed().as_secs_f64()
        );
    }
    out
}

/// The shader sources in the order they are concatenated after the generated prelude: the
/// network accessors, then one file per CPU module in dependency order, the batch entry points.
pub(crate) const SHADER_FILES: [(&str, &str); 11] = [
    ("net.wgsl", include_str!("../../../shaders/net.wgsl")),
    (
        "kinematics.wgsl",
        include_str!("../../../shaders/kinematics.wgsl"),
    ),
    (
        "dynamics.wgsl",
        include_str!("../../../shaders/dynamics.wgsl"),
    ),
    (
        "trajectory.wgsl",
        include_str!("../../../shaders/trajectory.wgsl"),
    ),
    (
        "disturbance.wgsl",
        include_str!("../../../shaders/disturbance.wgsl"),
    ),
    (
        "control.wgsl",
        include_str!("../../../shaders/control.wgsl"),
    ),
    (
        "estimate.wgsl",
        include_str!("../../../shaders/estimate.wgsl"),
    ),
    (
        "integrate.wgsl",
        include_str!("../../../shaders/integrate.wgsl"),
    ),
    (
        "metrics.wgsl",
        include_str!("../../../shaders/metrics.wgsl"),
    ),
    ("plant.wgsl", include_str!("../../../shaders/plant.wgsl")),
    ("step.wgsl", include_str!("../../../shaders/step.wgsl")),
];

/// The test entry points live in their own file, compiled only when a test kernel is used.
pub(crate) const TEST_SHADER: (&str, &str) =
    ("tests.wgsl", include_str!("../../../shaders/tests.wgsl"));

/// The generated prelude of the variant of `capacity` robots, then the kernels.
pub fn source(capacity: u32, with_tests: bool) -> String {
    let mut s = super::prelude::prelude(capacity);
    for (name, text) in SHADER_FILES.iter() {
        s.push_str(&format!("\n// ---- {name} ----\n"));
        s.push_str(text);
    }
    if with_tests {
        s.push('\n');
        s.push_str(&super::test_records::test_prelude());
        let (name, text) = TEST_SHADER;
        s.push_str(&format!("\n// ---- {name} ----\n"));
        s.push_str(text);
    }
    s
}

/// Compiles WGSL, returning naga's message (with the line) on failure.
pub fn compile(
    device: &wgpu::Device,
    label: &str,
    src: &str,
) -> Result<wgpu::ShaderModule, GpuError> {
    compile_with(device, label, src, true)
}

/// As [`compile`]; `checked = false` leaves out naga's runtime bounds checks and loop bounding.
pub(crate) fn compile_with(
    device: &wgpu::Device,
    label: &str,
    src: &str,
    checked: bool,
) -> Result<wgpu::ShaderModule, GpuError> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let desc = wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(src.into()),
    };
    let module = if checked {
        device.create_shader_module(desc)
    } else {
        // SAFETY: every index the kernels use is bounded by host-validated data: robot loops by
        // n_robots <= MAX_ROBOTS (GpuEngine::validate, capacity_for), buffer offsets by Packed,
        // which sizes every buffer for exactly the offsets it hands out; every loop is bounded
        // by n_robots, n_dist, n_steps or steps_per_dispatch.
        unsafe { device.create_shader_module_trusted(desc, wgpu::ShaderRuntimeChecks::unchecked()) }
    };
    let info = pollster::block_on(module.get_compilation_info());
    let err = pollster::block_on(scope.pop());
    let mut msgs = Vec::new();
    for m in &info.messages {
        if m.message_type == wgpu::CompilationMessageType::Error {
            let at = m
                .location
                .map(|l| format!(" at line {}:{}", l.line_number, l.line_position))
                .unwrap_or_default();
            msgs.push(format!("{}{at}", m.message));
        }
    }
    // The error scope repeats the compilation messages; keep it only when they said nothing.
    if let (Some(e), true) = (err, msgs.is_empty()) {
        msgs.push(e.to_string());
    }
    if msgs.is_empty() {
        Ok(module)
    } else {
        Err(GpuError::Shader {
            label: label.to_string(),
            messages: msgs,
        })
    }
}

/// The one bind group layout every pipeline shares ([`BINDINGS`]).
pub(crate) fn bind_group_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let entries: Vec<wgpu::BindGroupLayoutEntry> = BINDINGS
        .iter()
        .enumerate()
        .map(|(i, b)| wgpu::BindGroupLayoutEntry {
            binding: i as u32,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: match b.access {
                    Access::Uniform => wgpu::BufferBindingType::Uniform,
                    Access::Read => wgpu::BufferBindingType::Storage { read_only: true },
                    Access::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
                },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        })
        .collect();
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("syncsweep bindings"),
        entries: &entries,
    })
}

/// Pipelines, built on first use and kept.
pub(crate) struct Pipelines {
    /// The bind group layout every pipeline shares.
    pub layout: wgpu::BindGroupLayout,
    /// Compile with naga's runtime checks (GpuOptions::shader_checks).
    pub checked: bool,
    pipeline_layout: wgpu::PipelineLayout,
    modules: Mutex<HashMap<(u32, bool), wgpu::ShaderModule>>,
    cache: Mutex<HashMap<PipelineKey, wgpu::ComputePipeline>>,
    /// Nanoseconds spent compiling shader modules and pipelines so far.
    compile_ns: AtomicU64,
}

/// A pipeline's identity: entry point, capacity, workgroup size, specialisation.
type PipelineKey = (String, u32, u32, Option<Spec>);

impl Pipelines {
    /// No pipeline yet; each is compiled on first use.
    pub fn new(device: &wgpu::Device, checked: bool) -> Pipelines {
        let layout = bind_group_layout(device);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("syncsweep"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        Pipelines {
            layout,
            checked,
            pipeline_layout,
            modules: Mutex::new(HashMap::new()),
            cache: Mutex::new(HashMap::new()),
            compile_ns: AtomicU64::new(0),
        }
    }

    /// Seconds spent compiling shader modules and pipelines so far.
    pub(crate) fn compile_s(&self) -> f64 {
        self.compile_ns.load(Ordering::Relaxed) as f64 * 1e-9
    }

    /// [`compiling`], its time added to [`Pipelines::compile_s`].
    fn timed<T>(&self, what: &str, f: impl FnOnce() -> T) -> T {
        let t0 = std::time::Instant::now();
        let out = compiling(what, f);
        let ns = t0.elapsed().as_nanos().min(u64::MAX as u128) as u64;
        self.compile_ns.fetch_add(ns, Ordering::Relaxed);
        out
    }

    /// The pipeline of `entry` at private capacity `capacity` and workgroup size `wg`
    /// (ignored by the test kernels, which fix 64), specialised to `spec` (`None`: every
    /// setting read from the network, as the test kernels do).
    pub fn get(
        &self,
        device: &wgpu::Device,
        entry: &str,
        capacity: u32,
        wg: u32,
        spec: Option<Spec>,
    ) -> Result<wgpu::ComputePipeline, GpuError> {
        let key = (entry.to_string(), capacity, wg, spec);
        if let Some(p) = self.cache.lock().unwrap().get(&key) {
            return Ok(p.clone());
        }
        let with_tests = entry.starts_with("test_");
        let module = {
            let mut mods = self.modules.lock().unwrap();
            match mods.get(&(capacity, with_tests)) {
                Some(m) => m.clone(),
                None => {
                    let label = format!("syncsweep (MAX_ROBOTS = {capacity})");
                    let m = self.timed(&label, || {
                        compile_with(device, &label, &source(capacity, with_tests), self.checked)
                    })?;
                    mods.insert((capacity, with_tests), m.clone());
                    m
                }
            }
        };
        let mut constants: Vec<(&str, f64)> = if with_tests {
            vec![]
        } else {
            vec![("WORKGROUP_SIZE", wg as f64)]
        };
        if let Some(spec) = spec {
            constants.extend(spec.constants());
        }
        let what = match spec {
            Some(s) => format!("{entry} pipeline (capacity {capacity}; {s})"),
            None => format!("{entry} pipeline (capacity {capacity})"),
        };
        let (p, err) = self.timed(&what, || {
            let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
            let p = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&self.pipeline_layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &constants,
                    zero_initialize_workgroup_memory: false,
                },
                cache: None,
            });
            (p, pollster::block_on(scope.pop()))
        });
        if let Some(e) = err {
            return Err(GpuError::Pipeline {
                entry: entry.to_string(),
                capacity,
                workgroup: wg,
                spec: spec.map_or("generic".to_string(), |s| s.to_string()),
                message: e.to_string(),
            });
        }
        self.cache.lock().unwrap().insert(key, p.clone());
        Ok(p)
    }
}
