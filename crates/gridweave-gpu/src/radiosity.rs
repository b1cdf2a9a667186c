//! Instant radiosity on the GPU: the core's [`RadiosityPlan`] (the VPLs, their split over
//! the pixel classes, the clamp, the camera's surface points) with the sum of the VPLs' light
//! on the GPU: batch by batch, every VPL renders its hemicube shadow map into 5 faces tiled over
//! the layers of a depth texture array and a compute pass adds each pixel's irradiance from the VPLs of its
//! subset. The irradiance comes back to the core, which applies the discontinuity filter and
//! composes the image ([`RadiosityPlan::finish`]).
use crate::context::GpuContext;
use crate::shadow::{array_view, frame, hemicube, maps_entry, v4, Face, ShadowPass, FACES};
use gridweave::lights::{RadiosityOptions, RadiosityPlan, BIAS_TEXELS, MAX_SLOPE};
use gridweave::raster::Scene;
use gridweave::{Error, Result};

/// The irradiance pass's uniform.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct RadParams {
    pub(crate) width: u32,
    pub(crate) height: u32,
    pub(crate) subsets: u32,
    pub(crate) tiles: u32,
    pub(crate) shadow: [f32; 4],
    pub(crate) floor2: [f32; 4],
}

/// A pixel's surface point as the irradiance pass reads it.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct Pixel {
    pub(crate) p: [f32; 4],
    pub(crate) n: [f32; 4],
}

/// A VPL as the irradiance pass reads it.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct GpuVpl {
    pub(crate) pos: [f32; 4],
    pub(crate) n: [f32; 4],
    pub(crate) flux: [f32; 4],
    pub(crate) t1: [f32; 4],
    pub(crate) t2: [f32; 4],
}

/// The irradiance shader: the hemicube lookup, then the sum.
pub(crate) const RADIOSITY_WGSL: &str = concat!(
    include_str!("shaders/hemicube.wgsl"),
    include_str!("shaders/radiosity.wgsl")
);

