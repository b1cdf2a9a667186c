"""``backend="gpu"`` for scenes: the same layout rendered by wgpu agrees with the CPU render.

Why not bit for bit: the GPU rasterizer snaps vertices to its sub-pixel grid (Vulkan requires
at least 4 sub-pixel bits, lavapipe uses 8) while the CPU one snaps to 1/256 px with its own
fill rule, so a grid sample lying within about a sub-pixel step of an edge may fall on either
side. Away from edges every sample is identical, so the images differ only in a few pixels by
multiples of 1/spp. Skips where no adapter exists (CI installs lavapipe).
"""

import numpy as np
import pytest

import gridweave
from gridweave import gpu
from gridweave.cli import main

needs_gpu = pytest.mark.skipif(not gpu.available(), reason="no GPU adapter (install mesa-vulkan-drivers)")


@needs_gpu
@pytest.mark.parametrize("scene", ["siemens-star", "checkerboard", "wheel", "cubes"])
@pytest.mark.parametrize("method", ["accumulation", "interleaved"])
def test_gpu_matches_cpu(scene, method):
    kw = {"method": method, "spp": 4, "tile": 2, "size": (64, 48), "seed": 3}
    a = gridweave.render(scene, backend="gpu", **kw)
    b = gridweave.render(scene, backend="cpu", **kw)
    diff = np.abs(a - b)[..., :3].max(axis=2)
    # Only pixels holding a sample next to an edge may differ, each by (differing samples) /
    # (samples in the pixel) of a colour step; edge samples are a small share of all samples.
    assert np.mean(diff > 0) < 0.10, np.mean(diff > 0)
    assert float(diff.mean()) < 0.01
    assert abs(float(a[..., :3].mean() - b[..., :3].mean())) < 5e-3


@needs_gpu
def test_gpu_refuses_independent():
    with pytest.raises(gridweave.UsageError, match="independent"):
        gridweave.render("siemens-star", method="independent", size=(16, 16), backend="gpu")


def test_gpu_error_without_adapter(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("GRIDWEAVE_GPU_BACKENDS", "none")
    with pytest.raises(gpu.GpuError, match="no GPU adapter"):
        gridweave.render("siemens-star", size=(16, 16), backend="gpu")
    out = tmp_path / "x.png"
    assert main(["render", "siemens-star", "--size", "16x16", "--backend", "gpu", "-o", str(out)]) == 1
    assert not out.exists()
    with pytest.raises(SystemExit) as e:
        main(["render", "siemens-star", "--size", "16x16", "--backend", "tpu", "-o", str(out)])
    assert e.value.code == 2 and not out.exists()
