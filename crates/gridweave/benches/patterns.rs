//! Criterion benches of the pattern generators and the interleaver.
use criterion::{criterion_group, criterion_main, Criterion};
use gridweave::interleave::render_grids;
use gridweave::{Filter, Grid, GridRenderer, Layout, Method, PatternKind, PatternSpec};
use std::hint::black_box;

struct Flat;
impl GridRenderer for Flat {
    fn render_grid(&self, _g: &Grid, out: &mut [f32]) -> gridweave::Result<()> {
        out.fill(0.5);
        Ok(())
    }
}

fn patterns(c: &mut Criterion) {
    let mut g = c.benchmark_group("patterns");
    g.sample_size(10);
    for kind in [PatternKind::BlueNoise, PatternKind::Fpo, PatternKind::Sobol] {
        for n in [256usize, 1024, 4096] {
            g.bench_function(format!("{kind}/{n}"), |b| {
                b.iter(|| PatternSpec::new(kind, n, 2, 1).generate().unwrap())
            });
        }
    }
    g.finish();
    let l = Layout::for_method(
        Method::Interleaved,
        PatternKind::BlueNoise,
        16,
        2,
        2.0,
        [1024, 1024],
        0,
    )
    .unwrap();
    c.bench_function("interleave/1024x1024x16spp", |b| {
        b.iter(|| black_box(render_grids(&l, &Flat, Filter::Box).unwrap()))
    });
}

criterion_group!(benches, patterns);
criterion_main!(benches);
