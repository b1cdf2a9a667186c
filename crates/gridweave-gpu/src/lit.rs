//! Lit scenes on the GPU: soft shadows from an area light (Brotman & Badler's one shadow map
//! per light sample), with the CPU grid renderer's light samples and shading. For a batch of
//! grids:
//!
//! 1. every grid's light sample point (the basis pattern's `light` dimensions, mapped by the
//!    core's [`LitGeometry::light_point`]) renders a hemicube shadow map: 5 faces (along the
//!    light's normal and four side faces) tiled over the layers of one depth texture array,
//!    depth stored as near / z;
//! 2. every grid is rasterized into a layer of a texture array, each sample shaded with the
//!    faces of its own light sample (the core's bias rule, [`BIAS_TEXELS`] and
//!    [`MAX_SLOPE`]);
//! 3. the same compute interleave pass as the unlit scenes adds the layers into the image.
//!
//! The hemicube (and its side, [`hemicube_res`]) is this backend's projection; the light
//! samples, the camera's triangles and rays, the near distance, the hemicube frame and the
//! bias rule are the core's.
use crate::context::{uniform_array, GpuContext};
use crate::interleave::{
    batch_len, render_layout, render_one_grid, CameraPasses, GridLayers, LayerRenderer,
};
use crate::shadow::{
    array_view, frame, hemicube, maps_entry, uniform_entry, v4, Face, ShadowPass, FACES,
};
use crate::triangles::{depth_map, depth_state, GridView};
use bytemuck::Zeroable;
use gridweave::lights::{LitGeometry, BIAS_TEXELS, MAX_SLOPE};
use gridweave::{Error, Filter, Grid, GridRenderer, Layout, Result};

/// The lit pass's per-grid uniform.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct LitGrid {
    pub(crate) view: GridView,
    pub(crate) light: [f32; 4],
    pub(crate) layer: [u32; 4],
}

/// The lit pass's scene uniform.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct LitParams {
    pub(crate) eye: [f32; 4],
    pub(crate) d0: [f32; 4],
    pub(crate) dx: [f32; 4],
    pub(crate) dy: [f32; 4],
    pub(crate) light_n: [f32; 4],
    pub(crate) radiance: [f32; 4],
    pub(crate) shadow: [f32; 4],
    pub(crate) tiles: [u32; 4],
    pub(crate) t1: [f32; 4],
    pub(crate) t2: [f32; 4],
}

/// A world triangle as the lit shader reads it.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct Tri {
    pub(crate) v0: [f32; 4],
    pub(crate) n: [f32; 4],
    pub(crate) color: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct CameraVertex {
    p: [f32; 3],
    id: u32,
}

/// Smallest and largest hemicube side of a light sample.
const HEMICUBE_RES: (usize, usize) = (256, 2048);

/// The hemicube side of the light samples of an image of `size`: its longer side, within
/// [256, 2048], the same for every method. (The CPU fits one frustum to the receivers with a
/// texel budget per shaded sample instead; a hemicube spends its texels on the whole
/// hemisphere, so it needs about this many to resolve the thin occluders as finely.)
pub fn hemicube_res(size: [usize; 2]) -> usize {
    size[0].max(size[1]).clamp(HEMICUBE_RES.0, HEMICUBE_RES.1)
}

/// The lit shader: the shared grid projection, then the shading.
pub(crate) const LIT_WGSL: &str = concat!(
    include_str!("shaders/grid_view.wgsl"),
    include_str!("shaders/hemicube.wgsl"),
    include_str!("shaders/lit.wgsl")
);

/// Renders the grids of a lit scene on the GPU (accumulation and interleaved layouts).
pub struct LitRenderer<'a> {
    ctx: &'a GpuContext,
    geo: LitGeometry,
    size: [usize; 2],
    background: [f32; 4],
    faces: [Face; FACES],
    shadows: ShadowPass,
    lit_pipeline: wgpu::RenderPipeline,
    grid_layout: wgpu::BindGroupLayout,
    scene_layout: wgpu::BindGroupLayout,
    camera: wgpu::Buffer,
    camera_vertices: u32,
    zmap: [f32; 3],
    params: wgpu::Buffer,
    tris: wgpu::Buffer,
}

