//! Volumes on the GPU (the paper's §3.3): the volume as a 3-D texture, texture-based slicing
//! with view-aligned slice polygons blended back to front by the raster pipeline, each pixel
//! class of the m × m tile (one grid of the layout, one texture-array layer) with its own
//! interleaved plane offset, and a compute-shader ray marcher with the same offsets.
//!
//! The geometry is the core's: the volume's [`VolumeView`] (voxel centre (i, j, k) at
//! ((i − (nx − 1)/2)·sx, …)), its orthographic [`Camera`] (rays start on the plane through
//! the volume centre), its [`ClassLayout`]; P planes over the camera's depth range [−h, h] with
//! h = Σ|fₐ|·half-extentₐ (at most the bounding radius), plane k of a grid with depth offset
//! δ at depth −h + (k + δ)·Δ, trilinear interpolation clamped to the box of voxel centres, a
//! premultiplied lookup table indexed by round((v − low)·(L − 1)/(high − low)) of the
//! interpolated stored value v (the texture holds the stored type), and emission–absorption
//! compositing (`acc = s + (1 − s.a)·acc` back to front; `acc += (1 − acc.a)·s` front to
//! back with early termination). The grid's depth offset is its first extra dimension.
//!
//! Differences from the CPU: rays are set up in f32 on the GPU (f64 then f32 on the CPU), so a
//! trilinear value may land in the neighbouring lookup-table entry; float slicing blends in
//! f32 where the adapter supports f32 blending and in f16 otherwise; 8-bit slicing composites
//! in an 8-bit unorm framebuffer (the hardware's rounding). Only the orthographic camera is
//! implemented here. Only the WGSL structs mirror Rust (tested to agree in size and offsets).
use crate::context::GpuContext;
use crate::interleave::{batch_len, GpuInterleaver, GridLayers};
use gridweave::volume::{Camera, ClassLayout, Projection, VolumeView, VoxelSlice};
use gridweave::{Error, Filter, Grid, GridRenderer, Layout, Result};

/// A volume uploaded as a 3-D texture of its stored type (R8Uint, R16Uint, R16Sint, R32Float:
/// no normalised copy; the shader maps interpolated stored values through the window as the
/// CPU does), with the core's view of it (dimensions, spacing and the world ↔ voxel-index
/// convention).
pub struct GpuVolume<'c> {
    ctx: &'c GpuContext,
    vol: VolumeView<'c>,
    view: wgpu::TextureView,
}

/// The texture format, the shader's texel type and the bytes of a stored volume.
fn texels<'a>(v: VoxelSlice<'a>) -> (wgpu::TextureFormat, &'static str, usize, &'a [u8]) {
    use wgpu::TextureFormat as F;
    match v {
        VoxelSlice::U8(d) => (F::R8Uint, "u32", 1, d),
        VoxelSlice::U16(d) => (F::R16Uint, "u32", 2, bytemuck::cast_slice(d)),
        VoxelSlice::I16(d) => (F::R16Sint, "i32", 2, bytemuck::cast_slice(d)),
        VoxelSlice::F32(d) => (F::R32Float, "f32", 4, bytemuck::cast_slice(d)),
    }
}

impl<'c> GpuVolume<'c> {
    /// Uploads the volume `vol` (checked by [`VolumeView::new`]).
    pub fn new(ctx: &'c GpuContext, vol: VolumeView<'c>) -> Result<Self> {
        let dims = vol.dims();
        let max = ctx.max_texture_3d() as usize;
        if dims.iter().any(|&n| n > max) {
            return Err(Error::TooLarge(format!(
                "a {} × {} × {} volume exceeds this adapter's 3-D texture limit of {max} per side",
                dims[0], dims[1], dims[2]
            )));
        }
        let view = ctx.scoped("volume upload", || {
            let size = wgpu::Extent3d {
                width: dims[0] as u32,
                height: dims[1] as u32,
                depth_or_array_layers: dims[2] as u32,
            };
            let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("volume"),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D3,
                format: texels(vol.voxels()).0,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            });
            ctx.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                // the stored values as they are (the window is applied in the shader)
                texels(vol.voxels()).3,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some((dims[0] * texels(vol.voxels()).2) as u32),
                    rows_per_image: Some(dims[1] as u32),
                },
                size,
            );
            Ok(texture.create_view(&Default::default()))
        })?;
        Ok(GpuVolume { ctx, vol, view })
    }

    /// The core's view of the uploaded volume.
    pub fn volume(&self) -> VolumeView<'c> {
        self.vol
    }
}

