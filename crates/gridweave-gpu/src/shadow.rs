//! Hemicube shadow maps on the GPU, shared by the soft shadows (one map per light sample) and
//! instant radiosity (one map per virtual point light): the face along the light's normal and
//! the upper halves of four side faces. The faces of a batch of lights are tiles of the layers
//! of one `Depth32Float` texture array: face F (light F / 5) is tile F mod t² of layer F / t²,
//! t × t tiles a layer, so one render pass draws a whole layer of faces instead of one pass per
//! face (passes have a fixed cost on a GPU; on lavapipe it was not measurable). The
//! lookup (`shaders/hemicube.wgsl`) follows the CPU `ShadowMap`'s rule: the face with the
//! largest depth, its texel, and the core's slope-scaled bias.
use crate::context::{uniform_array, GpuContext};
use gridweave::lights::WorldTriangle;
use gridweave::vec3::cross;
use gridweave::Result;

/// Depth layers of one light sample's hemicube.
pub const FACES: usize = 5;
/// Bytes of shadow-map layers held by one batch of grids.
pub(crate) const MAP_BUDGET: u64 = 192 << 20;

/// One face of one light sample's hemicube (the shadow pass's uniform).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct ShadowFace {
    pub(crate) origin: [f32; 4],
    pub(crate) r: [f32; 4],
    pub(crate) d: [f32; 4],
    pub(crate) f: [f32; 4],
}

/// Axes of one hemicube face.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct Face {
    pub(crate) r: [f32; 4],
    pub(crate) d: [f32; 4],
    pub(crate) f: [f32; 4],
}

pub(crate) fn v4(v: [f64; 3], w: f32) -> [f32; 4] {
    [v[0] as f32, v[1] as f32, v[2] as f32, w]
}

/// The hemicube around unit `n`: the face along n (right t1, down t2), then the faces along
/// ±t1 and ±t2 with down = −n, so their upper rows look into the hemisphere.
pub(crate) fn hemicube(n: [f64; 3]) -> [Face; FACES] {
    let (t1, t2) = frame(n);
    let neg = |v: [f64; 3]| v.map(|c| -c);
    let mut faces = [Face {
        r: v4(t1, 0.0),
        d: v4(t2, 0.0),
        f: v4(n, 0.0),
    }; FACES];
    for (k, f) in [t1, neg(t1), t2, neg(t2)].into_iter().enumerate() {
        let d = neg(n);
        faces[k + 1] = Face {
            r: v4(cross(d, f), 0.0),
            d: v4(d, 0.0),
            f: v4(f, 0.0),
        };
    }
    faces
}

/// The hemicube's tangents (t1, t2 = n × t1) around unit `n`: the CPU hemicube's frame
/// ([`tangents`](gridweave::lights::tangents)), so both orient their faces alike. The lookup
/// (`hemicube.wgsl`) derives every face's axes from n, t1 and t2.
pub(crate) fn frame(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    gridweave::lights::tangents(n)
}

/// Rows of a side face: its upper half, where the hemisphere is (the shader's `side_rows`,
/// the CPU hemicube's).
pub(crate) fn side_rows(res: u32) -> u32 {
    res.div_ceil(2)
}

pub(crate) fn uniform_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    dynamic: bool,
    size: usize,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: dynamic,
            min_binding_size: wgpu::BufferSize::new(size as u64),
        },
        count: None,
    }
}

/// The depth-only pipeline that renders the faces of hemicube shadow maps.
pub(crate) struct ShadowPass {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    world: wgpu::Buffer,
    vertices: u32,
    res: u32,
    /// Tiles per layer side.
    tiles: u32,
}

/// Largest layer side of the tiled faces.
const MAX_LAYER_SIDE: u32 = 2048;

