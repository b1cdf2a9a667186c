use gridweave::layout::{Layout, Method};
use gridweave::pattern::PatternKind;
use gridweave::raster::{builtin, render_bands};
use gridweave::wide::SimdPath;
use std::time::Instant;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(5);
    let only: Option<String> = args.get(2).cloned();
    let which: Option<usize> = args.get(3).map(|s| s.parse().unwrap());
    for name in ["siemens-star", "star-triangles"] {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let scene = builtin(name).unwrap();
        let acc = Layout::for_method(
            Method::Accumulation,
            PatternKind::BlueNoise,
            16,
            2,
            1.0,
            [1024, 1024],
            0,
        )
        .unwrap();
        let int = Layout::for_method(
            Method::Interleaved,
            PatternKind::InterleavedBn,
            16,
            2,
            2.0,
            [1024, 1024],
            0,
        )
        .unwrap();
        let intb = Layout::for_method(
            Method::Interleaved,
            PatternKind::BlueNoise,
            16,
            2,
            2.0,
            [1024, 1024],
            0,
        )
        .unwrap();
        let mut best = [f64::INFINITY; 3];
        for _ in 0..n {
            for (k, l) in [&acc, &int, &intb].iter().enumerate() {
                if which.is_some_and(|w| w != k) {
                    continue;
                }
                let t = Instant::now();
                std::hint::black_box(render_bands(&scene, l, SimdPath::current()).unwrap());
                best[k] = best[k].min(t.elapsed().as_secs_f64());
            }
        }
        println!(
            "{name}: acc {:.1} ms, int-bn {:.1} ms ({:.3}), int-blue {:.1} ms ({:.3})",
            best[0] * 1e3,
            best[1] * 1e3,
            best[1] / best[0],
            best[2] * 1e3,
            best[2] / best[0]
        );
    }
}
