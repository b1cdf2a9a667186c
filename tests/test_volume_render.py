"""Volume rendering from Python: the API, the interleaving claims on Marschner–Lobb and on the CT
head, the ``gridweave volume`` command and figures 5 and 6."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import gridweave
from gridweave import volume as gv
from gridweave.errors import FormatError, UsageError
from gridweave.metrics import compare

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "volumes"


def run(*args):
    return subprocess.run([sys.executable, "-m", "gridweave.cli", *args], capture_output=True, text=True)


def test_render_volume_api():
    img = gridweave.render_volume("mlobb", planes=20, size=(48, 32))
    assert img.shape == (32, 48, 4) and img.dtype == np.float32
    assert np.all(img >= 0) and np.all(img[..., 3] <= 1)
    # premultiplied: no colour above the opacity for a preset whose colours are at most 1
    assert np.all(img[..., :3] <= img[..., 3:] + 1e-6)
    vol = gridweave.load_volume("phantom:32")
    a = gridweave.render_volume(vol, planes=30, method="raymarch", size="32x32", view=(1, 0, 0.2))
    b = gridweave.render_volume(vol, planes=30, method="raymarch", size="32x32", view=(1, 0, 0.2))
    assert np.array_equal(a, b)  # deterministic
    p = gridweave.render_volume(vol, planes=30, size=(32, 32), projection="perspective:40")
    assert p[..., 3].max() > 0


def test_opacity_correction_makes_a_homogeneous_block_independent_of_planes():
    vol = gv.Volume.from_array(np.ones((9, 9, 9), np.float32), window=(0, 1))
    tf = np.array([[0, 1, 1, 1, 0.05]], np.float32)
    alphas = [gv.render_volume(vol, tf=tf, planes=p, method="slices", size=(16, 16), view=(0, 0, 1))[8, 8, 3]
              for p in (3, 20, 200)]
    # exp(-sigma L) with sigma = -ln(0.95) per voxel and L = 8 voxels: 1 - 0.95^8
    assert np.allclose(alphas, 1 - 0.95**8, atol=1e-5)


def test_render_errors(tmp_path):
    with pytest.raises(UsageError):
        gv.render_volume("mlobb", planes=0, size=(8, 8))
    with pytest.raises(UsageError):
        gv.render_volume("mlobb", method="splat", size=(8, 8))
    with pytest.raises(UsageError):
        gv.render_volume("mlobb", size=(0, 8))
    with pytest.raises(UsageError):
        gv.render_volume("mlobb", size=(8, 8), view=(0, 0, 0))
    with pytest.raises(UsageError):
        gv.render_volume("mlobb", size=(8, 8), tile=0)
    with pytest.raises(UsageError):
        gv.render_volume("mlobb", size=(8, 8), tf="no-such-preset")
    bad = tmp_path / "tf.txt"
    bad.write_text("0 1 1 1 0.5\n0.5 1 1\n")
    with pytest.raises(FormatError):
        gv.render_volume("mlobb", size=(8, 8), tf=bad)
    bad.write_text("0.5 1 1 1 0.5\n0.2 1 1 1 0.5\n")
    with pytest.raises(FormatError, match="increase"):
        gv.render_volume("mlobb", size=(8, 8), tf=bad)
    good = tmp_path / "tf2.txt"
    good.write_text("# value r g b alpha\n0 0 0 0 0\n0.5 1 0.5 0.2 0.3\n1 1 1 1 0\n")
    assert gv.render_volume("mlobb", size=(8, 8), tf=good, planes=10).shape == (8, 8, 4)


def _orderings(vol, size, view, up=None, planes=60, reference_planes=2048):
    ref = gv.render_volume(vol, planes=reference_planes, method="slices", size=(size, size), view=view, up=up)
    plain = compare(gv.render_volume(vol, planes=planes, method="slices", size=(size, size), view=view, up=up), ref)
    il = compare(gv.render_volume(vol, planes=planes, method="interleaved", tile=2, size=(size, size), view=view,
                                 up=up), ref)
    print(f"\n{vol.name} {view} {size}px P={planes}: plain visible_rmse {plain['visible_rmse']:.5f} "
          f"flip {plain['flip']:.5f} | interleaved {il['visible_rmse']:.5f} flip {il['flip']:.5f}")
    return plain, il


@pytest.mark.parametrize(("view", "size"), [((0.0, -1.0, 0.0), 128), ((0.3, -1.0, 0.4), 256)])
def test_interleaving_removes_wood_grain_on_marschner_lobb(view, size):
    # deterministic renders (fixed seed 0); the wood grain of plain slicing is a low-frequency
    # structure that survives the eye's low-pass, interleaving turns it into tile-frequency noise
    plain, il = _orderings(gv.load_volume("mlobb"), size, view)
    assert il["visible_rmse"] < plain["visible_rmse"]
    assert il["flip"] < plain["flip"]
    # and the structure is gone: adjacent pixels' errors are no longer correlated
    assert abs(il["neighbor_corr"]) < plain["neighbor_corr"]


@pytest.mark.skipif(not DATA.is_dir(), reason="../shared/data/volumes is absent")
@pytest.mark.parametrize("view", [(0.0, -1.0, 0.0), (1.0, 0.0, 0.0)])
def test_interleaving_removes_wood_grain_on_the_ct_head(view):
    vol = gv.load_volume(DATA / "CThead.nhdr")
    plain, il = _orderings(vol, 128, view, up=(0, 0, -1), reference_planes=1024)
    assert il["visible_rmse"] < plain["visible_rmse"]
    assert il["flip"] < plain["flip"]


def test_volume_command(tmp_path):
    out, met = tmp_path / "ml.png", tmp_path / "ml.json"
    r = run("volume", "mlobb", "--planes", "30", "--size", "48x48", "--method", "interleaved", "--tile", "2",
            "--view", "0.3,-1,0.4", "-o", str(out), "--metrics", str(met), "--reference-planes", "256", "--quiet")
    assert r.returncode == 0, r.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    m = json.loads(met.read_text())
    assert {"rmse", "psnr", "flip", "visible_rmse", "neighbor_corr"} <= set(m)
    assert m["planes"] == 30 and m["reference_planes"] == 256
    npy = tmp_path / "x.npy"
    assert run("volume", "phantom:24", "--size", "16x16", "--method", "raymarch", "-o", str(npy)).returncode == 0
    assert np.load(npy).shape == (16, 16, 4)


@pytest.mark.parametrize("args", [
    ["mlobb", "--planes", "0"], ["mlobb", "--size", "12"], ["mlobb", "--view", "1,2"],
    ["mlobb", "--tile", "-1"], ["mlobb", "--tf", "nope"], ["mlobb", "--method", "splat"],
])
def test_volume_command_usage_errors(tmp_path, args):
    out = tmp_path / "o.png"
    r = run("volume", *args, "-o", str(out))
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and "error" in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_volume_command_failures(tmp_path):
    bad = tmp_path / "b.nrrd"
    bad.write_bytes(b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\n" + b"\0" * 10)
    out = tmp_path / "o.png"
    r = run("volume", str(bad), "-o", str(out))
    assert r.returncode == 1 and "truncated" in r.stderr
    assert not out.exists()
    r = run("volume", str(tmp_path / "missing.nii"), "-o", str(out))
    assert r.returncode == 1 and not out.exists()


def test_figures_5_and_6(tmp_path):
    from gridweave.figures import fig5, fig6

    r5 = fig5.make(tmp_path, quick=True, size=48, reference_planes=256)
    assert set(r5["float"]["slices"]) >= {"20", "60", "120"}
    assert isinstance(r5["float"]["claim_60_interleaved_beats_120_plain"], bool)
    assert (tmp_path / "fig5.png").exists() and (tmp_path / "fig5.json").exists()
    r6 = fig6.make(tmp_path, quick=True, size=40, inputs=["phantom"])
    assert list(r6["volumes"]) == ["phantom"]
    assert {"slices", "interleaved"} <= set(r6["volumes"]["phantom"])
    assert (tmp_path / "fig6.png").exists()


def _gpu_available():
    from gridweave import gpu

    return gpu.available()


@pytest.mark.skipif(not _gpu_available(), reason="no GPU adapter (lavapipe or a real GPU)")
@pytest.mark.parametrize("method", ["slices", "interleaved", "raymarch"])
def test_gpu_backend_matches_the_cpu(method, tmp_path):
    # The GPU sets its rays up in f32 (the CPU in f64, then f32), so a trilinear value can fall
    # into the neighbouring lookup-table entry (1/4095 apart): single samples then differ by one
    # LUT step, a few pixels by up to ~2e-3, the image's RMSE stays near 1e-5 (measured ≤ 2.1e-5
    # on mlobb and the phantom); the bounds leave a factor of 3-5.
    kw = dict(planes=40, size=(48, 48), method=method, view=(0.3, -1, 0.4))
    for vol in ("mlobb", "phantom:48"):
        cpu = gv.render_volume(vol, **kw)
        gpu = gv.render_volume(vol, backend="gpu", **kw)
        err = gpu - cpu
        assert float(np.sqrt(np.mean(err**2))) < 1e-4
        assert float(np.abs(err).max()) < 5e-3
    out = tmp_path / "g.npy"
    r = run("volume", "mlobb", "--size", "16x16", "--planes", "10", "--method", method, "--backend", "gpu",
            "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert np.load(out).shape == (16, 16, 4)
    with pytest.raises(UsageError):
        gv.render_volume("mlobb", size=(8, 8), backend="gpu", projection="perspective")


def test_the_bench_overheads_from_times_whose_answer_is_known():
    from gridweave.bench.volume import overheads

    # plain slicing costs 2 ms + 0.1 ms a plane; interleaved 0.05 ms (half a plane) more than
    # plain in the same round, offsets 0 exactly as much as plain; every round has its own load,
    # which all its cases share, and one round an outlier in one case
    per_plane, fixed, extra = 1e-4, 2e-3, 5e-5
    loads = [0.0, 3e-4, 1e-4, 9e-4, 2e-4]
    samples = {}
    for p in (30, 60, 120):
        base = [fixed + per_plane * p + load for load in loads]
        inter = [t + extra for t in base]
        inter[3] += 5e-3
        times = {"plain": base, "interleaved": inter, "interleaved_zero": list(base)}
        samples[p] = {k: (v, [2 * t for t in v]) for k, v in times.items()}
    res = overheads(samples)
    assert res["seconds_per_plane"] == pytest.approx(per_plane)
    assert res["cpu_seconds_per_plane"] == pytest.approx(2 * per_plane)
    assert res["fixed_seconds"] == pytest.approx(fixed)
    for row in res["rows"]:
        assert row["plain_s"] == pytest.approx(fixed + per_plane * row["planes"])
        assert row["interleaved_cpu_s"] == pytest.approx(2 * np.median(samples[row["planes"]]["interleaved"][0]))
        for key in ("overhead_planes", "overhead_planes_cpu"):
            assert row[key + "_paired"] == pytest.approx(0.5)
            assert row[key.replace("overhead", "overhead_zero") + "_paired"] == pytest.approx(0.0, abs=1e-9)
        # so do the best wall times and the medians here, the loads being alike for every case
        assert row["overhead_planes"] == pytest.approx(0.5)
        assert row["overhead_planes_cpu"] == pytest.approx(0.5)
    assert res["mean_overhead_planes_cpu_paired"] == pytest.approx(0.5)


def test_the_volume_bench_says_when_it_falls_back_to_the_phantom(monkeypatch, tmp_path):
    import gridweave.bench.volume as bench_volume

    monkeypatch.setattr(bench_volume, "DATA", tmp_path)
    with pytest.warns(UserWarning, match="CThead.nhdr not found"):
        vol, _ = bench_volume._subject(None)
    assert vol.name.startswith("phantom")


def test_the_volume_bench_frames_a_given_file_as_it_frames_its_default(tmp_path):
    import nrrd

    import gridweave.bench.volume as bench_volume
    from gridweave.io.orientation import UNORIENTED

    # a file that does not say how it lies, named like one of the known heads: framed as that head
    rng = np.random.default_rng(0)
    arr = rng.integers(0, 255, (6, 5, 4), dtype=np.uint8)
    path = tmp_path / "CThead.nrrd"
    nrrd.write(str(path), arr)
    vol, cam = bench_volume._subject(str(path))
    assert (cam["view"], cam["up"]) == UNORIENTED["CThead"]
    assert not vol.meta.get("oriented")
    # any other file is seen from -y with its own up; the options replace either
    _, other = bench_volume._subject(gv.Volume.from_array(arr))
    assert other == {"view": (0.0, -1.0, 0.0), "up": None}
    _, given = bench_volume._subject(str(path), {"view": (1.0, 0.0, 0.0), "up": None})
    assert given == {"view": (1.0, 0.0, 0.0), "up": UNORIENTED["CThead"][1]}
