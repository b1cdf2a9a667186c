//! Shared test helpers: the GPU context, or a skip with the reason.
#![allow(dead_code)]
use gridweave_gpu::GpuContext;

/// The GPU, or `None` after printing why the test is skipped (no Vulkan adapter: install
/// Mesa's lavapipe, Debian package mesa-vulkan-drivers). With GRIDWEAVE_REQUIRE_GPU=1 a
/// missing adapter fails instead, so CI cannot skip silently.
pub fn ctx() -> Option<GpuContext> {
    match GpuContext::new() {
        Ok(c) => Some(c),
        Err(e) => {
            if std::env::var("GRIDWEAVE_REQUIRE_GPU").is_ok_and(|v| v == "1") {
                panic!("GRIDWEAVE_REQUIRE_GPU=1 but {e}");
            }
            eprintln!("SKIPPED: {e}");
            None
        }
    }
}

/// Counter-based pseudo-random f32 in [-1, 1) times a power of two in [2^-6, 2^6]: images
/// with varied exponents, so the sums and the divisions round in many different ways.
pub fn value(seed: u64, k: u64) -> f32 {
    let h = gridweave::rng::hash4(seed, 0x6e7, k, 0);
    let u = gridweave::rng::to_unit(h) as f32 * 2.0 - 1.0;
    let e = (h >> 58) as i32 % 13 - 6;
    u * 2f32.powi(e)
}