/// Which GPU volume renderer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VolumeMethod {
    /// View-aligned slice polygons blended back to front by the raster pipeline.
    Slices,
    /// A compute-shader ray marcher, samples one plane spacing apart from the ray's entry.
    RayMarch,
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct Params {
    pub(crate) dims: [f32; 4],
    pub(crate) dir: [f32; 4],
    pub(crate) near: f32,
    pub(crate) delta: f32,
    pub(crate) planes: u32,
    pub(crate) bits8: u32,
    pub(crate) stop: f32,
    pub(crate) lut_max: f32,
    /// The window's low end and lut_max / (high − low): the LUT position of an interpolated
    /// stored value v is (v − low)·scale + ½, as on the CPU.
    pub(crate) low: f32,
    pub(crate) scale: f32,
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct GridRay {
    pub(crate) origin: [f32; 4],
    pub(crate) da: [f32; 4],
    pub(crate) db: [f32; 4],
    pub(crate) size: [u32; 4],
}

/// Renders grids of a volume layout on the GPU (a [`GridRenderer`]).
pub struct VolumeRenderer<'c> {
    vol: &'c GpuVolume<'c>,
    camera: Camera,
    method: VolumeMethod,
    planes: usize,
    near: f64,
    delta: f64,
    bits8: bool,
    stop: f32,
    lut: wgpu::Buffer,
    lut_len: usize,
    format: wgpu::TextureFormat,
    render_layout: wgpu::BindGroupLayout,
    compute_layout: wgpu::BindGroupLayout,
    slices: wgpu::RenderPipeline,
    march: wgpu::ComputePipeline,
}

