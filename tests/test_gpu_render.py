"""``backend="gpu"`` for scenes: the same layout rendered by wgpu agrees with the CPU render.

Why not bit for bit: the GPU rasterizer snaps vertices to its sub-pixel grid (Vulkan requires
at least 4 sub-pixel bits, lavapipe uses 8) while the CPU one snaps to 1/256 px with its own
fill rule, so a grid sample lying within about a sub-pixel step of an edge may fall on either
side. Away from edges every sample is identical, so the images differ only in a few pixels by
multiples of 1/spp. Lit scenes (soft shadows) add shadow edges: the GPU's shadow maps are
rasterized by its own rules too, so samples within a shadow-map texel of a shadow boundary may
differ. Skips where no adapter exists (CI installs lavapipe).
"""

import json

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
    # Only pixels holding a sample next to an edge may differ, each by (differing samples) /
    # (samples in the pixel) of a colour step; edge samples are a small share of all samples.
    # How many samples lie that close to an edge is a matter of chance (on the checkerboard's
    # far field, 0.005-0.014 of mean difference over seeds 0-7 with either pattern), so the
    # measures are averaged over four seeds.
    shares, means, offsets = [], [], []
    for seed in range(4):
        kw = {"method": method, "spp": 4, "tile": 2, "size": (64, 48), "seed": seed}
        a = gridweave.render(scene, backend="gpu", **kw)
        b = gridweave.render(scene, backend="cpu", **kw)
        diff = np.abs(a - b)[..., :3].max(axis=2)
        shares.append(np.mean(diff > 0))
        means.append(float(diff.mean()))
        offsets.append(abs(float(a[..., :3].mean() - b[..., :3].mean())))
    assert np.mean(shares) < 0.10, shares
    assert np.mean(means) < 0.01, means
    assert np.mean(offsets) < 5e-3, offsets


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


# A JSON lit scene: a shaded ground square and a shaded plate above it under a square light.
LIT_SCENE = {
    "camera": {"eye": [0, 2.5, 3.5], "target": [0, 0, 0]},
    "area_light": {"corner": [-0.4, 2.0, -0.4], "u": [0.8, 0, 0], "v": [0, 0, 0.8], "radiance": [6, 6, 6]},
    "objects": [
        {"polygon": [[-1.5, 0, -1.5], [1.5, 0, -1.5], [1.5, 0, 1.5], [-1.5, 0, 1.5]], "color": [0.8, 0.8, 0.8],
         "shaded": True},
        {"polygon": [[-0.3, 0.8, -0.3], [0.3, 0.8, -0.3], [0.3, 0.8, 0.3], [-0.3, 0.8, 0.3]], "color": [0.9, 0.4, 0.2],
         "shaded": True},
    ],
}


@needs_gpu
@pytest.mark.parametrize("scene", ["soft-shadows", "json"])
@pytest.mark.parametrize("method", ["accumulation", "interleaved"])
def test_gpu_soft_shadows_match_cpu(scene, method, tmp_path):
    if scene == "json":
        path = tmp_path / "lit.json"
        path.write_text(json.dumps(LIT_SCENE))
        scene = str(path)
    kw = {"method": method, "spp": 4, "tile": 2, "size": (48, 32), "seed": 2, "pattern": "sobol"}
    a = gridweave.render(scene, backend="gpu", **kw)
    b = gridweave.render(scene, backend="cpu", **kw)
    diff = np.abs(a - b)[..., :3].max(axis=2)
    scale = float(b[..., :3].max())
    # Away from camera and shadow edges the samples agree to f32 shading accuracy (the Rust
    # agreement test, tests/lit.rs, checks that sample by sample); edge samples are a small
    # share, so few pixels differ by more than that, and by at most their edge samples' share.
    assert np.mean(diff > 1e-4 * scale) < 0.10, np.mean(diff > 1e-4 * scale)
    assert float(diff.mean()) < 0.01 * scale
    assert float(a[..., :3].std()) > 0.05 * scale  # lit and shadowed parts, not a flat image


@needs_gpu
def test_gpu_lit_command_and_independent_refusal(tmp_path):
    out = tmp_path / "s.png"
    assert main(["render", "soft-shadows", "--size", "32x24", "--spp", "4", "--pattern", "sobol", "--backend", "gpu",
                 "--quiet", "-o", str(out)]) == 0
    assert out.exists()
    bad = tmp_path / "i.png"
    with pytest.raises(gridweave.UsageError, match="independent"):
        gridweave.render("soft-shadows", method="independent", size=(16, 16), backend="gpu")
    assert main(["render", "soft-shadows", "--method", "independent", "--size", "16x16", "--backend", "gpu",
                 "-o", str(bad)]) == 2
    assert not bad.exists()


@needs_gpu
@pytest.mark.parametrize("method", ["all", "interleaved"])
def test_gpu_radiosity_matches_cpu(method):
    kw = {"vpls": 32, "tile": 2, "method": method, "size": (32, 24), "seed": 1}
    a = gridweave.lights.radiosity("cornell", backend="gpu", **kw)
    b = gridweave.lights.radiosity("cornell", backend="cpu", **kw)
    scale = float(b[..., :3].max())
    diff = np.abs(a - b)[..., :3]
    # the same VPLs, classes, clamp and filter; only a VPL's visibility at its shadow edges may
    # differ (crates/gridweave-gpu/tests/radiosity.rs bounds every pixel by that)
    assert float(diff.mean()) < 1e-3 * scale
    assert np.mean(diff.max(axis=2) > 1e-3 * scale) < 0.05


@needs_gpu
def test_gpu_radiosity_command(tmp_path):
    out = tmp_path / "c.png"
    assert main(["radiosity", "cornell", "--vpls", "16", "--tile", "2", "--size", "24x24", "--backend", "gpu",
                 "--quiet", "-o", str(out)]) == 0
    assert out.exists()
    bad = tmp_path / "b.png"
    assert main(["radiosity", "cornell", "--vpls", "2", "--tile", "2", "--size", "24x24", "--backend", "gpu",
                 "--quiet", "-o", str(bad)]) == 2
    assert not bad.exists()
