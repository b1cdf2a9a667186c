//! Criterion benches of volume rendering: plain slicing, interleaved slicing (2 × 2 tile) and the
//! ray marcher (packets of neighbouring rays, on the widest SIMD path of the CPU, or the one
//! `GRIDWEAVE_SIMD` names) at 512 × 512 on the 256³ phantom, and the general box-filter
//! interleaver alone on the 2 × 2 pixel classes
//! (four 256 × 256 class images into the 512 × 512 image), whose cost does not depend on the
//! number of planes. The renderers write each class straight into its pixels, so their
//! interleaving overhead is the difference between the interleaved and the plain render.
use criterion::{criterion_group, criterion_main, Criterion};
use gridweave::interleave::render_grids;
use gridweave::volume::{
    depth_offsets, phantom, render_with, BlockRanges, ClassLayout, DepthOffsets, RenderMethod,
    RenderOptions, TransferFunction,
};
use gridweave::{Filter, Grid, GridRenderer};
use std::hint::black_box;

/// A renderer that only fills its grid image: what is left is the interleaving pass.
struct Flat;
impl GridRenderer for Flat {
    fn render_grid(&self, _g: &Grid, out: &mut [f32]) -> gridweave::Result<()> {
        out.fill(0.5);
        Ok(())
    }
}

fn volume(c: &mut Criterion) {
    let vol = phantom(256).unwrap();
    let ranges = BlockRanges::new(&vol.view());
    let tf = TransferFunction::preset("phantom").unwrap();
    let mut g = c.benchmark_group("volume");
    g.sample_size(10);
    for planes in [60usize, 120] {
        for method in [
            RenderMethod::Slices,
            RenderMethod::Interleaved,
            RenderMethod::RayMarch,
        ] {
            let o = RenderOptions {
                method,
                planes,
                view: [0.0, -1.0, 0.5],
                ..RenderOptions::default()
            };
            g.bench_function(format!("{method:?}/{planes}"), |b| {
                b.iter(|| render_with(vol.view(), &ranges, &tf, black_box(&o)).unwrap())
            });
        }
    }
    let offsets = depth_offsets(DepthOffsets::BlueNoise, 2, 0).unwrap();
    let classes = ClassLayout::new(2, offsets, [512, 512]).unwrap();
    g.bench_function("general-interleaver/2x2", |b| {
        b.iter(|| render_grids(black_box(classes.layout()), &Flat, Filter::Box).unwrap())
    });
    g.finish();
}

criterion_group!(benches, volume);
criterion_main!(benches);
