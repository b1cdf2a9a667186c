use gridweave::interleave::{render_grids, Filter};
use gridweave::layout::{Layout, Method};
use gridweave::pattern::PatternKind;
use gridweave::raster::{builtin, render_bands_filtered, GridRaster};
use gridweave::wide::SimdPath;
use gridweave::Watch;
use std::time::Instant;
fn main() {
    let scene = builtin("star-triangles").unwrap();
    let size = [1024, 1024];
    let l = Layout::for_method(
        Method::Interleaved,
        PatternKind::InterleavedBn,
        16,
        2,
        2.0,
        size,
        0,
    )
    .unwrap();
    let f = Filter::Tent { radius: 1.5 };
    let gr = GridRaster::new(&scene, size).unwrap();
    let mut best = [f64::INFINITY; 2];
    for _ in 0..3 {
        let t = Instant::now();
        let a = render_bands_filtered(&scene, &l, f, SimdPath::current(), Watch::none()).unwrap();
        best[0] = best[0].min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let b = render_grids(&l, &gr, f).unwrap();
        best[1] = best[1].min(t.elapsed().as_secs_f64());
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
    println!("tent 1.5 star-triangles 1024 16spp interleaved: bands {:.3} s, grid-image {:.3} s, ratio {:.3}", best[0], best[1], best[0] / best[1]);
}
