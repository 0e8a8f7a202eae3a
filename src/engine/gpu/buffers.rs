//! The device memory of a batch: one buffer per binding of `layout::BINDINGS` and a staging
//! buffer for read-backs, allocated when a chunk first needs that much and then rewritten with
//! `Queue::write_buffer` for every later chunk (as wgpu's examples do), instead of created and
//! dropped per chunk. A chunk binds only the part of each buffer it filled, so a larger buffer
//! left from an earlier chunk changes nothing the kernels see.

use super::layout::{GpuDispatch, GpuNetState, GpuRobotState, Slot, BINDINGS};
use super::packing::Packed;
use super::{GpuEngine, GpuError, NAN_BITS};
use bytemuck::Zeroable;
use std::sync::{Arc, Mutex};

/// Empty arrays still need a binding at least one element long: 256 bytes, more than any
/// struct of the prelude.
const MIN_BYTES: u64 = 256;

/// A buffer taken from the pool and the bytes of it that the chunk uses.
pub(crate) struct Bound {
    /// The buffer (at least `size` bytes).
    pub buffer: wgpu::Buffer,
    /// The bytes bound and read back.
    pub size: u64,
}

/// Buffers kept between chunks: one per binding, and the staging buffer.
#[derive(Default)]
pub(crate) struct Pool {
    slots: Vec<Option<wgpu::Buffer>>,
    staging: Option<wgpu::Buffer>,
}

/// The engine's pool, shared with the [`Buffers`] of the chunk in flight, which give their
/// buffers back when dropped. A second chunk in flight at the same time (two host threads)
/// finds the pool empty and allocates its own.
pub(crate) type SharedPool = Arc<Mutex<Pool>>;

/// Takes `slot`'s buffer from the pool if it holds at least `size` bytes.
fn take(pool: &SharedPool, index: usize, size: u64) -> Option<wgpu::Buffer> {
    let mut p = pool.lock().unwrap_or_else(|e| e.into_inner());
    if p.slots.len() <= index {
        p.slots.resize(index + 1, None);
    }
    match &p.slots[index] {
        Some(b) if b.size() >= size => p.slots[index].take(),
        _ => None,
    }
}

/// The buffers of one chunk of a batch.
pub(crate) struct Buffers {
    pub bind_group: wgpu::BindGroup,
    pub net_state: Bound,
    pub trace: Bound,
    pub test_out: Bound,
    /// Every buffer of the bind group, in `BINDINGS` order, given back to the pool on drop.
    held: Vec<Option<wgpu::Buffer>>,
    pool: SharedPool,
}

impl Drop for Buffers {
    fn drop(&mut self) {
        let mut p = self.pool.lock().unwrap_or_else(|e| e.into_inner());
        if p.slots.len() < self.held.len() {
            p.slots.resize(self.held.len(), None);
        }
        for (i, b) in self.held.iter_mut().enumerate() {
            let Some(b) = b.take() else { continue };
            // Keep the larger: the pool grows to the largest chunk and stays there.
            if p.slots[i].as_ref().is_none_or(|old| old.size() < b.size()) {
                p.slots[i] = Some(b);
            }
        }
    }
}

/// Inputs of one upload; `None` buffers get a small dummy.
pub(crate) struct Upload<'a> {
    pub packed: &'a Packed,
    pub net_state: Option<&'a [GpuNetState]>,
    pub trace_floats: usize,
    pub test_in: &'a [f32],
    pub test_out_floats: usize,
    pub dispatch: GpuDispatch,
}

