//! GPU volume renders against `gridweave::volume::render` with the same options. Tolerances
//! as in tests/volume.rs (same reasons): f32 ray set-up on the GPU can move a trilinear value
//! into the neighbouring lookup-table bin or include/drop a plane grazing the box; 8-bit
//! slicing rounds in the framebuffer, possibly the source too.
mod common;
use gridweave::volume::{
    marschner_lobb, render, Compositing, RenderMethod, RenderOptions, TransferFunction, Volume,
    VoxelSlice, Voxels,
};

#[test]
fn gpu_volume_renders_match_the_cpu_renderer() {
    let Some(ctx) = common::ctx() else { return };
    let vol = marschner_lobb(41).unwrap();
    let tf = TransferFunction::preset("mlobb").unwrap();
    for (method, planes, bits8) in [
        (RenderMethod::Slices, 40, false),
        (RenderMethod::Interleaved, 60, false),
        (RenderMethod::RayMarch, 50, false),
        (RenderMethod::Interleaved, 30, true),
    ] {
        let o = RenderOptions {
            method,
            planes,
            size: [64, 48],
            view: [0.3, -1.0, 0.5],
            compositing: if bits8 {
                Compositing::Bits8
            } else {
                Compositing::Float
            },
            ..Default::default()
        };
        let cpu = render(vol.view(), &tf, &o).unwrap();
        let gpu = gridweave_gpu::render_volume(&ctx, vol.view(), &tf, &o).unwrap();
        let d: Vec<f32> = cpu.iter().zip(&gpu).map(|(a, b)| (a - b).abs()).collect();
        let mean = d.iter().sum::<f32>() / d.len() as f32;
        let max = d.iter().cloned().fold(0.0, f32::max);
        let within = d.iter().filter(|&&x| x <= 2e-3).count() as f64 / d.len() as f64;
        let lit = cpu.chunks(4).filter(|p| p[3] > 0.01).count();
        eprintln!("{method:?} P={planes} bits8={bits8}: mean {mean:.2e} max {max:.2e} within {within:.4} lit {lit}");
        assert!(lit > 64 * 48 / 8, "mostly empty image");
        if bits8 {
            assert!(
                mean < 1.0 / 255.0 && max <= planes as f32 / 510.0 + 1.0 / 255.0,
                "mean {mean} max {max}"
            );
        } else {
            assert!(
                mean < 1e-4 && within >= 0.995 && max <= 0.05,
                "mean {mean} max {max} within {within}"
            );
        }
    }
    let persp = RenderOptions {
        projection: gridweave::volume::Projection::Perspective { fov_deg: 30.0 },
        ..Default::default()
    };
    assert!(gridweave_gpu::render_volume(&ctx, vol.view(), &tf, &persp).is_err());
}

/// Integer volumes are uploaded in their stored type and windowed in the shader: each renders
/// as the CPU renders it (the bounds above), and bit for bit as the GPU renders a float32
/// volume holding the same values with the same window (f32 holds every 8- and 16-bit value
/// exactly, and the shader's arithmetic after the texel read is the same).
#[test]
fn integer_volumes_render_as_the_cpu_and_as_float32_with_the_same_values() {
    let Some(ctx) = common::ctx() else { return };
    let ml = marschner_lobb(41).unwrap();
    let VoxelSlice::F32(f) = ml.voxels() else {
        panic!("the Marschner–Lobb volume is float32")
    };
    let (dims, sp) = (ml.dims(), ml.spacing());
    let scaled = |a: f32, b: f32| -> Vec<f32> { f.iter().map(|v| (v * a + b).round()).collect() };
    let u8s = scaled(255.0, 0.0);
    let u16s = scaled(1000.0, 30000.0);
    let i16s = scaled(3000.0, -1000.0);
    let cases = [
        (
            "uint8",
            Voxels::U8(u8s.iter().map(|&v| v as u8).collect()),
            &u8s,
            [0.0, 255.0],
        ),
        (
            "uint16",
            Voxels::U16(u16s.iter().map(|&v| v as u16).collect()),
            &u16s,
            [30000.0, 31000.0],
        ),
        (
            "int16",
            Voxels::I16(i16s.iter().map(|&v| v as i16).collect()),
            &i16s,
            [-1000.0, 2000.0],
        ),
    ];
    let tf = TransferFunction::preset("mlobb").unwrap();
    for (name, voxels, values, window) in cases {
        let int = Volume::from_voxels(dims, sp, voxels, window).unwrap();
        let flt = Volume::from_voxels(dims, sp, Voxels::F32(values.clone()), window).unwrap();
        for (method, planes) in [
            (RenderMethod::Interleaved, 60),
            (RenderMethod::RayMarch, 50),
        ] {
            let o = RenderOptions {
                method,
                planes,
                size: [64, 48],
                view: [0.3, -1.0, 0.5],
                ..Default::default()
            };
            let gpu = gridweave_gpu::render_volume(&ctx, int.view(), &tf, &o).unwrap();
            let gpu_f32 = gridweave_gpu::render_volume(&ctx, flt.view(), &tf, &o).unwrap();
            assert!(
                gpu == gpu_f32,
                "{name} {method:?}: not the float32 volume's bits"
            );
            let cpu = render(int.view(), &tf, &o).unwrap();
            let d: Vec<f32> = cpu.iter().zip(&gpu).map(|(a, b)| (a - b).abs()).collect();
            let mean = d.iter().sum::<f32>() / d.len() as f32;
            let max = d.iter().cloned().fold(0.0, f32::max);
            let within = d.iter().filter(|&&x| x <= 2e-3).count() as f64 / d.len() as f64;
            let lit = cpu.chunks(4).filter(|p| p[3] > 0.01).count();
            eprintln!(
                "{name} {method:?}: mean {mean:.2e} max {max:.2e} within {within:.4} lit {lit}"
            );
            assert!(lit > 64 * 48 / 8, "mostly empty image");
            assert!(
                mean < 1e-4 && within >= 0.995 && max <= 0.05,
                "{name} {method:?}: mean {mean} max {max} within {within}"
            );
        }
    }
}
