//! The interleaving compute pass: grid images held as texture-array layers are added into the
//! full-resolution image on the GPU with the CPU [`Interleaver`](gridweave::Interleaver)'s
//! filter, order and arithmetic.
//!
//! Which low-resolution samples reach which pixel, and each sample's 1-D filter factors, are
//! decided on the CPU in f64 by the core interleaver's support rules ([`support_columns`],
//! [`support_rows`], [`first_row`]) and weights ([`Filter::factor`]); the
//! shader only adds, in grid order then row then column, exactly as the CPU does. With the box
//! filter the sums are plain f32 additions and the final division by the count is corrected to
//! round-to-nearest, so the result equals the CPU interleaver's **bit for bit**. With a tent or
//! Gaussian filter the GPU may fuse `w · c + s` into one fma where the CPU rounds twice; the
//! results then differ by a few ulp (tested to 1e-5 relative, see the tests).
use crate::context::GpuContext;
use gridweave::interleave::{first_row, support_columns, support_rows};
use gridweave::{Error, Filter, Grid, Layout, Result};

/// An axis table: `extent + 1` prefix offsets, then (index, factor bits) pairs.
pub(crate) fn axis_table(
    offset: f64,
    spacing: f64,
    count: usize,
    extent: usize,
    filter: Filter,
    x_axis: bool,
) -> Vec<u32> {
    let mut per: Vec<Vec<(u32, f32)>> = vec![Vec::new(); extent];
    let pos = |k: usize| offset + k as f64 * spacing;
    match filter {
        Filter::Box => {
            for k in 0..count {
                let v = pos(k);
                let i = v.floor() as usize;
                if i < extent {
                    per[i].push((k as u32, 1.0));
                }
            }
        }
        _ => {
            let r = filter.radius();
            if x_axis {
                for k in 0..count {
                    let x = pos(k);
                    for i in support_columns(x, r, extent) {
                        let f = filter.factor((x - (i as f64 + 0.5)) as f32);
                        if f > 0.0 {
                            per[i].push((k as u32, f));
                        }
                    }
                }
            } else {
                for (j, row) in per.iter_mut().enumerate() {
                    let cy = j as f64 + 0.5;
                    let (lo, hi) = support_rows(j, r);
                    for b in first_row(lo, offset, spacing)..count {
                        let y = pos(b);
                        if y >= hi {
                            break;
                        }
                        if y < lo {
                            continue;
                        }
                        let f = filter.factor((y - cy) as f32);
                        if f > 0.0 {
                            row.push((b as u32, f));
                        }
                    }
                }
            }
        }
    }
    let total: usize = per.iter().map(Vec::len).sum();
    let mut out = Vec::with_capacity(extent + 1 + 2 * total);
    let mut acc = 0u32;
    out.push(0);
    for v in &per {
        acc += v.len() as u32;
        out.push(acc);
    }
    for v in &per {
        for &(k, f) in v {
            out.push(k);
            out.push(f.to_bits());
        }
    }
    out
}

/// Uniform parameters of the interleave shader.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct Params {
    pub(crate) width: u32,
    pub(crate) height: u32,
    pub(crate) layers: u32,
    pub(crate) weighted: u32,
    pub(crate) words: u32,
    pub(crate) xbits: u32,
    pub(crate) ybits: u32,
    pub(crate) pad: u32,
}

/// Grid images on the GPU: a 2-D texture array with one grid per layer.
pub struct GridLayers {
    pub(crate) texture: wgpu::Texture,
    pub(crate) view: wgpu::TextureView,
    /// Layer size (the largest grid of the batch).
    pub(crate) size: [u32; 2],
    pub(crate) layers: u32,
    pub(crate) format: wgpu::TextureFormat,
}

/// The camera passes of a batch of grids: one depth buffer the size of the layers (cleared
/// for every grid) and every layer cleared to the background first.
pub(crate) struct CameraPasses {
    depth: wgpu::TextureView,
    clear: wgpu::Color,
}

impl CameraPasses {
    pub(crate) fn new(ctx: &GpuContext, lsize: [u32; 2], background: [f32; 4]) -> Self {
        let depth = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("camera depth"),
            size: wgpu::Extent3d {
                width: lsize[0],
                height: lsize[1],
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Depth32Float,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let b = background.map(f64::from);
        CameraPasses {
            depth: depth.create_view(&Default::default()),
            clear: wgpu::Color {
                r: b[0],
                g: b[1],
                b: b[2],
                a: b[3],
            },
        }
    }

    /// A render pass into layer `k` of `layers`, its colour and depth cleared.
    pub(crate) fn begin<'e>(
        &self,
        enc: &'e mut wgpu::CommandEncoder,
        label: &str,
        layers: &GridLayers,
        k: usize,
    ) -> wgpu::RenderPass<'e> {
        let view = layers.layer_view(k);
        enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(label),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(self.clear),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        })
    }
}