impl<'c> VolumeRenderer<'c> {
    /// A renderer of `planes` planes (or samples over the depth range) with the premultiplied
    /// lookup table `lut` (the CPU's `TransferFunction::lut(Δ / min spacing)`), compositing
    /// in an 8-bit framebuffer when `bits8`; the ray marcher stops at opacity
    /// `early_termination` (1 disables it).
    pub fn new(
        vol: &'c GpuVolume<'c>,
        lut: &[[f32; 4]],
        camera: Camera,
        method: VolumeMethod,
        planes: usize,
        bits8: bool,
        early_termination: f32,
    ) -> Result<Self> {
        let ctx = vol.ctx;
        if !(1..=1 << 16).contains(&planes) {
            return Err(Error::InvalidArgument(format!(
                "the number of planes must be between 1 and 65536, got {planes}"
            )));
        }
        if lut.len() < 2 || lut.iter().any(|c| c.iter().any(|v| !v.is_finite())) {
            return Err(Error::InvalidArgument(
                "the lookup table needs at least 2 finite entries".into(),
            ));
        }
        if !(early_termination > 0.0 && early_termination <= 1.0) {
            return Err(Error::InvalidArgument(format!(
                "early termination must lie in (0, 1], got {early_termination}"
            )));
        }
        if camera.projection() != Projection::Orthographic {
            return Err(Error::InvalidArgument(
                "the GPU volume renderer has the orthographic camera only; use backend='cpu' for perspective".into(),
            ));
        }
        // the CPU renderers' planes: the camera's depth range over the box, P planes
        let (near, far) = camera.depth_range(vol.vol.half_extent());
        let delta = (far - near) / planes as f64;
        use wgpu::util::DeviceExt;
        let lut_buf = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("lut"),
                contents: bytemuck::cast_slice(lut),
                usage: wgpu::BufferUsages::STORAGE,
            });
        let format = if bits8 {
            wgpu::TextureFormat::Rgba8Unorm
        } else if ctx.float_blending() {
            wgpu::TextureFormat::Rgba32Float
        } else {
            wgpu::TextureFormat::Rgba16Float
        };
        // the shader reads the texel type of the stored voxels
        let (_, texel, _, _) = texels(vol.vol.voxels());
        let src = include_str!("shaders/volume.wgsl")
            .replace("texture_3d<f32>", &format!("texture_3d<{texel}>"));
        let module = ctx.shader("volume", &src);
        let vis = wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE;
        let e = |binding: u32, ty: wgpu::BindingType| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: vis,
            ty,
            count: None,
        };
        let ro = wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        };
        let mut entries = vec![
            e(
                0,
                wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
            ),
            e(
                1,
                wgpu::BindingType::Texture {
                    sample_type: match texel {
                        "u32" => wgpu::TextureSampleType::Uint,
                        "i32" => wgpu::TextureSampleType::Sint,
                        _ => wgpu::TextureSampleType::Float { filterable: false },
                    },
                    view_dimension: wgpu::TextureViewDimension::D3,
                    multisampled: false,
                },
            ),
            e(2, ro),
            e(3, ro),
        ];
        let render_layout = ctx
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("volume"),
                entries: &entries,
            });
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: 4,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::StorageTexture {
                access: wgpu::StorageTextureAccess::WriteOnly,
                format: wgpu::TextureFormat::Rgba32Float,
                view_dimension: wgpu::TextureViewDimension::D2Array,
            },
            count: None,
        });
        let compute_layout =
            ctx.device
                .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("volume march"),
                    entries: &entries,
                });
        let rpl = ctx
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("slices"),
                bind_group_layouts: &[Some(&render_layout)],
                immediate_size: 0,
            });
        let cpl = ctx
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("march"),
                bind_group_layouts: &[Some(&compute_layout)],
                immediate_size: 0,
            });
        let blend = wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::One,
            dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
            operation: wgpu::BlendOperation::Add,
        };
        let slices = ctx
            .device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("slices"),
                layout: Some(&rpl),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("slice_vs"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState {
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: None,
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("slice_fs"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend: Some(wgpu::BlendState {
                            color: blend,
                            alpha: blend,
                        }),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            });
        let march = ctx
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("march"),
                layout: Some(&cpl),
                module: &module,
                entry_point: Some("march"),
                compilation_options: Default::default(),
                cache: None,
            });
        Ok(VolumeRenderer {
            vol,
            camera,
            method,
            planes,
            near,
            delta,
            bits8,
            stop: early_termination,
            lut: lut_buf,
            lut_len: lut.len(),
            format,
            render_layout,
            compute_layout,
            slices,
            march,
        })
    }

    /// Depth between planes (world units).
    pub fn plane_spacing(&self) -> f64 {
        self.delta
    }

    fn grid_ray(&self, g: &Grid) -> Result<GridRay> {
        let off = g.extra.first().copied().unwrap_or(0.0);
        if !(0.0..1.0).contains(&off) {
            return Err(Error::InvalidArgument(format!(
                "depth offset {off} of grid {} is outside [0, 1)",
                g.index
            )));
        }
        let (v, cam) = (self.vol.vol, &self.camera);
        let o = v.to_index(cam.ray(g.offset[0], g.offset[1]).origin);
        let ox = v.to_index(cam.ray(g.offset[0] + g.spacing[0], g.offset[1]).origin);
        let oy = v.to_index(cam.ray(g.offset[0], g.offset[1] + g.spacing[1]).origin);
        Ok(GridRay {
            origin: [o[0] as f32, o[1] as f32, o[2] as f32, off as f32],
            da: [
                (ox[0] - o[0]) as f32,
                (ox[1] - o[1]) as f32,
                (ox[2] - o[2]) as f32,
                0.0,
            ],
            db: [
                (oy[0] - o[0]) as f32,
                (oy[1] - o[1]) as f32,
                (oy[2] - o[2]) as f32,
                0.0,
            ],
            size: [g.size[0] as u32, g.size[1] as u32, 0, 0],
        })
    }

    /// Renders `grids` into the layers of one texture array (grid k into layer k).
    pub fn render_layers(&self, grids: &[&Grid]) -> Result<GridLayers> {
        use wgpu::util::DeviceExt;
        let ctx = self.vol.ctx;
        let rays = grids
            .iter()
            .map(|g| self.grid_ray(g))
            .collect::<Result<Vec<_>>>()?;
        let (dims, s) = (self.vol.vol.dims(), self.vol.vol.spacing());
        let f = self.camera.forward();
        let params = Params {
            dims: [
                dims[0] as f32,
                dims[1] as f32,
                dims[2] as f32,
                self.planes as f32,
            ],
            dir: [
                (f[0] / s[0]) as f32,
                (f[1] / s[1]) as f32,
                (f[2] / s[2]) as f32,
                0.0,
            ],
            near: self.near as f32,
            delta: self.delta as f32,
            planes: self.planes as u32,
            bits8: u32::from(self.bits8),
            stop: self.stop,
            lut_max: (self.lut_len - 1) as f32,
            low: self.vol.vol.window()[0] as f32,
            scale: ((self.lut_len - 1) as f64
                / (self.vol.vol.window()[1] - self.vol.vol.window()[0])) as f32,
        };
        let pbuf = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("volume params"),
                contents: bytemuck::bytes_of(&params),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        let gbuf = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("grid rays"),
                contents: if rays.is_empty() {
                    &[0u8; 64]
                } else {
                    bytemuck::cast_slice(&rays)
                },
                usage: wgpu::BufferUsages::STORAGE,
            });
        let lsize = GridLayers::size_for(grids);
        let n = grids.len() as u32;
        let mut entries = vec![
            wgpu::BindGroupEntry {
                binding: 0,
                resource: pbuf.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::TextureView(&self.vol.view),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: self.lut.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: gbuf.as_entire_binding(),
            },
        ];
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        let layers = match self.method {
            VolumeMethod::RayMarch => {
                let layers =
                    GridLayers::with_format(ctx, lsize, n, wgpu::TextureFormat::Rgba32Float, true)?;
                entries.push(wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::TextureView(&layers.view),
                });
                let bg = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("march"),
                    layout: &self.compute_layout,
                    entries: &entries,
                });
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("march"),
                    timestamp_writes: None,
                });
                pass.set_pipeline(&self.march);
                pass.set_bind_group(0, &bg, &[]);
                pass.dispatch_workgroups(lsize[0].div_ceil(8), lsize[1].div_ceil(8), n);
                drop(pass);
                layers
            }
            VolumeMethod::Slices => {
                let layers = GridLayers::with_format(ctx, lsize, n, self.format, false)?;
                let bg = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("slices"),
                    layout: &self.render_layout,
                    entries: &entries,
                });
                for (k, g) in grids.iter().enumerate() {
                    let lview = layers.layer_view(k);
                    let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                        label: Some("slices"),
                        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                            view: &lview,
                            depth_slice: None,
                            resolve_target: None,
                            ops: wgpu::Operations {
                                load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                                store: wgpu::StoreOp::Store,
                            },
                        })],
                        depth_stencil_attachment: None,
                        timestamp_writes: None,
                        occlusion_query_set: None,
                        multiview_mask: None,
                    });
                    if g.is_empty() {
                        continue;
                    }
                    pass.set_pipeline(&self.slices);
                    pass.set_viewport(0.0, 0.0, g.size[0] as f32, g.size[1] as f32, 0.0, 1.0);
                    pass.set_bind_group(0, &bg, &[]);
                    let p = self.planes as u32;
                    pass.draw(0..6, k as u32 * p..(k as u32 + 1) * p);
                }
                layers
            }
        };
        ctx.queue.submit([enc.finish()]);
        Ok(layers)
    }

    /// Renders the pixel classes on the GPU (layers, then the compute interleave pass; box
    /// filter): the GPU counterpart of the CPU renderers' `render_classes`. Returns
    /// H × W × 4 premultiplied RGBA.
    pub fn render_classes(&self, classes: &ClassLayout) -> Result<Vec<f32>> {
        self.render_layout(classes.layout())
    }

    /// Renders any layout whose grids carry their depth offset as first extra dimension
    /// (layers, then the compute interleave pass; box filter).
    pub fn render_layout(&self, layout: &Layout) -> Result<Vec<f32>> {
        self.vol
            .ctx
            .scoped("volume render", || self.render_layout_unscoped(layout))
    }

    fn render_layout_unscoped(&self, layout: &Layout) -> Result<Vec<f32>> {
        if layout.size() != self.camera.size() {
            return Err(Error::InvalidArgument(format!(
                "layout size {:?} differs from the camera's {:?}",
                layout.size(),
                self.camera.size()
            )));
        }
        let ctx = self.vol.ctx;
        let mut il = GpuInterleaver::new(ctx, layout.size(), Filter::Box)?;
        let per = batch_len(ctx, layout.grids(), 256 << 20);
        for batch in layout.grids().chunks(per) {
            let gs: Vec<&Grid> = batch.iter().collect();
            let layers = self.render_layers(&gs)?;
            il.add_layers(&gs, &layers)?;
            ctx.wait()?;
        }
        il.finish()
    }
}

impl GridRenderer for VolumeRenderer<'_> {
    fn render_grid(&self, grid: &Grid, out: &mut [f32]) -> Result<()> {
        if out.len() != grid.len() * 4 {
            return Err(Error::InvalidArgument(format!(
                "grid {} needs {} values, got {}",
                grid.index,
                grid.len() * 4,
                out.len()
            )));
        }
        if grid.is_empty() {
            return Ok(());
        }
        let img = self.vol.ctx.scoped("volume render", || {
            let layers = self.render_layers(&[grid])?;
            layers.read_layer(self.vol.ctx, 0, grid.size)
        })?;
        out.copy_from_slice(&img);
        Ok(())
    }
}
