//! The GPU interleave pass against the CPU Interleaver on the same grid images.
mod common;
use gridweave::{BasisPattern, Filter, Grid, Interleaver, Layout, PatternKind, PatternSpec, Tile};

fn layout(kind: PatternKind, n: usize, tile: (f64, f64), size: [usize; 2], seed: u64) -> Layout {
    let p: BasisPattern = PatternSpec::new(kind, n, 2, seed).generate().unwrap();
    Layout::new(p, Tile::new(tile.0, tile.1).unwrap(), size).unwrap()
}

fn images(l: &Layout, seed: u64) -> Vec<Vec<f32>> {
    l.grids()
        .iter()
        .map(|g| {
            (0..g.len() * 4)
                .map(|k| common::value(seed ^ (g.index as u64) << 20, k as u64))
                .collect()
        })
        .collect()
}

fn cpu(l: &Layout, imgs: &[Vec<f32>], filter: Filter) -> (Vec<f32>, Vec<f32>) {
    let mut il = Interleaver::new(l.size(), filter).unwrap();
    let pairs: Vec<(&Grid, &[f32])> = l
        .grids()
        .iter()
        .zip(imgs)
        .map(|(g, i)| (g, i.as_slice()))
        .collect();
    il.add_grids(&pairs).unwrap();
    let w = il.weights().to_vec();
    (il.finish(), w)
}

fn gpu(
    ctx: &gridweave_gpu::GpuContext,
    l: &Layout,
    imgs: &[Vec<f32>],
    filter: Filter,
) -> (Vec<f32>, Vec<f32>) {
    let mut il = gridweave_gpu::GpuInterleaver::new(ctx, l.size(), filter).unwrap();
    let pairs: Vec<(&Grid, &[f32])> = l
        .grids()
        .iter()
        .zip(imgs)
        .map(|(g, i)| (g, i.as_slice()))
        .collect();
    il.add_grids(&pairs).unwrap();
    let w = il.weights().unwrap();
    (il.finish().unwrap(), w)
}

/// Layouts that exercise the pass: accumulation (tile 1), integer and real tiles, a tile
/// smaller than a pixel (several samples of one grid per pixel), odd image sizes.
fn cases() -> Vec<Layout> {
    vec![
        layout(PatternKind::Sobol, 8, (1.0, 1.0), [37, 23], 1),
        layout(PatternKind::BlueNoise, 64, (4.0, 4.0), [61, 45], 2),
        layout(PatternKind::Jittered, 25, (2.5, 3.25), [50, 33], 3),
        layout(PatternKind::Random, 3, (0.5, 0.75), [19, 17], 4),
    ]
}

#[test]
fn box_filter_equals_the_cpu_interleaver_bit_for_bit() {
    let Some(ctx) = common::ctx() else { return };
    for (k, l) in cases().iter().enumerate() {
        let imgs = images(l, 100 + k as u64);
        let (c, cw) = cpu(l, &imgs, Filter::Box);
        let (g, gw) = gpu(&ctx, l, &imgs, Filter::Box);
        assert_eq!(cw, gw, "case {k}: sample counts differ");
        let counts: Vec<f32> = l.counts().iter().map(|&c| c as f32).collect();
        assert_eq!(gw, counts, "case {k}: GPU counts are not the layout's");
        let bad = c
            .iter()
            .zip(&g)
            .filter(|(a, b)| a.to_bits() != b.to_bits())
            .count();
        assert_eq!(
            bad,
            0,
            "case {k}: {bad} of {} values differ in their bits",
            c.len()
        );
    }
}

#[test]
fn batches_add_in_grid_order() {
    // more grids than one batch holds when the layer budget is small: the same bits
    let Some(ctx) = common::ctx() else { return };
    let l = layout(PatternKind::Halton, 300, (5.0, 5.0), [40, 40], 7);
    let imgs = images(&l, 9);
    let (c, _) = cpu(&l, &imgs, Filter::Box);
    let mut il = gridweave_gpu::GpuInterleaver::new(&ctx, l.size(), Filter::Box).unwrap();
    for chunk in l.grids().iter().zip(&imgs).collect::<Vec<_>>().chunks(37) {
        let pairs: Vec<(&Grid, &[f32])> = chunk.iter().map(|(g, i)| (*g, i.as_slice())).collect();
        il.add_grids(&pairs).unwrap();
    }
    let g = il.finish().unwrap();
    assert!(c.iter().zip(&g).all(|(a, b)| a.to_bits() == b.to_bits()));
}

#[test]
fn weighted_filters_match_within_fma_rounding() {
    // The GPU may fuse w·c + s into one fma where the CPU rounds the product first. Each
    // pixel adds at most K = (2r/spacing + 1)² · n terms; one rounding per term of at most
    // 2^-24 of |w·c| bounds the error of the sum by K · 2^-24 · Σ|w·c|, and the division
    // by Σw adds 2.5 ulp. With |c| ≤ 64, K ≤ 200 here: 200 · 2^-24 · 64 · (Σw / Σw) < 1e-3
    // absolute on sums of order one; we assert 1e-3 absolute plus 1e-5 relative.
    let Some(ctx) = common::ctx() else { return };
    for filter in [
        Filter::Tent { radius: 1.0 },
        Filter::Gaussian {
            sigma: 0.5,
            radius: 1.5,
        },
    ] {
        for (k, l) in cases().iter().enumerate() {
            let imgs = images(l, 200 + k as u64);
            let (c, _) = cpu(l, &imgs, filter);
            let (g, _) = gpu(&ctx, l, &imgs, filter);
            let mut exact = 0;
            for (a, b) in c.iter().zip(&g) {
                assert!(
                    (a - b).abs() <= 1e-3 + 1e-5 * a.abs(),
                    "{filter:?} case {k}: CPU {a} GPU {b}"
                );
                exact += usize::from(a.to_bits() == b.to_bits());
            }
            eprintln!(
                "{filter:?} case {k}: {exact} of {} values bit-identical",
                c.len()
            );
        }
    }
}

#[test]
fn wrong_image_length_is_an_error() {
    let Some(ctx) = common::ctx() else { return };
    let l = layout(PatternKind::Sobol, 4, (2.0, 2.0), [8, 8], 1);
    let mut il = gridweave_gpu::GpuInterleaver::new(&ctx, l.size(), Filter::Box).unwrap();
    let short = vec![0.0f32; 3];
    let err = il.add_grids(&[(&l.grids()[0], &short)]).unwrap_err();
    assert!(err.to_string().contains("expected"), "{err}");
    assert!(gridweave_gpu::GpuInterleaver::new(&ctx, [0, 4], Filter::Box).is_err());
}
