//! Adapter and device set-up.

use super::GpuError;
use std::fmt;

/// What one adapter is and can do (the limits that bound a batch).
#[derive(Clone, Debug)]
pub struct AdapterReport {
    /// The adapter's name.
    pub name: String,
    /// Vulkan, Metal, DX12, GL.
    pub backend: String,
    /// Discrete, integrated, virtual or CPU.
    pub device_type: String,
    /// A CPU adapter (lavapipe, llvmpipe, SwiftShader): the kernels run on the host's cores.
    pub is_cpu: bool,
    /// Driver name and version.
    pub driver: String,
    /// Largest storage binding (bytes).
    pub max_storage_buffer_binding_size: u64,
    /// Largest buffer (bytes).
    pub max_buffer_size: u64,
    /// Workgroups per dispatch dimension.
    pub max_compute_workgroups_per_dimension: u32,
    /// Invocations per workgroup.
    pub max_compute_invocations_per_workgroup: u32,
}

impl fmt::Display for AdapterReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} ({}, {}; driver {}): max storage binding {} MiB, max buffer {} MiB, \
             max workgroups/dim {}, max invocations/workgroup {}",
            self.name,
            self.backend,
            self.device_type,
            self.driver,
            self.max_storage_buffer_binding_size >> 20,
            self.max_buffer_size >> 20,
            self.max_compute_workgroups_per_dimension,
            self.max_compute_invocations_per_workgroup
        )
    }
}

/// Mesa warns on every instance when `XDG_RUNTIME_DIR` is unset; point it at a private folder.
pub(crate) fn quiet_mesa() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let uid = std::fs::metadata("/proc/self").map(|m| {
                use std::os::unix::fs::MetadataExt;
                m.uid()
            });
            let dir = std::env::temp_dir().join(format!("xdg-{}", uid.unwrap_or(0)));
            if std::fs::create_dir_all(&dir).is_ok()
                && std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).is_ok()
            {
                // SAFETY-free in edition 2021: set before any thread of ours reads the
                // environment; Mesa reads it when the instance is created below.
                std::env::set_var("XDG_RUNTIME_DIR", &dir);
            }
        }
    }
}

pub(crate) fn instance() -> wgpu::Instance {
    quiet_mesa();
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = wgpu::Backends::VULKAN;
    wgpu::Instance::new(desc)
}

fn rank(t: wgpu::DeviceType) -> u32 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    }
}

pub(crate) fn report(a: &wgpu::Adapter) -> AdapterReport {
    let info = a.get_info();
    let l = a.limits();
    AdapterReport {
        name: info.name.clone(),
        backend: format!("{:?}", info.backend),
        device_type: format!("{:?}", info.device_type),
        is_cpu: info.device_type == wgpu::DeviceType::Cpu,
        driver: format!("{} {}", info.driver, info.driver_info)
            .trim()
            .to_string(),
        max_storage_buffer_binding_size: l.max_storage_buffer_binding_size,
        max_buffer_size: l.max_buffer_size,
        max_compute_workgroups_per_dimension: l.max_compute_workgroups_per_dimension,
        max_compute_invocations_per_workgroup: l.max_compute_invocations_per_workgroup,
    }
}

/// Every adapter wgpu finds (Vulkan), best first.
pub fn list_adapters() -> Vec<AdapterReport> {
    let inst = instance();
    let mut a = pollster::block_on(inst.enumerate_adapters(wgpu::Backends::VULKAN));
    a.sort_by_key(|x| rank(x.get_info().device_type));
    a.iter().map(report).collect()
}

/// The adapter `pick` would take, without opening a device.
pub fn best_adapter(name: Option<&str>) -> Result<AdapterReport, GpuError> {
    pick(&instance(), name).map(|a| report(&a))
}

/// Picks an adapter: the first whose name contains `name` (case-insensitive), else the best by
/// device type (discrete, integrated, virtual, CPU).
pub(crate) fn pick(inst: &wgpu::Instance, name: Option<&str>) -> Result<wgpu::Adapter, GpuError> {
    let mut all = pollster::block_on(inst.enumerate_adapters(wgpu::Backends::VULKAN));
    all.sort_by_key(|x| rank(x.get_info().device_type));
    if let Some(want) = name {
        let w = want.to_lowercase();
        let names: Vec<String> = all.iter().map(|a| a.get_info().name).collect();
        return all
            .into_iter()
            .find(|a| a.get_info().name.to_lowercase().contains(&w))
            .ok_or_else(|| GpuError::NoMatch {
                wanted: want.to_string(),
                found: names,
            });
    }
    if let Some(a) = all.into_iter().next() {
        return Ok(a);
    }
    // enumerate_adapters found nothing: ask request_adapter for its reason.
    let opts = wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        ..Default::default()
    };
    pollster::block_on(inst.request_adapter(&opts)).map_err(|e| GpuError::NoAdapter(e.to_string()))
}

pub(crate) fn device(adapter: &wgpu::Adapter) -> Result<(wgpu::Device, wgpu::Queue), GpuError> {
    // The adapter's own limits: batches are split by them, and lavapipe's exceed the defaults.
    let desc = wgpu::DeviceDescriptor {
        label: Some("syncsweep"),
        required_features: wgpu::Features::empty(),
        required_limits: adapter.limits(),
        experimental_features: wgpu::ExperimentalFeatures::disabled(),
        memory_hints: wgpu::MemoryHints::Performance,
        trace: wgpu::Trace::Off,
    };
    pollster::block_on(adapter.request_device(&desc)).map_err(|e| GpuError::Device(e.to_string()))
}
