//! The wgpu instance, adapter, device and queue, chosen once and shared by the renderers.
use gridweave::{Error, Result};

/// Environment variable that restricts the backends searched for an adapter: a comma list of
/// `vulkan`, `metal`, `dx12`, `gl` (`vk`, `mtl`, `d3d12`, `gles` also work) or `none`.
/// Unset means every backend this build supports (Vulkan on Linux).
pub const BACKENDS_ENV: &str = "GRIDWEAVE_GPU_BACKENDS";

/// What `gridweave info` shows about one adapter.
#[derive(Clone, Debug, PartialEq)]
pub struct AdapterSummary {
    /// Adapter name, e.g. "llvmpipe (LLVM 19.1.7, 256 bits)".
    pub name: String,
    /// Backend: "vulkan", "gl", "metal", "dx12".
    pub backend: String,
    /// "discrete", "integrated", "cpu", "virtual" or "other".
    pub device_type: String,
    /// Driver name and version as the driver reports them.
    pub driver: String,
}

fn backend_name(b: wgpu::Backend) -> &'static str {
    match b {
        wgpu::Backend::Vulkan => "vulkan",
        wgpu::Backend::Metal => "metal",
        wgpu::Backend::Dx12 => "dx12",
        wgpu::Backend::Gl => "gl",
        wgpu::Backend::BrowserWebGpu => "webgpu",
        wgpu::Backend::Noop => "noop",
    }
}

fn summary(info: &wgpu::AdapterInfo) -> AdapterSummary {
    let device_type = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => "discrete",
        wgpu::DeviceType::IntegratedGpu => "integrated",
        wgpu::DeviceType::Cpu => "cpu",
        wgpu::DeviceType::VirtualGpu => "virtual",
        wgpu::DeviceType::Other => "other",
    };
    let driver = format!("{} {}", info.driver, info.driver_info)
        .trim()
        .to_string();
    AdapterSummary {
        name: info.name.clone(),
        backend: backend_name(info.backend).into(),
        device_type: device_type.into(),
        driver,
    }
}

/// The backends to search: [`BACKENDS_ENV`] if set, else all but the no-op backend.
pub fn requested_backends() -> Result<wgpu::Backends> {
    match std::env::var(BACKENDS_ENV) {
        Err(_) => Ok(wgpu::Backends::all() - wgpu::Backends::NOOP),
        Ok(v) => parse_backends(&v),
    }
}

/// Parses a comma list of backend names (see [`BACKENDS_ENV`]).
pub fn parse_backends(v: &str) -> Result<wgpu::Backends> {
    let mut b = wgpu::Backends::empty();
    for name in v.split(',').map(|s| s.trim().to_ascii_lowercase()) {
        b |= match name.as_str() {
            "" | "none" => wgpu::Backends::empty(),
            "vulkan" | "vk" => wgpu::Backends::VULKAN,
            "metal" | "mtl" => wgpu::Backends::METAL,
            "dx12" | "d3d12" => wgpu::Backends::DX12,
            "gl" | "gles" | "opengl" => wgpu::Backends::GL,
            "all" => wgpu::Backends::all() - wgpu::Backends::NOOP,
            other => {
                return Err(Error::InvalidArgument(format!(
                    "{BACKENDS_ENV}='{v}': unknown backend '{other}'; use vulkan, metal, dx12, gl, all or none"
                )))
            }
        };
    }
    Ok(b)
}

fn instance(backends: wgpu::Backends) -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = backends;
    desc.flags = wgpu::InstanceFlags::empty();
    wgpu::Instance::new(desc)
}

/// Every adapter found on the requested backends (empty when there is none).
pub fn adapters() -> Result<Vec<AdapterSummary>> {
    let backends = requested_backends()?;
    if backends.is_empty() {
        return Ok(Vec::new());
    }
    let inst = instance(backends);
    let found = pollster::block_on(inst.enumerate_adapters(backends));
    Ok(found.iter().map(|a| summary(&a.get_info())).collect())
}

/// A GPU device and queue with the adapter they came from.
pub struct GpuContext {
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    info: AdapterSummary,
    limits: wgpu::Limits,
    features: wgpu::Features,
}

fn backend_err(what: &str, e: impl std::fmt::Display) -> Error {
    Error::Backend(format!("GPU {what} failed: {e}"))
}

impl GpuContext {
    /// Opens the best adapter on the requested backends (high performance preferred, a
    /// software adapter such as Mesa's lavapipe accepted).
    ///
    /// Fails with [`Error::Backend`] and a message naming [`BACKENDS_ENV`] when no adapter
    /// exists.
    pub fn new() -> Result<Self> {
        Self::with_backends(requested_backends()?)
    }

