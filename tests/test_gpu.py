"""The GPU backend from Python: adapters, the interleave pass against a float32 reference, the
triangle and volume renders, the no-adapter error path and ``gridweave info``.

These run on Mesa's lavapipe (software Vulkan) on CI; they skip, saying why, where no adapter
exists (set GRIDWEAVE_REQUIRE_GPU=1 to make that a failure).
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from gridweave import Layout, gpu, patterns
from gridweave.cli import main
from gridweave.errors import UsageError

HAVE_GPU = gpu.available()
if not HAVE_GPU and os.environ.get("GRIDWEAVE_REQUIRE_GPU") == "1":
    raise RuntimeError("GRIDWEAVE_REQUIRE_GPU=1 but no GPU adapter: " + str(gpu.adapters()))
needs_gpu = pytest.mark.skipif(not HAVE_GPU, reason="no GPU adapter (install mesa-vulkan-drivers for lavapipe)")


def box_reference(lay, images):
    """The box filter in float32, grid by grid in order, then divided by the count: the CPU
    interleaver's additions in its order (tiles >= 1 px give each pixel <= 1 sample per grid)."""
    w, h = lay.size
    s = np.zeros((h, w, 4), np.float32)
    n = np.zeros((h, w), np.float32)
    g = lay.grids
    for k in range(len(g)):
        gw, gh = (int(v) for v in g.sizes[k])
        xs = g.offsets[k, 0] + np.arange(gw) * g.spacing[0]
        ys = g.offsets[k, 1] + np.arange(gh) * g.spacing[1]
        i = np.floor(xs).astype(int)
        j = np.floor(ys).astype(int)
        s[np.ix_(j, i)] += images[k]
        n[np.ix_(j, i)] += np.float32(1.0)
    out = np.zeros_like(s)
    nz = n > 0
    out[nz] = s[nz] / n[nz][:, None]
    return out


@needs_gpu
@pytest.mark.parametrize("tile", [(1.0, 1.0), (4.0, 4.0), (2.5, 3.25)])
def test_interleave_equals_the_float32_reference_bit_for_bit(tile):
    rng = np.random.default_rng(5)
    lay = Layout(patterns.generate("blue-noise", 12, seed=3), tile, (41, 29))
    imgs = [(rng.standard_normal((int(h), int(w), 4)) * 4).astype(np.float32) for w, h in lay.grids.sizes]
    got = gpu.interleave(lay, imgs)
    want = box_reference(lay, imgs)
    assert got.dtype == np.float32 and got.shape == (29, 41, 4)
    assert np.array_equal(got.view(np.uint32), want.view(np.uint32))


@needs_gpu
def test_interleave_rejects_wrong_shapes():
    lay = Layout(patterns.generate("sobol", 4, seed=1), 2, (8, 8))
    imgs = [np.zeros((1, 1, 4), np.float32)] * 4
    with pytest.raises(UsageError, match="expected"):
        gpu.interleave(lay, imgs)
    with pytest.raises(UsageError, match="images"):
        gpu.interleave(lay, imgs[:2])


@needs_gpu
def test_triangle_render_covers_what_it_should():
    # half-plane triangle: pixels well inside are the colour, well outside the background
    size = (32, 24)
    lay = Layout.for_method("interleaved", 4, tile=3, size=size, seed=2)
    tri = np.array([[[-8, -8, 0.5], [40, -8, 0.5], [-8, 40, 0.5]]], np.float32)  # x + y < 32
    img = gpu.render_triangles(lay, tri, np.array([[1, 0.5, 0.25, 1]], np.float32), background=(0, 0, 0, 1))
    yy, xx = np.mgrid[0:24, 0:32]
    inside = xx + yy + 2 <= 31  # whole pixel inside
    outside = xx + yy >= 32
    assert np.array_equal(img[inside], np.tile([1, 0.5, 0.25, 1], (inside.sum(), 1)).astype(np.float32))
    assert np.array_equal(img[outside], np.tile([0, 0, 0, 1], (outside.sum(), 1)).astype(np.float32))
    edge = ~(inside | outside)
    assert np.all((img[edge][:, 0] >= 0) & (img[edge][:, 0] <= 1))


@needs_gpu
def test_independent_method_is_refused():
    lay = Layout.for_method("independent", 2, pattern="random", size=(4, 4))
    with pytest.raises(UsageError, match="independent"):
        gpu.render_triangles(lay, np.zeros((1, 3, 3), np.float32), np.ones((1, 4), np.float32))


@needs_gpu
@pytest.mark.parametrize("method", ["slices", "raymarch"])
def test_constant_volume_opacity_follows_the_plane_count(method):
    # a constant volume seen along -y: the centre ray crosses about P planes, each of opacity a
    a, planes = 0.05, 20
    vol = np.full((6, 9, 5), 0.5, np.float32)
    lut = np.tile(np.array([[0.5 * a, 0.2 * a, 0.1 * a, a]], np.float32), (64, 1))
    img = gpu.render_volume(vol, lut, size=(16, 16), planes=planes, method=method, offsets=[0.25, 0.5, 0.75, 0.0])
    alpha = img[8, 8, 3]
    lo, hi = 1 - (1 - a) ** (planes - 1), 1 - (1 - a) ** (planes + 1)
    assert lo - 1e-5 <= alpha <= hi + 1e-5, (alpha, lo, hi)
    assert img[0, 0, 3] == 0.0  # the corner ray misses the box


def test_no_adapter_is_one_clear_error(monkeypatch, capsys):
    monkeypatch.setenv(gpu.BACKENDS_ENV, "none")
    assert gpu.adapters() == []
    assert not gpu.available()
    with pytest.raises(gpu.GpuError, match="no GPU adapter found"):
        gpu.adapter()
    lay = Layout(patterns.generate("sobol", 4, seed=1), 2, (4, 4))
    with pytest.raises(gpu.GpuError, match=gpu.BACKENDS_ENV):
        gpu.interleave(lay, [np.zeros((int(h), int(w), 4), np.float32) for w, h in lay.grids.sizes])
    assert main(["info"]) == 0
    assert "GPU adapters: none (no GPU adapter found" in capsys.readouterr().out
    monkeypatch.setenv(gpu.BACKENDS_ENV, "vulcan")
    with pytest.raises(UsageError, match="vulcan"):
        gpu.adapters()


def test_backend_names():
    assert gpu.check_backend(" Cpu ") == "cpu"
    with pytest.raises(UsageError, match="cpu, gpu"):
        gpu.check_backend("cuda")


def test_info_command_json():
    r = subprocess.run([sys.executable, "-m", "gridweave", "info", "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["cpu_threads"] >= 1 and info["version"]
    assert (len(info["adapters"]) > 0) == HAVE_GPU
