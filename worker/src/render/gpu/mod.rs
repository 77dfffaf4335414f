//! The wgpu backend: one device per process, shared by every renderer, and
//! three compute passes (coverage, union, edge-sampled gradient) that a
//! [`GpuBatch`] records for many canvases at once.
//!
//! A failure here never fails a job: every call returns a [`GpuError`], the
//! [`crate::render::Renderer`] that made it falls back to the CPU, and the
//! device is marked unusable for the rest of the process.

mod batch;
mod flatten;

pub use batch::{Backward, Canvas, GpuBatch};

use super::Backend;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Duration;

/// How long a submission may take before the device counts as lost.
pub(crate) const GPU_TIMEOUT: Duration = Duration::from_secs(20);

/// Why the GPU cannot be used.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum GpuError {
    #[error("no GPU adapter found ({0})")]
    NoAdapter(String),
    #[error("the GPU device could not be opened: {0}")]
    Device(String),
    #[error("the GPU device was lost: {0}")]
    Lost(String),
    #[error("a GPU submission did not finish within {0:?}")]
    Timeout(Duration),
    #[error("this canvas cannot be drawn on the GPU: {0}")]
    Unsupported(String),
}

/// An open device with the renderer's pipelines.
pub struct Gpu {
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    pub(crate) coverage: wgpu::ComputePipeline,
    pub(crate) union: wgpu::ComputePipeline,
    pub(crate) edge: wgpu::ComputePipeline,
    /// Set by the device-lost callback and by uncaptured errors.
    failure: Arc<Mutex<Option<String>>>,
    failed: Arc<AtomicBool>,
}

impl std::fmt::Debug for Gpu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.label())
    }
}

impl Gpu {
    /// The process's device for `backend` (`Auto` or `Wgpu`), opened once.
    pub fn shared(backend: Backend) -> Result<Arc<Gpu>, GpuError> {
        type Opened = Result<Arc<Gpu>, GpuError>;
        static OPEN: OnceLock<Mutex<HashMap<Backend, Opened>>> = OnceLock::new();
        let mut open = OPEN.get_or_init(Default::default).lock().unwrap_or_else(|e| e.into_inner());
        let entry = open.entry(backend).or_insert_with(|| Gpu::open(backend).map(Arc::new));
        match entry {
            Ok(gpu) if gpu.failed.load(Ordering::Relaxed) => Err(GpuError::Lost(gpu.failure())),
            other => other.clone(),
        }
    }

    /// Opens a new device: a discrete GPU first, then an integrated one; a
    /// software adapter only for [`Backend::Wgpu`].
    pub fn open(backend: Backend) -> Result<Gpu, GpuError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: wgpu::Backends::VULKAN | wgpu::Backends::METAL | wgpu::Backends::DX12,
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        let rank = |t: wgpu::DeviceType| match t {
            wgpu::DeviceType::DiscreteGpu => Some(0),
            wgpu::DeviceType::IntegratedGpu => Some(1),
            wgpu::DeviceType::VirtualGpu | wgpu::DeviceType::Other => Some(2),
            wgpu::DeviceType::Cpu if backend == Backend::Wgpu => Some(3),
            wgpu::DeviceType::Cpu => None,
        };
        let seen: Vec<String> = adapters.iter().map(|a| describe(&a.get_info())).collect();
        let adapter = adapters
            .into_iter()
            .filter_map(|a| rank(a.get_info().device_type).map(|r| (r, a)))
            .min_by_key(|(r, _)| *r)
            .map(|(_, a)| a)
            .ok_or_else(|| {
                GpuError::NoAdapter(if seen.is_empty() {
                    "no Vulkan, Metal or DX12 adapter".into()
                } else {
                    format!("only software adapters: {}; --backend wgpu uses them", seen.join(", "))
                })
            })?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("mst renderer"),
            required_limits: wgpu::Limits {
                max_storage_buffer_binding_size: adapter.limits().max_storage_buffer_binding_size,
                max_buffer_size: adapter.limits().max_buffer_size,
                max_storage_buffers_per_shader_stage: 9,
                ..wgpu::Limits::downlevel_defaults()
            },
            ..Default::default()
        }))
        .map_err(|e| GpuError::Device(e.to_string()))?;
        let failure = Arc::new(Mutex::new(None::<String>));
        let failed = Arc::new(AtomicBool::new(false));
        let note = {
            let (failure, failed) = (failure.clone(), failed.clone());
            move |why: String| {
                failed.store(true, Ordering::Relaxed);
                failure.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert(why);
            }
        };
        {
            let note = note.clone();
            device.set_device_lost_callback(move |reason, message| note(format!("{reason:?}: {message}")));
        }
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| note(e.to_string())));
        let pipeline = |name: &str, source: &str| {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(name),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(name),
                layout: None,
                module: &module,
                entry_point: Some("main"),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let gpu = Gpu {
            coverage: pipeline("coverage", include_str!("coverage.wgsl")),
            union: pipeline("union", include_str!("union.wgsl")),
            edge: pipeline("edge", include_str!("edge.wgsl")),
            device,
            queue,
            info,
            failure,
            failed,
        };
        gpu.check()?;
        Ok(gpu)
    }

    /// `wgpu: <adapter> (<api>, <type>)`, as results record it.
    pub fn label(&self) -> String {
        format!("wgpu: {}", describe(&self.info))
    }

    /// A real GPU, not a software rasteriser: what `--gpu` may claim.
    pub fn is_hardware(&self) -> bool {
        !matches!(self.info.device_type, wgpu::DeviceType::Cpu)
    }

    /// Simulates losing the device (tests of the CPU fallback).
    pub fn destroy(&self) {
        self.device.destroy();
    }

    fn failure(&self) -> String {
        self.failure.lock().unwrap_or_else(|e| e.into_inner()).clone().unwrap_or_else(|| "unknown".into())
    }

    /// Err once the device is lost or reported an error.
    pub(crate) fn check(&self) -> Result<(), GpuError> {
        if self.failed.load(Ordering::Relaxed) { Err(GpuError::Lost(self.failure())) } else { Ok(()) }
    }

    /// Waits for everything submitted so far, at most [`GPU_TIMEOUT`].
    pub(crate) fn wait(&self, submission: wgpu::SubmissionIndex) -> Result<(), GpuError> {
        self.device
            .poll(wgpu::PollType::Wait { submission_index: Some(submission), timeout: Some(GPU_TIMEOUT) })
            .map_err(|e| match e {
                wgpu::PollError::Timeout => GpuError::Timeout(GPU_TIMEOUT),
                other => GpuError::Lost(other.to_string()),
            })?;
        self.check()
    }
}

fn describe(info: &wgpu::AdapterInfo) -> String {
    let kind = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => "discrete GPU",
        wgpu::DeviceType::IntegratedGpu => "integrated GPU",
        wgpu::DeviceType::VirtualGpu => "virtual GPU",
        wgpu::DeviceType::Cpu => "software",
        wgpu::DeviceType::Other => "other",
    };
    format!("{} ({:?}, {kind})", info.name, info.backend)
}

#[cfg(test)]
mod tests;