impl ShadowPass {
    /// The pass over the world triangles `tris`, faces of `res` × `res` texels.
    pub(crate) fn new(ctx: &GpuContext, tris: &[WorldTriangle], res: usize) -> Result<Self> {
        use wgpu::util::DeviceExt;
        let res = res as u32;
        if res > ctx.max_texture_2d() {
            return Err(gridweave::Error::TooLarge(format!(
                "shadow maps of {res} × {res} texels exceed this adapter's texture limit of {}",
                ctx.max_texture_2d()
            )));
        }
        let dev = &ctx.device;
        let module = ctx.shader("shadow", include_str!("shaders/shadow.wgsl"));
        let layout = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow face"),
            entries: &[uniform_entry(
                0,
                wgpu::ShaderStages::VERTEX,
                true,
                std::mem::size_of::<ShadowFace>(),
            )],
        });
        let pl = dev.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let attrs = wgpu::vertex_attr_array![0 => Float32x3];
        // nearest = largest near / z
        let pipeline = dev.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow"),
            layout: Some(&pl),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: 12,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &attrs,
                })],
            },
            primitive: wgpu::PrimitiveState {
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: wgpu::TextureFormat::Depth32Float,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Greater),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        });
        let world: Vec<[f32; 3]> = tris
            .iter()
            .flat_map(|t| t.v.map(|p| [p[0] as f32, p[1] as f32, p[2] as f32]))
            .collect();
        let bytes = (world.len() * 12) as u64;
        if bytes > ctx.max_buffer() {
            return Err(gridweave::Error::TooLarge(format!(
                "the scene's {bytes} bytes of vertices exceed this adapter's buffer limit of {} bytes",
                ctx.max_buffer()
            )));
        }
        let buf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("world triangles"),
            contents: if world.is_empty() {
                &[0u8; 12]
            } else {
                bytemuck::cast_slice(&world)
            },
            usage: wgpu::BufferUsages::VERTEX,
        });
        Ok(ShadowPass {
            pipeline,
            layout,
            world: buf,
            vertices: world.len() as u32,
            res,
            tiles: (MAX_LAYER_SIDE.min(ctx.max_texture_2d()) / res).max(1),
        })
    }

    /// Tiles per layer side (the lookups' `tiles`).
    pub(crate) fn tiles(&self) -> u32 {
        self.tiles
    }

    /// Lights whose maps one batch holds: [`MAP_BUDGET`] bytes of layers and the adapter's
    /// layer limit.
    pub(crate) fn batch(&self, ctx: &GpuContext) -> usize {
        let per = FACES as u64 * self.res as u64 * self.res as u64 * 4;
        let per_layer = (self.tiles * self.tiles) as usize;
        ((MAP_BUDGET / per).max(1) as usize)
            .min((ctx.max_layers() as usize * per_layer / FACES).max(1))
    }

    /// Encodes the maps of the lights at `origins` with hemicube axes `faces` (one set per
    /// light) into a new depth texture array (light k in faces 5k..5k + 5, tiled as the module
    /// says); lights marked in `skip` keep empty maps.
    pub(crate) fn encode(
        &self,
        ctx: &GpuContext,
        enc: &mut wgpu::CommandEncoder,
        origins: &[[f64; 3]],
        faces: &[[Face; FACES]],
        near: f64,
        skip: &[bool],
    ) -> wgpu::Texture {
        let dev = &ctx.device;
        let res = self.res;
        let n = origins.len();
        let per_layer = (self.tiles * self.tiles) as usize;
        let layers = (n * FACES).div_ceil(per_layer).max(1);
        let side = res * self.tiles.min((n * FACES) as u32).max(1);
        let maps = dev.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow maps"),
            size: wgpu::Extent3d {
                width: side,
                height: if layers > 1 {
                    side
                } else {
                    res * ((n * FACES) as u32).div_ceil(self.tiles).max(1)
                },
                depth_or_array_layers: layers as u32,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Depth32Float,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let uniforms: Vec<ShadowFace> = origins
            .iter()
            .zip(faces)
            .flat_map(|(&y, fs)| {
                fs.map(|f| ShadowFace {
                    origin: v4(y, near as f32),
                    r: f.r,
                    d: f.d,
                    f: f.f,
                })
            })
            .collect();
        let (bg, stride) = uniform_array(ctx, "shadow faces", &self.layout, &uniforms);
        for layer in 0..layers {
            let view = maps.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::D2),
                base_array_layer: layer as u32,
                array_layer_count: Some(1),
                ..Default::default()
            });
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow maps"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(0.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if self.vertices == 0 {
                continue;
            }
            pass.set_pipeline(&self.pipeline);
            pass.set_vertex_buffer(0, self.world.slice(..));
            for face in layer * per_layer..((layer + 1) * per_layer).min(n * FACES) {
                let (k, f) = (face / FACES, face % FACES);
                if skip.get(k).copied().unwrap_or(false) {
                    continue;
                }
                let t = (face % per_layer) as u32;
                let (x, y) = ((t % self.tiles) * res, (t / self.tiles) * res);
                // the scissor keeps every face inside its tile
                pass.set_viewport(x as f32, y as f32, res as f32, res as f32, 0.0, 1.0);
                let rows = if f == 0 { res } else { side_rows(res) };
                pass.set_scissor_rect(x, y, res, rows);
                pass.set_bind_group(0, &bg, &[(face as u64 * stride) as u32]);
                pass.draw(0..self.vertices, 0..1);
            }
        }
        maps
    }
}

/// The whole array of a map texture, for binding.
pub(crate) fn array_view(maps: &wgpu::Texture) -> wgpu::TextureView {
    maps.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::D2Array),
        ..Default::default()
    })
}

/// The bind group layout entry of a map texture array.
pub(crate) fn maps_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Depth,
            view_dimension: wgpu::TextureViewDimension::D2Array,
            multisampled: false,
        },
        count: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gridweave::vec3::dot;

    #[test]
    fn hemicube_faces_are_orthonormal_and_cover_the_hemisphere() {
        let l = (0.09f64 + 1.0 + 0.04).sqrt();
        let n = [0.3 / l, -1.0 / l, 0.2 / l];
        let faces = hemicube(n);
        let f3 = |v: [f32; 4]| [v[0] as f64, v[1] as f64, v[2] as f64];
        for f in &faces {
            let (r, d, z) = (f3(f.r), f3(f.d), f3(f.f));
            for (a, b) in [(r, d), (d, z), (z, r)] {
                assert!(dot(a, b).abs() < 1e-6);
            }
            // right-handed like the CPU's faces: r = d × f
            let c = cross(d, z);
            assert!((0..3).all(|k| (c[k] - r[k]).abs() < 1e-6));
        }
        // every side face's down axis points away from the light: its upper rows see the
        // hemisphere in front of it
        assert!(faces[1..].iter().all(|f| dot(f3(f.d), n) < -0.999));
        assert_eq!(side_rows(256), 128);
        assert_eq!(side_rows(255), 128);
        assert_eq!(side_rows(1), 1);
    }
}
