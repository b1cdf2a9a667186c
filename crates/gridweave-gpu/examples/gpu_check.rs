//! `benches/gpu_check.sh` runs this: CPU/GPU agreement of the interleave pass at full size,
//! then frame times of interleaved against accumulation on a triangle scene (1920 × 1080 at
//! 16 spp), of soft shadows on `soft-shadows` (512 × 512, 16 light samples), of instant
//! radiosity on `cornell` (512 × 512, 256 VPLs, tile 4) and of volume slicing of CThead (512 × 512, 20/60/120 planes, plain against
//! interleaved 2 × 2 classes, and the ray marcher). `--quick` quarters the image sizes.
//! Times are the best of `--repeat` (default 3) after one warm-up, including the final
//! read-back of the image. `--lights` runs only the soft shadows and instant radiosity.
use gridweave::volume::{Camera, Projection, VolumeView};
use gridweave::{Filter, Grid, Interleaver, Layout, Method, PatternKind};
use gridweave_gpu::volume::{GpuVolume, VolumeMethod, VolumeRenderer};
use gridweave_gpu::{GpuContext, ScreenTriangle, TriangleRenderer, TriangleScene};
use std::time::Instant;

struct Triangles(Vec<ScreenTriangle>);

impl TriangleScene for Triangles {
    fn screen_triangles(&self, size: [usize; 2], _t: f64, _l: [f64; 2]) -> Vec<ScreenTriangle> {
        let (w, h) = (size[0] as f32, size[1] as f32);
        self.0
            .iter()
            .map(|t| ScreenTriangle {
                p: t.p.map(|v| [v[0] * w, v[1] * h, v[2]]),
                color: t.color,
            })
            .collect()
    }
    fn is_static(&self) -> bool {
        true
    }
}

/// `n` random triangles (unit-square coordinates, scaled to the image): small and thin ones,
/// the kind whose edges alias.
fn scene(n: usize) -> Triangles {
    let u = |k: usize, d: u64| gridweave::rng::uniform(7, 3, k as u64, d) as f32;
    Triangles(
        (0..n)
            .map(|k| {
                let (cx, cy, r) = (u(k, 0), u(k, 1), 0.01 + 0.06 * u(k, 2));
                let p = [0, 1, 2].map(|v| {
                    let a = std::f32::consts::TAU * (u(k, 3 + v) + v as f32 / 3.0);
                    [
                        cx + r * a.cos() * (0.3 + u(k, 6 + v)),
                        cy + r * a.sin(),
                        u(k, 9),
                    ]
                });
                ScreenTriangle {
                    p,
                    color: [u(k, 10), u(k, 11), u(k, 12), 1.0],
                }
            })
            .collect(),
    )
}