impl GpuEngine {
    /// Fills every buffer of one upload (from the pool where it holds one large enough), and
    /// makes its bind group.
    pub(crate) fn upload(&self, up: &Upload) -> Buffers {
        let p = up.packed;
        let poison = |n: usize| vec![NAN_BITS; n.max(4)];
        let zero_state;
        let ns: &[GpuNetState] = match up.net_state {
            Some(s) => s,
            None => {
                zero_state = vec![GpuNetState::zeroed(); p.nets.len()];
                &zero_state
            }
        };
        // Every state element is written before it is read (q0 at the first dispatch): NaN
        // poison makes any element the kernel forgot show up as a diverged row.
        let state = poison(p.robots.len() * std::mem::size_of::<GpuRobotState>() / 4);
        let trace = poison(up.trace_floats);
        let plant_io = poison(p.plant_io);
        let test_out = poison(up.test_out_floats);
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST;
        let mut held = Vec::with_capacity(BINDINGS.len());
        let mut sizes = Vec::with_capacity(BINDINGS.len());
        for (i, b) in BINDINGS.iter().enumerate() {
            let (bytes, usage): (&[u8], _) = match b.slot {
                Slot::Dispatch => (
                    bytemuck::bytes_of(&up.dispatch),
                    wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                ),
                Slot::Nets => (bytemuck::cast_slice(&p.nets), storage),
                Slot::Robots => (bytemuck::cast_slice(&p.robots), storage),
                Slot::Coupling => (bytemuck::cast_slice(&p.coupling), storage),
                Slot::Dists => (bytemuck::cast_slice(&p.dists), storage),
                Slot::Plants => (bytemuck::cast_slice(&p.plants), storage),
                Slot::PlantIo => (bytemuck::cast_slice(&plant_io), storage),
                Slot::State => (bytemuck::cast_slice(&state), storage),
                Slot::NetState => (bytemuck::cast_slice(ns), storage),
                Slot::Trace => (bytemuck::cast_slice(&trace), storage),
                Slot::Paths => (bytemuck::cast_slice(&p.paths), storage),
                Slot::TestIn => (bytemuck::cast_slice(up.test_in), storage),
                Slot::TestOut => (bytemuck::cast_slice(&test_out), storage),
            };
            let size = (bytes.len() as u64).max(MIN_BYTES);
            let buffer = take(&self.pool, i, size).unwrap_or_else(|| {
                self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(b.name),
                    size,
                    usage,
                    mapped_at_creation: false,
                })
            });
            if !bytes.is_empty() {
                self.queue.write_buffer(&buffer, 0, bytes);
            }
            if (bytes.len() as u64) < size {
                // The padding of a short array reads as zeros, as a new buffer's would.
                let pad = vec![0u8; (size - bytes.len() as u64) as usize];
                self.queue.write_buffer(&buffer, bytes.len() as u64, &pad);
            }
            held.push(Some(buffer));
            sizes.push(size);
        }
        let entries: Vec<wgpu::BindGroupEntry> = held
            .iter()
            .zip(&sizes)
            .enumerate()
            .map(|(i, (b, &size))| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: b.as_ref().expect("held"),
                    offset: 0,
                    size: wgpu::BufferSize::new(size),
                }),
            })
            .collect();
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("syncsweep"),
            layout: &self.pipelines.layout,
            entries: &entries,
        });
        let bound = |s: Slot| {
            let i = BINDINGS.iter().position(|b| b.slot == s).unwrap();
            Bound {
                buffer: held[i].clone().expect("held"),
                size: sizes[i],
            }
        };
        Buffers {
            bind_group,
            net_state: bound(Slot::NetState),
            trace: bound(Slot::Trace),
            test_out: bound(Slot::TestOut),
            held,
            pool: self.pool.clone(),
        }
    }

    /// Copies the bound part of `src` into the staging buffer and reads it back as `T`s.
    pub(crate) fn read_back<T: bytemuck::Pod>(&self, src: &Bound) -> Result<Vec<T>, GpuError> {
        let size = src.size;
        let reuse = {
            let mut p = self.pool.lock().unwrap_or_else(|e| e.into_inner());
            match &p.staging {
                Some(b) if b.size() >= size => p.staging.take(),
                _ => None,
            }
        };
        let staging = reuse.unwrap_or_else(|| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("staging"),
                size,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        let v = self.map_staging::<T>(&src.buffer, &staging, size);
        let mut p = self.pool.lock().unwrap_or_else(|e| e.into_inner());
        if p.staging
            .as_ref()
            .is_none_or(|old| old.size() < staging.size())
        {
            p.staging = Some(staging);
        }
        v
    }

    /// The first `size` bytes of `src`, through `staging` (unmapped again when it returns).
    fn map_staging<T: bytemuck::Pod>(
        &self,
        src: &wgpu::Buffer,
        staging: &wgpu::Buffer,
        size: u64,
    ) -> Result<Vec<T>, GpuError> {
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(src, 0, staging, 0, size);
        self.queue.submit([enc.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        staging.map_async(wgpu::MapMode::Read, ..size, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| device_error("GPU device lost while waiting", e))?;
        rx.recv()
            .map_err(|e| device_error("the read-back was dropped", e))?
            .map_err(|e| device_error("cannot map the read-back buffer", e))?;
        let view = staging
            .get_mapped_range(..size)
            .map_err(|e| device_error("cannot read the mapped buffer", e))?;
        // Buffers are padded to a minimum size: whole elements only.
        let whole = view.len() / std::mem::size_of::<T>() * std::mem::size_of::<T>();
        let v: Vec<T> = bytemuck::pod_collect_to_vec(&view[..whole]);
        drop(view);
        staging.unmap();
        Ok(v)
    }
}

/// A wait or read-back that failed, with wgpu's words.
fn device_error(what: &'static str, e: impl std::fmt::Display) -> GpuError {
    GpuError::Failed {
        what,
        message: e.to_string(),
    }
}
