//! The error path when no adapter exists: a backend selection that matches none.
//! (One test in this file: it sets GRIDWEAVE_GPU_BACKENDS for its own process.)
use gridweave_gpu::{GpuContext, BACKENDS_ENV};

#[test]
fn no_adapter_is_a_clear_backend_error() {
    // SAFETY: the only test of this binary; no other thread reads the environment.
    unsafe { std::env::set_var(BACKENDS_ENV, "none") };
    let e = GpuContext::new()
        .err()
        .expect("no backend selected, yet an adapter was opened");
    assert!(matches!(e, gridweave::Error::Backend(_)), "{e:?}");
    let msg = e.to_string();
    assert!(
        msg.contains("no GPU adapter found") && msg.contains(BACKENDS_ENV),
        "{msg}"
    );
    assert!(gridweave_gpu::adapters().unwrap().is_empty());
    // a backend this platform does not have: the same error, naming the backend
    #[cfg(target_os = "linux")]
    {
        let e = GpuContext::with_backends(gridweave_gpu::wgpu::Backends::METAL)
            .err()
            .expect("Metal on Linux");
        assert!(e.to_string().contains("no GPU adapter found"), "{e}");
    }
    // a misspelt backend is a usage error, not a silent fallback
    unsafe { std::env::set_var(BACKENDS_ENV, "vulcan") };
    let e = GpuContext::new().err().expect("unknown backend accepted");
    assert!(
        matches!(e, gridweave::Error::InvalidArgument(_)) && e.to_string().contains("vulcan"),
        "{e}"
    );
}
