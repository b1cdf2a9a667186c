//! Triangle scenes on the GPU: each regular grid rendered into a layer of a texture array
//! with the grid's sub-pixel offset (scaled by the tile) in the projection and its time and
//! lens values passed to the scene, then interleaved by the compute pass.
//!
//! The scene side is the [`TriangleScene`] trait: screen-space triangles for an image size,
//! a time and a lens position, in draw order (the contract of the CPU rasterizer's scenes).
use crate::context::{uniform_array, GpuContext};
use crate::interleave::{
    batch_len, render_layout, render_one_grid, CameraPasses, GridLayers, LayerRenderer,
};
use gridweave::{Error, Filter, Grid, GridRenderer, Layout, Result};

/// The core's screen triangle: the contract between a scene and every backend.
pub use gridweave::raster::ScreenTriangle;

/// A scene that projects to screen triangles (the CPU rasterizer's contract).
pub trait TriangleScene: Sync {
    /// Screen-space triangles in draw order for an image `size` = (W, H), a shutter `time`
    /// in [0, 1) and a lens position in [0, 1)².
    fn screen_triangles(&self, size: [usize; 2], time: f64, lens: [f64; 2]) -> Vec<ScreenTriangle>;
    /// Colour where no triangle covers a sample.
    fn background(&self) -> [f32; 4] {
        [0.0, 0.0, 0.0, 1.0]
    }
    /// True for 3-D scenes (nearest triangle wins, the first on a tie); false for 2-D
    /// drawings in painter's order (the last triangle drawn wins).
    fn depth_test(&self) -> bool {
        true
    }
    /// True when the triangles do not depend on time and lens (one vertex buffer serves
    /// every grid).
    fn is_static(&self) -> bool {
        false
    }
}

/// A grid's time and lens position from its extra dimensions (dimension 2: time, 3 and 4:
/// lens u, v; the pattern's default roles). Missing dimensions: mid-shutter and the lens
/// centre, as the CPU rasterizer does.
pub fn grid_time_lens(grid: &Grid) -> (f64, [f64; 2]) {
    let e = |k: usize| grid.extra.get(k).copied().unwrap_or(0.5);
    (e(0), [e(1), e(2)])
}

/// The triangle shader: the shared grid projection, then flat colours.
pub(crate) const TRIANGLES_WGSL: &str = concat!(
    include_str!("shaders/grid_view.wgsl"),
    include_str!("shaders/triangles.wgsl")
);

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Vertex {
    p: [f32; 3],
    color: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct GridView {
    pub(crate) offset: [f32; 2],
    pub(crate) spacing: [f32; 2],
    pub(crate) size: [f32; 2],
    pub(crate) zrange: [f32; 2],
    pub(crate) zbias: [f32; 2],
    pub(crate) pad: [f32; 2],
}

/// The depth map (offset, scale, bias) of screen triangles: the identity for the contract's
/// depths in [0, 1), else an affine map into (0, 1). Fails on a non-finite vertex.
pub(crate) fn depth_map(tris: &[ScreenTriangle]) -> Result<[f32; 3]> {
    let (mut zmin, mut zmax) = (f32::INFINITY, f32::NEG_INFINITY);
    for t in tris {
        for v in &t.p {
            if !v.iter().all(|c| c.is_finite()) {
                return Err(Error::InvalidArgument(format!(
                    "the scene produced a non-finite vertex {v:?}"
                )));
            }
            zmin = zmin.min(v[2]);
            zmax = zmax.max(v[2]);
        }
    }
    // identity keeps depth ties the CPU's
    Ok(if zmin >= 0.0 && zmax < 1.0 || !zmin.is_finite() {
        [0.0, 1.0, 0.0]
    } else {
        let span = if zmax > zmin { zmax - zmin } else { 1.0 };
        [zmin, 0.999 / span, 0.0005]
    })
}

impl GridView {
    /// The view of grid `g` with the depth map `z` of [`depth_map`].
    pub(crate) fn of(g: &Grid, z: [f32; 3]) -> GridView {
        GridView {
            offset: [g.offset[0] as f32, g.offset[1] as f32],
            spacing: [g.spacing[0] as f32, g.spacing[1] as f32],
            size: [g.size[0].max(1) as f32, g.size[1].max(1) as f32],
            zrange: [z[0], z[1]],
            zbias: [z[2], 0.0],
            pad: [0.0; 2],
        }
    }
}

/// Appends triangles as vertices; returns their vertex range and their [`depth_map`].
fn push_triangles(
    verts: &mut Vec<Vertex>,
    tris: &[ScreenTriangle],
) -> Result<(std::ops::Range<u32>, [f32; 3])> {
    let zrange = depth_map(tris)?;
    let start = verts.len() as u32;
    for t in tris {
        for v in &t.p {
            verts.push(Vertex {
                p: *v,
                color: t.color,
            });
        }
    }
    Ok((start..verts.len() as u32, zrange))
}

/// Renders a [`TriangleScene`] grid by grid on the GPU.
pub struct TriangleRenderer<'a> {
    ctx: &'a GpuContext,
    scene: &'a dyn TriangleScene,
    size: [usize; 2],
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
}