impl<'a> LitRenderer<'a> {
    /// A renderer of the lit `scene` for images of `size` = (W, H).
    pub fn new(
        ctx: &'a GpuContext,
        scene: &gridweave::raster::Scene,
        size: [usize; 2],
    ) -> Result<Self> {
        use wgpu::util::DeviceExt;
        let geo = LitGeometry::new(scene, size)?;
        let res = hemicube_res(size);
        let shadows = ShadowPass::new(ctx, &geo.triangles, res)?;
        let res = res as u32;
        let dev = &ctx.device;
        // the lit pass: camera grids shaded with their light sample's maps
        let lit_module = ctx.shader("lit", LIT_WGSL);
        let grid_layout = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lit grid"),
            entries: &[uniform_entry(
                0,
                wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                true,
                std::mem::size_of::<LitGrid>(),
            )],
        });
        let scene_layout = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lit scene"),
            entries: &[
                uniform_entry(
                    0,
                    wgpu::ShaderStages::FRAGMENT,
                    false,
                    std::mem::size_of::<LitParams>(),
                ),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: true },
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                maps_entry(2, wgpu::ShaderStages::FRAGMENT),
            ],
        });
        let lpl = dev.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lit"),
            bind_group_layouts: &[Some(&grid_layout), Some(&scene_layout)],
            immediate_size: 0,
        });
        let cam_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Uint32];
        let lit_pipeline = dev.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("lit"),
            layout: Some(&lpl),
            vertex: wgpu::VertexState {
                module: &lit_module,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<CameraVertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &cam_attrs,
                })],
            },
            primitive: wgpu::PrimitiveState {
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(depth_state(true)),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &lit_module,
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
        // the camera's screen triangles, each with its world triangle
        let zmap = depth_map(&geo.screen)?;
        let camera: Vec<CameraVertex> = geo
            .screen
            .iter()
            .zip(&geo.source)
            .flat_map(|(t, &id)| t.p.map(|p| CameraVertex { p, id }))
            .collect();
        let bytes = (camera.len() * 16) as u64;
        if bytes > ctx.max_buffer() {
            return Err(Error::TooLarge(format!(
                "the scene's {bytes} bytes of vertices exceed this adapter's buffer limit of {} bytes",
                ctx.max_buffer()
            )));
        }
        let vertex_buffer = |label: &str, contents: &[u8]| {
            dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: if contents.is_empty() {
                    &[0u8; 16]
                } else {
                    contents
                },
                usage: wgpu::BufferUsages::VERTEX,
            })
        };
        let camera_buf = vertex_buffer("camera triangles", bytemuck::cast_slice(&camera));
        let tris: Vec<Tri> = geo
            .triangles
            .iter()
            .map(|t| Tri {
                v0: v4(t.v[0], if t.shaded { 1.0 } else { 0.0 }),
                n: v4(t.n, 0.0),
                color: t.color,
            })
            .collect();
        let empty = Tri::zeroed();
        let tris_buf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("lit triangles"),
            contents: if tris.is_empty() {
                bytemuck::bytes_of(&empty)
            } else {
                bytemuck::cast_slice(&tris)
            },
            usage: wgpu::BufferUsages::STORAGE,
        });
        let faces = hemicube(geo.light.normal());
        let (t1, t2) = frame(geo.light.normal());
        let c = &geo.camera;
        let l = &geo.light;
        let params = LitParams {
            eye: v4(c.eye, 0.0),
            d0: v4(c.d0, 0.0),
            dx: v4(c.dx, 0.0),
            dy: v4(c.dy, 0.0),
            light_n: v4(l.normal(), (l.area() / std::f64::consts::PI) as f32),
            radiance: v4(l.radiance, 0.0),
            shadow: [
                BIAS_TEXELS as f32,
                MAX_SLOPE as f32,
                geo.near as f32,
                res as f32,
            ],
            tiles: [shadows.tiles(), 0, 0, 0],
            t1: v4(t1, 0.0),
            t2: v4(t2, 0.0),
        };
        let params_buf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("lit params"),
            contents: bytemuck::bytes_of(&params),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        Ok(LitRenderer {
            ctx,
            background: scene.background,
            size,
            faces,
            shadows,
            lit_pipeline,
            grid_layout,
            scene_layout,
            camera: camera_buf,
            camera_vertices: camera.len() as u32,
            zmap,
            params: params_buf,
            tris: tris_buf,
            geo,
        })
    }

    /// The shadow-map side in texels.
    pub fn shadow_res(&self) -> usize {
        hemicube_res(self.size)
    }

    /// Renders `grids`' shadow maps and then the grids themselves into the layers of one
    /// texture array (grid k into layer k).
    pub fn render_layers(&self, grids: &[&Grid]) -> Result<GridLayers> {
        let ctx = self.ctx;
        let dev = &ctx.device;
        let n = grids.len();
        let points: Vec<[f64; 3]> = grids
            .iter()
            .map(|g| self.geo.light_point(&g.extra))
            .collect();
        let mut enc = dev.create_command_encoder(&Default::default());
        let skip: Vec<bool> = grids.iter().map(|g| g.is_empty()).collect();
        let maps = self.shadows.encode(
            ctx,
            &mut enc,
            &points,
            &vec![self.faces; n],
            self.geo.near,
            &skip,
        );
        // the camera grids
        let lsize = GridLayers::size_for(grids);
        let layers = GridLayers::new(ctx, lsize, n as u32)?;
        let lit_grids: Vec<LitGrid> = grids
            .iter()
            .zip(&points)
            .enumerate()
            .map(|(k, (g, &y))| LitGrid {
                view: GridView::of(g, self.zmap),
                light: v4(y, 0.0),
                layer: [(k * FACES) as u32, 0, 0, 0],
            })
            .collect();
        let (grid_bg, grid_stride) = uniform_array(ctx, "lit grids", &self.grid_layout, &lit_grids);
        let maps_view = array_view(&maps);
        let scene_bg = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lit scene"),
            layout: &self.scene_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.params.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: self.tris.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&maps_view),
                },
            ],
        });
        let passes = CameraPasses::new(ctx, lsize, self.background);
        for (k, g) in grids.iter().enumerate() {
            let mut pass = passes.begin(&mut enc, "lit grid", &layers, k);
            if g.is_empty() || self.camera_vertices == 0 {
                continue;
            }
            pass.set_pipeline(&self.lit_pipeline);
            pass.set_viewport(0.0, 0.0, g.size[0] as f32, g.size[1] as f32, 0.0, 1.0);
            pass.set_bind_group(0, &grid_bg, &[(k as u64 * grid_stride) as u32]);
            pass.set_bind_group(1, &scene_bg, &[]);
            pass.set_vertex_buffer(0, self.camera.slice(..));
            pass.draw(0..self.camera_vertices, 0..1);
        }
        ctx.queue.submit([enc.finish()]);
        Ok(layers)
    }

    /// Renders a whole tiled layout: batches of grids (shadow maps, then the grids) into
    /// texture-array layers, interleaved by the compute pass. Returns the H × W × 4 image.
    pub fn render_layout(&self, layout: &Layout, filter: Filter) -> Result<Vec<f32>> {
        self.ctx
            .scoped("lit render", || render_layout(self, layout, filter))
    }
}

impl GridRenderer for LitRenderer<'_> {
    fn render_grid(&self, grid: &Grid, out: &mut [f32]) -> Result<()> {
        self.ctx
            .scoped("lit render", || render_one_grid(self, grid, out))
    }
}

impl LayerRenderer for LitRenderer<'_> {
    fn ctx(&self) -> &GpuContext {
        self.ctx
    }

    fn size(&self) -> [usize; 2] {
        self.size
    }

    /// Bounded by the grid layers' and the shadow maps' memory and by the adapter's layer
    /// limit.
    fn batch(&self, grids: &[Grid]) -> usize {
        batch_len(self.ctx, grids, 256 << 20).min(self.shadows.batch(self.ctx))
    }

    fn render_layers(&self, grids: &[&Grid]) -> Result<GridLayers> {
        LitRenderer::render_layers(self, grids)
    }
}