impl GridLayers {
    /// A 2-D view of layer `k`, to render one grid into.
    pub(crate) fn layer_view(&self, k: usize) -> wgpu::TextureView {
        self.texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2),
            base_array_layer: k as u32,
            array_layer_count: Some(1),
            ..Default::default()
        })
    }
}

/// An IEEE half-precision value as f32.
fn f16_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let e = ((h >> 10) & 0x1f) as i32;
    let m = (h & 0x3ff) as f32;
    sign * match e {
        0 => m * 2f32.powi(-24),
        31 => {
            if m == 0.0 {
                f32::INFINITY
            } else {
                f32::NAN
            }
        }
        _ => (1.0 + m / 1024.0) * 2f32.powi(e - 15),
    }
}

impl GridLayers {
    /// A texture array of `layers` RGBA f32 layers of `size`; also a render target.
    pub(crate) fn new(ctx: &GpuContext, size: [u32; 2], layers: u32) -> Result<Self> {
        Self::with_format(ctx, size, layers, wgpu::TextureFormat::Rgba32Float, false)
    }

    /// As [`GridLayers::new`] in `format` (RGBA f32 or 8-bit unorm), optionally also a storage
    /// texture (written by compute shaders).
    pub(crate) fn with_format(
        ctx: &GpuContext,
        size: [u32; 2],
        layers: u32,
        format: wgpu::TextureFormat,
        storage: bool,
    ) -> Result<Self> {
        let max = ctx.max_texture_2d();
        if size[0] > max || size[1] > max || layers > ctx.max_layers() {
            return Err(Error::TooLarge(format!(
                "grid images of {} × {} × {layers} layers exceed this adapter's texture limits ({max} per side, {} layers)",
                size[0],
                size[1],
                ctx.max_layers()
            )));
        }
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("grid layers"),
            size: wgpu::Extent3d {
                width: size[0].max(1),
                height: size[1].max(1),
                depth_or_array_layers: layers.max(1),
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_DST
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::RENDER_ATTACHMENT
                | if storage {
                    wgpu::TextureUsages::STORAGE_BINDING
                } else {
                    wgpu::TextureUsages::empty()
                },
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        Ok(GridLayers {
            texture,
            view,
            size,
            layers,
            format,
        })
    }

    /// The layer size and count that holds `grids`.
    pub(crate) fn size_for(grids: &[&Grid]) -> [u32; 2] {
        let w = grids.iter().map(|g| g.size[0]).max().unwrap_or(1).max(1);
        let h = grids.iter().map(|g| g.size[1]).max().unwrap_or(1).max(1);
        [w as u32, h as u32]
    }

    /// Uploads CPU grid images, one per layer.
    pub(crate) fn upload(&self, ctx: &GpuContext, grids: &[(&Grid, &[f32])]) {
        for (layer, (g, img)) in grids.iter().enumerate() {
            if g.is_empty() {
                continue;
            }
            ctx.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &self.texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d {
                        x: 0,
                        y: 0,
                        z: layer as u32,
                    },
                    aspect: wgpu::TextureAspect::All,
                },
                bytemuck::cast_slice(img),
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(g.size[0] as u32 * 16),
                    rows_per_image: Some(g.size[1] as u32),
                },
                wgpu::Extent3d {
                    width: g.size[0] as u32,
                    height: g.size[1] as u32,
                    depth_or_array_layers: 1,
                },
            );
        }
    }

    /// Copies layer `layer`'s top-left `size` pixels back (RGBA rows).
    pub(crate) fn read_layer(
        &self,
        ctx: &GpuContext,
        layer: u32,
        size: [usize; 2],
    ) -> Result<Vec<f32>> {
        let [w, h] = size;
        if w == 0 || h == 0 {
            return Ok(Vec::new());
        }
        let bpp = match self.format {
            wgpu::TextureFormat::Rgba32Float => 16,
            wgpu::TextureFormat::Rgba16Float => 8,
            _ => 4,
        };
        let row = (w * bpp) as u32;
        let padded =
            row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("layer read-back"),
            size: padded as u64 * h as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.texture,
                mip_level: 0,
                origin: wgpu::Origin3d {
                    x: 0,
                    y: 0,
                    z: layer,
                },
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buf,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(h as u32),
                },
            },
            wgpu::Extent3d {
                width: w as u32,
                height: h as u32,
                depth_or_array_layers: 1,
            },
        );
        ctx.queue.submit([enc.finish()]);
        let raw = ctx.read_f32(&buf, padded as u64 * h as u64)?;
        let bytes: &[u8] = bytemuck::cast_slice(&raw);
        let mut out = Vec::with_capacity(w * h * 4);
        for r in 0..h {
            let line = &bytes[r * padded as usize..r * padded as usize + w * bpp];
            match bpp {
                16 => out.extend(
                    line.chunks_exact(4)
                        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])),
                ),
                8 => out.extend(
                    line.chunks_exact(2)
                        .map(|c| f16_to_f32(u16::from_le_bytes([c[0], c[1]]))),
                ),
                _ => out.extend(line.iter().map(|&v| v as f32 / 255.0)),
            }
        }
        Ok(out)
    }
}