fn best(repeat: usize, mut f: impl FnMut() -> Vec<f32>) -> (f64, Vec<f32>) {
    let mut out = f();
    let mut t = f64::INFINITY;
    for _ in 0..repeat {
        let s = Instant::now();
        out = f();
        t = t.min(s.elapsed().as_secs_f64());
    }
    (t, out)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    // `--lights`: only the soft shadows and instant radiosity
    let lights_only = args.iter().any(|a| a == "--lights");
    let arg = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let repeat: usize = arg("--repeat").map_or(Ok(3), |v| v.parse())?;
    let ctx = GpuContext::new()?;
    let a = ctx.adapter();
    println!(
        "adapter: {} [{}, {}] {}",
        a.name, a.backend, a.device_type, a.driver
    );

    if !lights_only {
        // 1. agreement: GPU layers read back and interleaved on the CPU = the GPU interleave pass
        let size = if quick { [480, 270] } else { [1920, 1080] };
        let sc = scene(4000);
        let r = TriangleRenderer::new(&ctx, &sc, size)?;
        let lay = Layout::for_method(
            Method::Interleaved,
            PatternKind::BlueNoise,
            16,
            2,
            4.0,
            size,
            1,
        )?;
        let gpu = r.render_layout(&lay, Filter::Box)?;
        let check: Vec<&Grid> = lay.grids().iter().collect();
        let mut il = Interleaver::new(size, Filter::Box)?;
        for chunk in check.chunks(32) {
            let imgs: Vec<Vec<f32>> = chunk
                .iter()
                .map(|g| {
                    let mut out = vec![0.0; g.len() * 4];
                    gridweave::GridRenderer::render_grid(&r, g, &mut out).map(|_| out)
                })
                .collect::<Result<_, _>>()?;
            let pairs: Vec<(&Grid, &[f32])> = chunk
                .iter()
                .zip(&imgs)
                .map(|(g, i)| (*g, i.as_slice()))
                .collect();
            il.add_grids(&pairs)?;
        }
        let cpu = il.finish();
        let same = cpu
            .iter()
            .zip(&gpu)
            .all(|(a, b)| a.to_bits() == b.to_bits());
        println!(
            "agreement: GPU interleave pass vs CPU Interleaver on the same {} grid images: {}",
            lay.grids().len(),
            if same { "bit-identical" } else { "DIFFERENT" }
        );
        if !same {
            return Err("the GPU interleave pass differs from the CPU interleaver".into());
        }

        // 2. triangles: 16 spp, accumulation (16 full-resolution grids) vs interleaved 4 × 4 tile
        //    (256 grids of 1/16 the pixels: the same fill, 16 times the geometry)
        for n in [200usize, 4000] {
            let sc = scene(n);
            let r = TriangleRenderer::new(&ctx, &sc, size)?;
            println!(
                "\ntriangles ({n} random triangles, depth test), {} × {}, 16 spp:",
                size[0], size[1]
            );
            let mut times = Vec::new();
            for (name, method, tile) in [
                ("accumulation", Method::Accumulation, 1.0),
                ("interleaved 4x4", Method::Interleaved, 4.0),
            ] {
                let lay = Layout::for_method(method, PatternKind::BlueNoise, 16, 2, tile, size, 1)?;
                let (t, _) = best(repeat, || {
                    r.render_layout(&lay, Filter::Box).expect("render")
                });
                println!(
                    "  {name:16} {:4} grids  {:8.1} ms  {:7.2} fps",
                    lay.grids().len(),
                    t * 1e3,
                    1.0 / t
                );
                times.push(t);
            }
            println!(
                "  interleaved / accumulation time: {:.3}",
                times[1] / times[0]
            );
        }
    }

    // 3. soft shadows: the `soft-shadows` scene at 16 light samples per pixel, the
    //    accumulation buffer (16 grids, 16 shadow maps) against interleaved 4 × 4 (256 grids,
    //    256 shadow maps), and the CPU grid renderer in the same run
    let lit = gridweave::lights::soft_shadows_scene();
    let lsize = if quick { [128, 128] } else { [512, 512] };
    let lr = gridweave_gpu::LitRenderer::new(&ctx, &lit, lsize)?;
    println!(
        "\nsoft shadows (soft-shadows, shadow maps {0} × {0} per hemicube face), {1} × {2}, 16 light samples per pixel:",
        lr.shadow_res(),
        lsize[0],
        lsize[1]
    );
    let mut times = Vec::new();
    for (name, method, tile) in [
        ("accumulation", Method::Accumulation, 1.0),
        ("interleaved 4x4", Method::Interleaved, 4.0),
    ] {
        let lay = Layout::for_method(method, PatternKind::Sobol, 16, 4, tile, lsize, 1)?;
        let (t, gpu) = best(repeat, || {
            lr.render_layout(&lay, Filter::Box).expect("render")
        });
        let cpu_r = gridweave::lights::LitGridRaster::new(&lit, lsize)?;
        let s = Instant::now();
        let cpu = gridweave::interleave::render_grids(&lay, &cpu_r, Filter::Box)?;
        let tc = s.elapsed().as_secs_f64();
        let mad = cpu
            .iter()
            .zip(&gpu)
            .map(|(a, b)| (a - b).abs() as f64)
            .sum::<f64>()
            / cpu.len() as f64;
        println!(
            "  {name:16} {:4} grids  GPU {:8.1} ms  CPU grid renderer {:8.1} ms (one run)  mean |GPU - CPU| {mad:.1e}",
            lay.grids().len(),
            t * 1e3,
            tc * 1e3
        );
        times.push(t);
    }
    println!(
        "  GPU interleaved / accumulation time: {:.3}",
        times[1] / times[0]
    );

    // 4. instant radiosity: `cornell`, 256 VPLs, tile 4: `all` against interleaved + the
    //    discontinuity filter, GPU and CPU in the same run
    let cornell = gridweave::lights::cornell_scene();
    let rsize = if quick { [128, 128] } else { [512, 512] };
    println!(
        "\ninstant radiosity (cornell, 256 VPLs, tile 4), {} × {}:",
        rsize[0], rsize[1]
    );
    let mut times = Vec::new();
    for (name, method, filter) in [
        ("all", gridweave::lights::RadiosityMethod::All, false),
        (
            "interleaved + filter",
            gridweave::lights::RadiosityMethod::Interleaved,
            true,
        ),
    ] {
        let o = gridweave::lights::RadiosityOptions {
            vpls: 256,
            tile: 4,
            method,
            filter,
            size: rsize,
            ..Default::default()
        };
        let (t, gpu) = best(repeat, || {
            gridweave_gpu::radiosity::radiosity(&ctx, &cornell, &o).expect("radiosity")
        });
        let s = Instant::now();
        let cpu = gridweave::lights::radiosity(&cornell, &o)?;
        let tc = s.elapsed().as_secs_f64();
        let mad = cpu
            .iter()
            .zip(&gpu)
            .map(|(a, b)| (a - b).abs() as f64)
            .sum::<f64>()
            / cpu.len() as f64;
        let res = gridweave::lights::RadiosityPlan::new(&cornell, &o)?.shadow_res;
        println!(
            "  {name:22} VPL maps {res:3}²  GPU {:8.1} ms  CPU {:8.1} ms (one run)  mean |GPU - CPU| {mad:.1e}",
            t * 1e3,
            tc * 1e3
        );
        times.push(t);
    }
    println!(
        "  GPU all / interleaved + filter time: {:.2}",
        times[0] / times[1]
    );

    if lights_only {
        return Ok(());
    }
    // 5. volumes: CThead (256 × 256 × 113, spacing 1:1:2) sliced at 512 × 512
    let Some(path) = arg("--cthead") else {
        println!("\nvolumes: skipped (no --cthead RAW file given)");
        return Ok(());
    };
    let raw = std::fs::read(&path)?;
    let dims = [256usize, 256, 113];
    if raw.len() != dims[0] * dims[1] * dims[2] * 2 {
        return Err(format!(
            "{path}: {} bytes, expected 256 × 256 × 113 uint16",
            raw.len()
        )
        .into());
    }
    let data: Vec<f32> = raw
        .chunks_exact(2)
        .map(|c| u16::from_be_bytes([c[0], c[1]]) as f32 / 3272.0)
        .collect();
    let vsize = if quick { [128, 128] } else { [512, 512] };
    let view = VolumeView::new(dims, [1.0, 1.0, 2.0], &data)?;
    let vol = GpuVolume::new(&ctx, view)?;
    println!(
        "\nvolume CThead {dims:?}, {} × {}, orthographic, front view:",
        vsize[0], vsize[1]
    );
    println!(
        "  {:>6}  {:>12} {:>12} {:>12}  {:>8}",
        "planes", "plain ms", "2x2 ms", "raymarch ms", "2x2/plain"
    );
    for planes in [20usize, 60, 120] {
        let cam = Camera::new(
            [0.0, -1.0, 0.0],
            None,
            Projection::Orthographic,
            vsize,
            view.radius(),
        )?;
        // bone-like ramp, opacities for one plane spacing (reference distance 1 voxel)
        let probe = VolumeRenderer::new(
            &vol,
            &[[0.0; 4]; 2],
            cam.clone(),
            VolumeMethod::Slices,
            planes,
            false,
            1.0,
        )?;
        let ratio = probe.plane_spacing();
        let lut: Vec<[f32; 4]> = (0..4096)
            .map(|i| {
                let v = i as f64 / 4095.0;
                let a0 = ((v - 0.3) / 0.2).clamp(0.0, 1.0) * 0.6;
                let a = (1.0 - (1.0 - a0).powf(ratio)) as f32;
                [a * (0.9 + 0.1 * v as f32), a * 0.85, a * 0.75, a]
            })
            .collect();
        let mut row = Vec::new();
        for (m, method) in [
            (1usize, VolumeMethod::Slices),
            (2, VolumeMethod::Slices),
            (2, VolumeMethod::RayMarch),
        ] {
            let offs: Vec<f64> = if m == 1 {
                vec![0.0]
            } else {
                vec![0.125, 0.625, 0.875, 0.375]
            };
            let lay = gridweave::volume::ClassLayout::new(m, offs, vsize)?;
            let vr = VolumeRenderer::new(&vol, &lut, cam.clone(), method, planes, false, 0.999)?;
            let (t, _) = best(repeat, || vr.render_classes(&lay).expect("render"));
            row.push(t);
        }
        println!(
            "  {planes:>6}  {:>12.1} {:>12.1} {:>12.1}  {:>8.3}",
            row[0] * 1e3,
            row[1] * 1e3,
            row[2] * 1e3,
            row[1] / row[0]
        );
    }
    Ok(())
}