    /// Opens the best adapter on `backends` (see [`GpuContext::new`]).
    pub fn with_backends(backends: wgpu::Backends) -> Result<Self> {
        let no_adapter = |detail: String| {
            Error::Backend(format!(
                "no GPU adapter found ({detail}); install a Vulkan driver (e.g. Debian's \
                 mesa-vulkan-drivers for the lavapipe software adapter) or use backend='cpu'"
            ))
        };
        if backends.is_empty() {
            return Err(no_adapter(format!("{BACKENDS_ENV} selects no backend")));
        }
        // native APIs first (Vulkan, Metal, DX12); OpenGL only when none of them has an adapter
        let primary = backends - wgpu::Backends::GL;
        let mut tried = Vec::new();
        let mut found = None;
        for b in [primary, backends & wgpu::Backends::GL] {
            if b.is_empty() {
                continue;
            }
            let inst = instance(b);
            let opts = wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: false,
                compatible_surface: None,
                apply_limit_buckets: false,
            };
            match pollster::block_on(inst.request_adapter(&opts)) {
                Ok(a) => {
                    found = Some(a);
                    break;
                }
                Err(e) => tried.push(format!("{b:?}: {e}")),
            }
        }
        let adapter = found.ok_or_else(|| no_adapter(tried.join("; ")))?;
        // The adapter's own limits: grid batches and volumes are sized by them.
        let limits = adapter.limits();
        // f32 blending (volume slices composited in a float framebuffer) where the adapter has it
        let features = adapter.features() & wgpu::Features::FLOAT32_BLENDABLE;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("gridweave"),
            required_features: features,
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| backend_err("device request", e))?;
        Ok(GpuContext {
            device,
            queue,
            info: summary(&adapter.get_info()),
            limits,
            features,
        })
    }

    /// The adapter in use.
    pub fn adapter(&self) -> &AdapterSummary {
        &self.info
    }

    /// True when f32 render targets can be blended (float slice compositing).
    pub fn float_blending(&self) -> bool {
        self.features.contains(wgpu::Features::FLOAT32_BLENDABLE)
    }

    /// Largest storage buffer binding in bytes.
    pub(crate) fn max_binding(&self) -> u64 {
        self.limits
            .max_storage_buffer_binding_size
            .min(self.limits.max_buffer_size)
    }

    /// Largest number of texture-array layers.
    pub(crate) fn max_layers(&self) -> u32 {
        self.limits.max_texture_array_layers
    }

    /// Largest 2-D texture side.
    pub(crate) fn max_texture_2d(&self) -> u32 {
        self.limits.max_texture_dimension_2d
    }

    /// Largest 3-D texture side.
    pub(crate) fn max_texture_3d(&self) -> u32 {
        self.limits.max_texture_dimension_3d
    }

    /// Waits for all submitted work; a device loss becomes [`Error::Backend`].
    pub(crate) fn wait(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| backend_err("wait", e))
    }

    /// Copies a mappable buffer's first `len` bytes back as f32 values.
    pub(crate) fn read_f32(&self, buf: &wgpu::Buffer, len: u64) -> Result<Vec<f32>> {
        let slice = buf.slice(..len);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        rx.recv()
            .map_err(|e| backend_err("read-back", e))?
            .map_err(|e| backend_err("read-back", e))?;
        let out = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| backend_err("read-back", e))?;
            bytemuck::cast_slice::<u8, f32>(&view).to_vec()
        };
        buf.unmap();
        Ok(out)
    }

    /// Runs `f` with wgpu's validation and out-of-memory errors captured (wgpu's default is to
    /// panic on them): a failure becomes [`Error::Backend`] naming `what`.
    pub(crate) fn scoped<T>(&self, what: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let invalid = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let r = f();
        let e_invalid = pollster::block_on(invalid.pop());
        let e_oom = pollster::block_on(oom.pop());
        match e_oom.or(e_invalid) {
            Some(e) => Err(Error::Backend(format!("GPU {what} failed: {e}"))),
            None => r,
        }
    }

    /// Largest buffer in bytes.
    pub(crate) fn max_buffer(&self) -> u64 {
        self.limits.max_buffer_size
    }

    /// Creates a shader module from WGSL source.
    pub(crate) fn shader(&self, label: &str, src: &str) -> wgpu::ShaderModule {
        self.device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(src.into()),
            })
    }
}

/// `items` in one uniform buffer at the adapter's dynamic-offset alignment, bound as one `T`
/// at binding 0 of `layout` (item k at dynamic offset k · stride); returns the bind group
/// (which keeps the buffer alive) and the stride.
pub(crate) fn uniform_array<T: bytemuck::Pod>(
    ctx: &GpuContext,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    items: &[T],
) -> (wgpu::BindGroup, u64) {
    use wgpu::util::DeviceExt;
    let min_align = ctx
        .device
        .limits()
        .min_uniform_buffer_offset_alignment
        .max(16) as usize;
    let size = std::mem::size_of::<T>();
    let stride = size.div_ceil(min_align) * min_align;
    let mut bytes = vec![0u8; stride * items.len().max(1)];
    for (k, it) in items.iter().enumerate() {
        bytes[k * stride..k * stride + size].copy_from_slice(bytemuck::bytes_of(it));
    }
    let buf = ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: &bytes,
            usage: wgpu::BufferUsages::UNIFORM,
        });
    let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: &buf,
                offset: 0,
                size: wgpu::BufferSize::new(size as u64),
            }),
        }],
    });
    (bind, stride as u64)
}