fn storage_entry(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// The GPU counterpart of `gridweave::lights::radiosity`: the same options, checks, VPLs,
/// pixel classes, clamp and filter. H × W × 4 linear RGBA.
pub fn radiosity(ctx: &GpuContext, scene: &Scene, o: &RadiosityOptions) -> Result<Vec<f32>> {
    let plan = RadiosityPlan::new(scene, o)?;
    let e = ctx.scoped("radiosity", || irradiance(ctx, &plan, o.size))?;
    plan.finish(e)
}

/// The plan's summed irradiance per pixel, computed on the GPU.
pub fn irradiance(
    ctx: &GpuContext,
    plan: &RadiosityPlan,
    size: [usize; 2],
) -> Result<Vec<[f32; 3]>> {
    use wgpu::util::DeviceExt;
    let [w, h] = size;
    if plan.points.len() != w * h {
        return Err(Error::InvalidArgument(format!(
            "the plan has {} pixels, not {w} × {h}",
            plan.points.len()
        )));
    }
    let bytes = (w * h * 32) as u64;
    if bytes > ctx.max_binding() {
        return Err(Error::TooLarge(format!(
            "a {w} × {h} image needs {bytes} bytes of GPU storage, more than this adapter's binding limit of {}",
            ctx.max_binding()
        )));
    }
    let dev = &ctx.device;
    let shadows = ShadowPass::new(ctx, &plan.triangles, plan.shadow_res)?;
    let pixels: Vec<Pixel> = plan
        .points
        .iter()
        .enumerate()
        .map(|(k, sp)| match sp {
            Some(s) => Pixel {
                p: v4(s.p, plan.subset_of(k % w, k / w) as f32),
                n: v4(s.n, 0.0),
            },
            None => Pixel {
                p: [0.0, 0.0, 0.0, -1.0],
                n: [0.0; 4],
            },
        })
        .collect();
    let pix_buf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("radiosity pixels"),
        contents: bytemuck::cast_slice(&pixels),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let irr = dev.create_buffer(&wgpu::BufferDescriptor {
        label: Some("irradiance"),
        size: (w * h * 16) as u64,
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let module = ctx.shader("radiosity", RADIOSITY_WGSL);
    let layout = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("radiosity"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
            storage_entry(1, true),
            storage_entry(2, true),
            storage_entry(3, false),
            maps_entry(4, wgpu::ShaderStages::COMPUTE),
            storage_entry(5, true),
        ],
    });
    let pl = dev.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("radiosity"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipeline = dev.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("radiosity"),
        layout: Some(&pl),
        module: &module,
        entry_point: Some("accumulate"),
        compilation_options: Default::default(),
        cache: None,
    });
    // each VPL's subset (the subsets are disjoint ranges of the VPLs)
    let mut subset = vec![0usize; plan.vpls.len()];
    for (s, r) in plan.subsets.iter().enumerate() {
        for k in r.clone() {
            subset[k] = s;
        }
    }
    let mut enc = dev.create_command_encoder(&Default::default());
    enc.clear_buffer(&irr, 0, None);
    ctx.queue.submit([enc.finish()]);
    let all: Vec<usize> = (0..plan.vpls.len()).collect();
    for batch in all.chunks(shadows.batch(ctx)) {
        let (b0, b1) = (batch[0], batch[batch.len() - 1] + 1);
        // each subset's VPLs in this batch, as batch indices
        let ranges: Vec<[u32; 2]> = plan
            .subsets
            .iter()
            .map(|r| {
                let (s, e) = (r.start.max(b0), r.end.min(b1));
                if s < e {
                    [(s - b0) as u32, (e - b0) as u32]
                } else {
                    [0, 0]
                }
            })
            .collect();
        let vs: Vec<GpuVpl> = batch
            .iter()
            .map(|&k| {
                let v = &plan.vpls[k];
                let f = plan.scale(subset[k]) / std::f64::consts::PI;
                let (t1, t2) = frame(v.normal);
                GpuVpl {
                    pos: v4(v.position, 0.0),
                    n: v4(v.normal, 0.0),
                    flux: v4(v.flux.map(|c| c * f), 0.0),
                    t1: v4(t1, 0.0),
                    t2: v4(t2, 0.0),
                }
            })
            .collect();
        let origins: Vec<[f64; 3]> = batch.iter().map(|&k| plan.vpls[k].position).collect();
        let faces: Vec<[Face; FACES]> = batch
            .iter()
            .map(|&k| hemicube(plan.vpls[k].normal))
            .collect();
        let rbuf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("subset ranges"),
            contents: bytemuck::cast_slice(&ranges),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let mut enc = dev.create_command_encoder(&Default::default());
        let maps = shadows.encode(ctx, &mut enc, &origins, &faces, plan.near, &[]);
        let params = RadParams {
            width: w as u32,
            height: h as u32,
            subsets: ranges.len() as u32,
            tiles: shadows.tiles(),
            shadow: [
                BIAS_TEXELS as f32,
                MAX_SLOPE as f32,
                plan.near as f32,
                plan.shadow_res as f32,
            ],
            floor2: [plan.floor2 as f32, 0.0, 0.0, 0.0],
        };
        let pbuf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("radiosity params"),
            contents: bytemuck::bytes_of(&params),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let vbuf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("vpls"),
            contents: bytemuck::cast_slice(&vs),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let view = array_view(&maps);
        let bg = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("radiosity"),
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: pbuf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: pix_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: vbuf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: irr.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::TextureView(&view),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: rbuf.as_entire_binding(),
                },
            ],
        });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("radiosity"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bg, &[]);
            pass.dispatch_workgroups((w as u32).div_ceil(8), (h as u32).div_ceil(8), 1);
        }
        ctx.queue.submit([enc.finish()]);
        ctx.wait()?;
    }
    let staging = dev.create_buffer(&wgpu::BufferDescriptor {
        label: Some("irradiance read-back"),
        size: (w * h * 16) as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = dev.create_command_encoder(&Default::default());
    enc.copy_buffer_to_buffer(&irr, 0, &staging, 0, (w * h * 16) as u64);
    ctx.queue.submit([enc.finish()]);
    let raw = ctx.read_f32(&staging, (w * h * 16) as u64)?;
    Ok(raw.chunks_exact(4).map(|c| [c[0], c[1], c[2]]).collect())
}