pub(crate) fn depth_state(depth_test: bool) -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: wgpu::TextureFormat::Depth32Float,
        depth_write_enabled: Some(depth_test),
        depth_compare: Some(if depth_test {
            wgpu::CompareFunction::Less
        } else {
            wgpu::CompareFunction::Always
        }),
        stencil: Default::default(),
        bias: Default::default(),
    }
}

impl<'a> TriangleRenderer<'a> {
    /// A renderer of `scene` for images of `size` = (W, H).
    pub fn new(
        ctx: &'a GpuContext,
        scene: &'a dyn TriangleScene,
        size: [usize; 2],
    ) -> Result<Self> {
        let module = ctx.shader("triangles", TRIANGLES_WGSL);
        let layout = ctx
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("grid view"),
                entries: &[wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: wgpu::BufferSize::new(
                            std::mem::size_of::<GridView>() as u64
                        ),
                    },
                    count: None,
                }],
            });
        let pl = ctx
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("triangles"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
        let attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4];
        let pipeline = ctx
            .device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("triangles"),
                layout: Some(&pl),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<Vertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &attrs,
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(depth_state(scene.depth_test())),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: wgpu::TextureFormat::Rgba32Float,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            });
        Ok(TriangleRenderer {
            ctx,
            scene,
            size,
            pipeline,
            layout,
        })
    }

    /// Renders `grids` into the layers of one texture array (grid k into layer k).
    pub fn render_layers(&self, grids: &[&Grid]) -> Result<GridLayers> {
        use wgpu::util::DeviceExt;
        let ctx = self.ctx;
        let lsize = GridLayers::size_for(grids);
        let layers = GridLayers::new(ctx, lsize, grids.len() as u32)?;
        let mut views = Vec::with_capacity(grids.len());
        let mut verts: Vec<Vertex> = Vec::new();
        let mut ranges = Vec::with_capacity(grids.len());
        // a static scene's triangles are the same for every grid: one copy serves them all
        let shared = if self.scene.is_static() {
            Some(push_triangles(
                &mut verts,
                &self.scene.screen_triangles(self.size, 0.5, [0.5, 0.5]),
            )?)
        } else {
            None
        };
        for g in grids {
            let (range, zrange) = match &shared {
                Some(s) => s.clone(),
                None => {
                    let (time, lens) = grid_time_lens(g);
                    push_triangles(
                        &mut verts,
                        &self.scene.screen_triangles(self.size, time, lens),
                    )?
                }
            };
            ranges.push(range);
            views.push(GridView::of(g, zrange));
        }
        let vbytes = (verts.len() * std::mem::size_of::<Vertex>()) as u64;
        if vbytes > ctx.max_buffer() {
            return Err(Error::TooLarge(format!(
                "{} vertices ({vbytes} bytes) for {} grids exceed this adapter's buffer limit of {} bytes; \
                 use fewer triangles",
                verts.len(),
                grids.len(),
                ctx.max_buffer()
            )));
        }
        let vbuf = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("triangles"),
                contents: if verts.is_empty() {
                    &[0u8; 28]
                } else {
                    bytemuck::cast_slice(&verts)
                },
                usage: wgpu::BufferUsages::VERTEX,
            });
        let (bg, stride) = uniform_array(ctx, "grid views", &self.layout, &views);
        let passes = CameraPasses::new(ctx, lsize, self.scene.background());
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        for (k, g) in grids.iter().enumerate() {
            let mut pass = passes.begin(&mut enc, "grid", &layers, k);
            if g.is_empty() || ranges[k].is_empty() {
                continue;
            }
            pass.set_pipeline(&self.pipeline);
            pass.set_viewport(0.0, 0.0, g.size[0] as f32, g.size[1] as f32, 0.0, 1.0);
            pass.set_bind_group(0, &bg, &[(k as u64 * stride) as u32]);
            pass.set_vertex_buffer(0, vbuf.slice(..));
            pass.draw(ranges[k].clone(), 0..1);
        }
        ctx.queue.submit([enc.finish()]);
        Ok(layers)
    }

    /// Renders a whole tiled layout on the GPU: batches of grids into texture-array layers,
    /// interleaved by the compute pass without leaving the GPU. Returns the H × W × 4 image.
    pub fn render_layout(&self, layout: &Layout, filter: Filter) -> Result<Vec<f32>> {
        self.ctx
            .scoped("triangle render", || render_layout(self, layout, filter))
    }
}

impl LayerRenderer for TriangleRenderer<'_> {
    fn ctx(&self) -> &GpuContext {
        self.ctx
    }

    fn size(&self) -> [usize; 2] {
        self.size
    }

    fn batch(&self, grids: &[Grid]) -> usize {
        let per = batch_len(self.ctx, grids, 256 << 20);
        if self.scene.is_static() {
            per
        } else {
            // every grid has its own triangles: bound the vertex data held per batch
            per.min(gridweave::interleave::GRID_BATCH)
        }
    }

    fn render_layers(&self, grids: &[&Grid]) -> Result<GridLayers> {
        TriangleRenderer::render_layers(self, grids)
    }
}

impl GridRenderer for TriangleRenderer<'_> {
    fn render_grid(&self, grid: &Grid, out: &mut [f32]) -> Result<()> {
        self.ctx
            .scoped("triangle render", || render_one_grid(self, grid, out))
    }
}