/// Number of grids per batch: bounded by the adapter's layer limit and by `budget` bytes of
/// layer memory.
pub(crate) fn batch_len(ctx: &GpuContext, grids: &[Grid], budget: u64) -> usize {
    let w = grids.iter().map(|g| g.size[0]).max().unwrap_or(1).max(1) as u64;
    let h = grids.iter().map(|g| g.size[1]).max().unwrap_or(1).max(1) as u64;
    let per = w * h * 16;
    ((budget / per).max(1) as usize)
        .min(ctx.max_layers() as usize)
        .min(grids.len().max(1))
}

/// Accumulates grid layers into the full-resolution image on the GPU.
pub struct GpuInterleaver<'c> {
    ctx: &'c GpuContext,
    size: [usize; 2],
    filter: Filter,
    sums: wgpu::Buffer,
    weights: wgpu::Buffer,
    layout: wgpu::BindGroupLayout,
    accumulate: wgpu::ComputePipeline,
    finish: wgpu::ComputePipeline,
}

impl<'c> GpuInterleaver<'c> {
    /// An empty accumulation image of `size` = (W, H) with `filter`.
    pub fn new(ctx: &'c GpuContext, size: [usize; 2], filter: Filter) -> Result<Self> {
        // the CPU interleaver's checks (filter, size)
        filter.validate()?;
        let [w, h] = size;
        if w == 0 || h == 0 || w.saturating_mul(h) > gridweave::layout::MAX_PIXELS {
            return Err(Error::TooLarge(format!(
                "image size {w} × {h} must be between 1 × 1 and {} pixels",
                gridweave::layout::MAX_PIXELS
            )));
        }
        let bytes = (w * h * 16) as u64;
        if bytes > ctx.max_binding() {
            return Err(Error::TooLarge(format!(
                "a {w} × {h} image needs {bytes} bytes of GPU storage, more than this adapter's binding limit of {}",
                ctx.max_binding()
            )));
        }
        let storage = |label: &str, size: u64| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let sums = storage("sums", bytes);
        let weights = storage("weights", (w * h * 4) as u64);
        let module = ctx.shader("interleave", include_str!("shaders/interleave.wgsl"));
        let entry = |binding: u32, ty: wgpu::BindingType| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty,
            count: None,
        };
        let buffer = |read_only: bool| wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        };
        let layout = ctx
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("interleave"),
                entries: &[
                    entry(
                        0,
                        wgpu::BindingType::Buffer {
                            ty: wgpu::BufferBindingType::Uniform,
                            has_dynamic_offset: false,
                            min_binding_size: None,
                        },
                    ),
                    entry(
                        1,
                        wgpu::BindingType::Texture {
                            sample_type: wgpu::TextureSampleType::Float { filterable: false },
                            view_dimension: wgpu::TextureViewDimension::D2Array,
                            multisampled: false,
                        },
                    ),
                    entry(2, buffer(true)),
                    entry(3, buffer(false)),
                    entry(4, buffer(false)),
                ],
            });
        let pl = ctx
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("interleave"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
        let pipeline = |entry: &str| {
            ctx.device
                .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(entry),
                    layout: Some(&pl),
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    cache: None,
                })
        };
        let accumulate = pipeline("accumulate");
        let finish = pipeline("finish");
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        enc.clear_buffer(&sums, 0, None);
        enc.clear_buffer(&weights, 0, None);
        ctx.queue.submit([enc.finish()]);
        Ok(GpuInterleaver {
            ctx,
            size,
            filter,
            sums,
            weights,
            layout,
            accumulate,
            finish,
        })
    }

    fn params(&self, layers: u32, bits: [u32; 3]) -> wgpu::Buffer {
        use wgpu::util::DeviceExt;
        let p = Params {
            width: self.size[0] as u32,
            height: self.size[1] as u32,
            layers,
            weighted: u32::from(self.filter != Filter::Box),
            words: bits[0],
            xbits: bits[1],
            ybits: bits[2],
            pad: 0,
        };
        self.ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("interleave params"),
                contents: bytemuck::bytes_of(&p),
                usage: wgpu::BufferUsages::UNIFORM,
            })
    }

    fn bind(
        &self,
        params: &wgpu::Buffer,
        layers: &wgpu::TextureView,
        tab: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        self.ctx
            .device
            .create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("interleave"),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: params.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(layers),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: tab.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: self.sums.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: self.weights.as_entire_binding(),
                    },
                ],
            })
    }

    fn groups(&self) -> (u32, u32) {
        (
            (self.size[0] as u32).div_ceil(8),
            (self.size[1] as u32).div_ceil(8),
        )
    }

    /// Adds the grids held in `layers` (grid k in layer k), in order.
    pub fn add_layers(&mut self, grids: &[&Grid], layers: &GridLayers) -> Result<()> {
        if grids.len() > layers.layers as usize {
            return Err(Error::InvalidArgument(format!(
                "{} grids but only {} texture layers",
                grids.len(),
                layers.layers
            )));
        }
        for g in grids {
            if g.size[0] > layers.size[0] as usize || g.size[1] > layers.size[1] as usize {
                return Err(Error::InvalidArgument(format!(
                    "grid {} ({} × {}) does not fit the layers ({} × {})",
                    g.index, g.size[0], g.size[1], layers.size[0], layers.size[1]
                )));
            }
        }
        if grids.is_empty() {
            return Ok(());
        }
        use wgpu::util::DeviceExt;
        let [w, h] = self.size;
        let n = grids.len();
        let mut tab: Vec<u32> = vec![0; 2 * n];
        for (k, g) in grids.iter().enumerate() {
            tab[2 * k] = tab.len() as u32;
            tab.extend(axis_table(
                g.offset[0],
                g.spacing[0],
                g.size[0],
                w,
                self.filter,
                true,
            ));
            tab[2 * k + 1] = tab.len() as u32;
            tab.extend(axis_table(
                g.offset[1],
                g.spacing[1],
                g.size[1],
                h,
                self.filter,
                false,
            ));
        }
        // per column and per row: which layers have entries there (bit g of `words` u32)
        let words = n.div_ceil(32);
        let (xbits, ybits) = (tab.len(), tab.len() + w * words);
        tab.resize(ybits + h * words, 0);
        for k in 0..n {
            let (xb, yb) = (tab[2 * k] as usize, tab[2 * k + 1] as usize);
            for i in 0..w {
                if tab[xb + i + 1] > tab[xb + i] {
                    tab[xbits + i * words + k / 32] |= 1 << (k % 32);
                }
            }
            for j in 0..h {
                if tab[yb + j + 1] > tab[yb + j] {
                    tab[ybits + j * words + k / 32] |= 1 << (k % 32);
                }
            }
        }
        if (tab.len() * 4) as u64 > self.ctx.max_binding() {
            return Err(Error::TooLarge(
                "the interleave tables of this batch exceed the GPU binding limit".into(),
            ));
        }
        let tab = self
            .ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("interleave tables"),
                contents: bytemuck::cast_slice(&tab),
                usage: wgpu::BufferUsages::STORAGE,
            });
        let params = self.params(n as u32, [words as u32, xbits as u32, ybits as u32]);
        let bg = self.bind(&params, &layers.view, &tab);
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("interleave"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.accumulate);
            pass.set_bind_group(0, &bg, &[]);
            let (gx, gy) = self.groups();
            pass.dispatch_workgroups(gx, gy, 1);
        }
        self.ctx.queue.submit([enc.finish()]);
        Ok(())
    }

    /// Uploads CPU grid images and adds them, in order (batched by the adapter's limits).
    pub fn add_grids(&mut self, grids: &[(&Grid, &[f32])]) -> Result<()> {
        for (g, img) in grids {
            if img.len() != g.len() * 4 {
                return Err(Error::InvalidArgument(format!(
                    "grid {} image has {} values, expected {} × {} × 4",
                    g.index,
                    img.len(),
                    g.size[0],
                    g.size[1]
                )));
            }
        }
        let owned: Vec<Grid> = grids.iter().map(|(g, _)| (*g).clone()).collect();
        let per = batch_len(self.ctx, &owned, 256 << 20);
        for chunk in grids.chunks(per) {
            let gs: Vec<&Grid> = chunk.iter().map(|(g, _)| *g).collect();
            let layers = GridLayers::new(self.ctx, GridLayers::size_for(&gs), gs.len() as u32)?;
            layers.upload(self.ctx, chunk);
            self.add_layers(&gs, &layers)?;
            self.ctx.wait()?;
        }
        Ok(())
    }

    /// Accumulated weight of each pixel (for the box filter, its sample count).
    pub fn weights(&self) -> Result<Vec<f32>> {
        let [w, h] = self.size;
        self.copy_out(&self.weights, (w * h * 4) as u64)
    }

    fn copy_out(&self, src: &wgpu::Buffer, len: u64) -> Result<Vec<f32>> {
        let staging = self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("read-back"),
            size: len,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(src, 0, &staging, 0, len);
        self.ctx.queue.submit([enc.finish()]);
        self.ctx.read_f32(&staging, len)
    }

    /// The filtered image, H × W × 4; pixels that received no sample are 0.
    pub fn finish(self) -> Result<Vec<f32>> {
        let params = self.params(0, [0; 3]);
        // the finish entry point binds the same layout; any texture array will do
        let dummy = GridLayers::new(self.ctx, [1, 1], 1)?;
        let tab = self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("empty table"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let bg = self.bind(&params, &dummy.view, &tab);
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("finish"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.finish);
            pass.set_bind_group(0, &bg, &[]);
            let (gx, gy) = self.groups();
            pass.dispatch_workgroups(gx, gy, 1);
        }
        self.ctx.queue.submit([enc.finish()]);
        let [w, h] = self.size;
        self.copy_out(&self.sums, (w * h * 16) as u64)
    }
}

/// Interleaves CPU grid images on the GPU: the GPU counterpart of adding them to a CPU
/// [`Interleaver`](gridweave::Interleaver) and finishing it.
pub fn interleave(
    ctx: &GpuContext,
    size: [usize; 2],
    filter: Filter,
    grids: &[(&Grid, &[f32])],
) -> Result<Vec<f32>> {
    ctx.scoped("interleave", || {
        let mut il = GpuInterleaver::new(ctx, size, filter)?;
        il.add_grids(grids)?;
        il.finish()
    })
}

/// A renderer that draws batches of a layout's grids into texture-array layers (grid k of a
/// batch into layer k): the triangle and the lit renderers. Both render a layout and a single
/// grid the same way, by [`render_layout`] and [`render_one_grid`].
pub(crate) trait LayerRenderer {
    /// The device the layers live on.
    fn ctx(&self) -> &GpuContext;
    /// The image size the renderer was made for.
    fn size(&self) -> [usize; 2];
    /// Grids per batch (bounded by the layers' memory and the adapter's layer limit).
    fn batch(&self, grids: &[Grid]) -> usize;
    /// Renders `grids` into the layers of one texture array.
    fn render_layers(&self, grids: &[&Grid]) -> Result<GridLayers>;
}

/// Renders a whole tiled layout: batches of grids into layers, interleaved by the compute pass
/// without leaving the GPU. Returns the H × W × 4 image.
pub(crate) fn render_layout<R: LayerRenderer>(
    r: &R,
    layout: &Layout,
    filter: Filter,
) -> Result<Vec<f32>> {
    if layout.is_per_pixel() {
        return Err(Error::InvalidArgument(
            "the independent method has no regular grids to rasterize; use the CPU backend".into(),
        ));
    }
    if layout.size() != r.size() {
        return Err(Error::InvalidArgument(format!(
            "layout size {:?} differs from the renderer's {:?}",
            layout.size(),
            r.size()
        )));
    }
    let mut il = GpuInterleaver::new(r.ctx(), layout.size(), filter)?;
    for batch in layout.grids().chunks(r.batch(layout.grids())) {
        let gs: Vec<&Grid> = batch.iter().collect();
        let layers = r.render_layers(&gs)?;
        il.add_layers(&gs, &layers)?;
        r.ctx().wait()?;
    }
    il.finish()
}

/// Renders one grid into `out` (`grid.len()` RGBA values), read back from its layer.
pub(crate) fn render_one_grid<R: LayerRenderer>(r: &R, grid: &Grid, out: &mut [f32]) -> Result<()> {
    if out.len() != grid.len() * 4 {
        return Err(Error::InvalidArgument(format!(
            "output has {} values, grid {} needs {}",
            out.len(),
            grid.index,
            grid.len() * 4
        )));
    }
    if grid.is_empty() {
        return Ok(());
    }
    let layers = r.render_layers(&[grid])?;
    out.copy_from_slice(&layers.read_layer(r.ctx(), 0, grid.size)?);
    Ok(())
}
