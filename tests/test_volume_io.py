"""Volume loaders: real data in ../shared/data/volumes (skipped when absent) and small files written
by independent writers (pynrrd, nibabel, NumPy) or by hand, including broken ones."""

import gzip
from pathlib import Path

import nibabel
import nrrd
import numpy as np
import pytest

from gridweave import volume as gv
from gridweave.errors import FormatError, UsageError
from gridweave.io import volumes

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "volumes"
needs_data = pytest.mark.skipif(not DATA.is_dir(), reason="../shared/data/volumes is absent")

# (file, dims (nx, ny, nz), stored type, spacing, value range) from the folder's README
REAL = [
    ("CThead.nhdr", (256, 256, 113), "uint16 big-endian", (1.0, 1.0, 2.0), (0, 3272)),
    ("headsq.nrrd", (64, 64, 93), "int16 little-endian", (3.2, 3.2, 1.5), (0, 3926)),
    ("lidc2_chest.nrrd", (256, 256, 133), "uint8", (1.40625, 1.40625, 2.5), None),
    ("FLAIR.nii.gz", (124, 160, 140), "uint8", (1.0, 1.0, 1.0), None),
    ("stent.npz", (128, 128, 256), "int16 little-endian", (1.0, 1.0, 1.0), (0, 2000)),
    ("nucleon_41x41x41_uint8.raw", (41, 41, 41), "uint8", (1.0, 1.0, 1.0), None),
]


@needs_data
@pytest.mark.parametrize(("name", "dims", "dtype", "spacing", "vrange"), REAL)
def test_real_volumes_load(name, dims, dtype, spacing, vrange):
    v = gv.load_volume(DATA / name)
    assert v.dims == dims
    assert v.source_dtype == dtype
    assert v.spacing == pytest.approx(spacing)
    # the voxels stay in their stored type (native byte order); the window spans the data
    assert v.data.dtype == np.dtype(dtype.split()[0]) and v.data.flags.c_contiguous
    assert v.window == (v.data.min(), v.data.max())
    n = v.normalised()
    assert n.min() == 0.0 and n.max() == 1.0
    if vrange is not None:
        assert v.value_range == vrange


def _roughness(a):
    """Mean absolute difference of x-neighbours over the standard deviation."""
    a = a.astype(np.float64)
    return float(np.abs(np.diff(a, axis=2)).mean() / a.std())


@needs_data
def test_cthead_byte_order_gives_a_ct_histogram_not_noise():
    arr, sp, meta = volumes.load_nrrd(DATA / "CThead.nhdr")
    assert arr.dtype == np.uint16 and meta["endian"] == "big"
    # a CT histogram: 0..3272 (12-bit), air (near 0) is the largest class, soft tissue a peak
    assert arr.max() == 3272
    assert np.mean(arr < 100) > 0.4
    h, _ = np.histogram(arr, bins=32, range=(0, 3300))
    assert h[8:14].sum() > 0.1 * arr.size  # soft tissue, about 900-1400
    # the same bytes read little-endian are noise: large values everywhere and no spatial coherence
    swapped = arr.byteswap()
    assert swapped.max() > 60000
    # neighbouring voxels differ by ~6 % of the spread in the scan, by ~36 % in the swapped bytes
    # (measured 0.056 and 0.362); a factor of 4 separates them with margin
    assert _roughness(swapped) > 4 * _roughness(arr)


def _write_nrrd_by_hand(path, data, header_extra="", endian="little", encoding="raw", detached=False):
    body = data.astype(data.dtype.newbyteorder("<" if endian == "little" else ">")).tobytes()
    if encoding == "gzip":
        body = gzip.compress(body)
    t = {np.dtype("uint16"): "uint16", np.dtype("int16"): "short", np.dtype("float32"): "float",
         np.dtype("uint8"): "uchar"}[data.dtype]
    nz, ny, nx = data.shape
    head = (f"NRRD0004\n# written by hand\ntype: {t}\ndimension: 3\nsizes: {nx} {ny} {nz}\n"
            f"endian: {endian}\nencoding: {encoding}\nspacings: 0.5 1 2\n{header_extra}")
    if detached:
        raw = path.with_suffix(".raw" + (".gz" if encoding == "gzip" else ""))
        raw.write_bytes(body)
        path.write_text(head + f"data file: {raw.name}\n")
    else:
        path.write_bytes(head.encode() + b"\n" + body)
    return path


@pytest.mark.parametrize("endian", ["little", "big"])
@pytest.mark.parametrize("encoding", ["raw", "gzip"])
@pytest.mark.parametrize("detached", [False, True])
def test_nrrd_variants_roundtrip(tmp_path, endian, encoding, detached):
    data = np.arange(4 * 3 * 5, dtype=np.uint16).reshape(4, 3, 5) * 1000
    p = _write_nrrd_by_hand(tmp_path / ("v.nhdr" if detached else "v.nrrd"), data, endian=endian,
                            encoding=encoding, detached=detached)
    arr, sp, _ = volumes.load_nrrd(p)
    assert np.array_equal(arr, data)
    assert sp == (0.5, 1.0, 2.0)
    v = gv.load_volume(p)
    assert v.dims == (5, 3, 4)
    assert v.data.dtype == np.uint16 and np.array_equal(v.data, data)  # stored, not converted
    assert np.allclose(v.normalised(), data / data.max())


def test_nrrd_written_by_pynrrd(tmp_path):
    rng = np.random.default_rng(1)
    data = rng.integers(-500, 3000, size=(6, 7, 8)).astype(np.int16)  # (x, y, z) in pynrrd's order
    p = tmp_path / "p.nrrd"
    nrrd.write(str(p), data, {"encoding": "gzip", "endian": "big", "space directions": np.diag([0.7, 0.8, 2.5]),
                              "space": "left-posterior-superior"})
    arr, sp, _ = volumes.load_nrrd(p)
    assert np.array_equal(arr, data.transpose(2, 1, 0))
    assert sp == pytest.approx((0.7, 0.8, 2.5))


def test_nrrd_errors(tmp_path):
    data = np.arange(2 * 3 * 4, dtype=np.int16).reshape(2, 3, 4)
    p = _write_nrrd_by_hand(tmp_path / "a.nrrd", data)
    full = p.read_bytes()
    p.write_bytes(full[:-5])
    with pytest.raises(FormatError, match="truncated"):
        gv.load_volume(p)
    p.write_bytes(full + b"\0\0")
    with pytest.raises(FormatError, match="disagree"):
        gv.load_volume(p)
    g = _write_nrrd_by_hand(tmp_path / "g.nrrd", data, encoding="gzip")
    g.write_bytes(g.read_bytes()[:-12])
    with pytest.raises(FormatError):
        gv.load_volume(g)
    u = tmp_path / "u.nrrd"
    u.write_bytes(full.replace(b"type: short", b"type: quaternion"))
    with pytest.raises(FormatError, match="unknown NRRD type"):
        gv.load_volume(u)
    s = tmp_path / "s.nrrd"
    s.write_bytes(full.replace(b"sizes: 4 3 2", b"sizes: 4 3 3"))
    with pytest.raises(FormatError, match="truncated"):
        gv.load_volume(s)
    e = tmp_path / "e.nrrd"
    e.write_bytes(full.replace(b"endian: little\n", b""))
    with pytest.raises(FormatError, match="endian"):
        gv.load_volume(e)
    d = _write_nrrd_by_hand(tmp_path / "d.nhdr", data, detached=True)
    d.with_suffix(".raw").unlink()
    with pytest.raises(FormatError, match="does not exist"):
        gv.load_volume(d)
    n = tmp_path / "n.nrrd"
    n.write_bytes(b"P5 not a nrrd\n")
    with pytest.raises(FormatError, match="not a NRRD"):
        gv.load_volume(n)


def test_nan_voxels_are_refused_or_zeroed(tmp_path):
    data = np.linspace(0, 2, 2 * 3 * 4, dtype=np.float32).reshape(2, 3, 4)
    data[1, 2, 3] = np.nan
    p = _write_nrrd_by_hand(tmp_path / "f.nrrd", data)
    with pytest.raises(FormatError, match="1 voxels are NaN"):
        gv.load_volume(p)
    v = gv.load_volume(p, nan="zero")
    assert v.data.dtype == np.float32 and v.data[1, 2, 3] == v.window[0] == 0.0
    assert v.normalised().max() == 1.0
    assert v.value_range == (0.0, pytest.approx(2 * 22 / 23))


@pytest.mark.parametrize("big", [False, True])
@pytest.mark.parametrize("gz", [False, True])
def test_nifti_written_by_nibabel(tmp_path, big, gz):
    rng = np.random.default_rng(2)
    data = rng.integers(0, 1000, size=(5, 6, 7)).astype(np.int16)  # (x, y, z)
    img = nibabel.Nifti1Image(data, np.diag([0.9, 1.1, 3.0, 1.0]))
    if big:
        img = nibabel.Nifti1Image(data.astype(">i2"), img.affine, img.header.as_byteswapped(">"))
    img.header.set_zooms((0.9, 1.1, 3.0))
    p = tmp_path / ("a.nii.gz" if gz else "a.nii")
    nibabel.save(img, str(p))
    arr, sp, meta = volumes.load_nifti(p)
    assert np.array_equal(arr, data.transpose(2, 1, 0))
    assert sp == pytest.approx((0.9, 1.1, 3.0))
    assert meta["dtype"] == ("int16 big-endian" if big else "int16 little-endian")


def test_nifti_scaling_and_errors(tmp_path):
    data = np.arange(2 * 2 * 3, dtype=np.uint8).reshape(3, 2, 2).transpose(2, 1, 0)
    img = nibabel.Nifti1Image(data, np.eye(4))
    img.header.set_slope_inter(2.0, -1.0)
    p = tmp_path / "s.nii"
    nibabel.save(img, str(p))
    arr, _, _ = volumes.load_nifti(p)
    assert np.allclose(arr, np.asarray(nibabel.load(str(p)).dataobj).transpose(2, 1, 0) * 1.0)
    assert arr.max() == 2 * 11 - 1
    full = p.read_bytes()
    p.write_bytes(full[:-3])
    with pytest.raises(FormatError, match="truncated"):
        gv.load_volume(p)
    p.write_bytes(b"\0" * 400)
    with pytest.raises(FormatError, match="NIfTI"):
        gv.load_volume(p)


def test_raw_and_numpy(tmp_path):
    data = np.arange(3 * 4 * 5, dtype=np.uint16).reshape(3, 4, 5)
    p = tmp_path / "v.raw"
    p.write_bytes(data.astype(">u2").tobytes())
    v = gv.load_volume(p, dims=(5, 4, 3), dtype="uint16", byte_order="big")
    assert v.data.dtype == np.uint16 and np.array_equal(v.data, data)
    assert np.allclose(v.normalised(), data / data.max())
    with pytest.raises(FormatError, match="bytes of data"):
        gv.load_volume(p, dims=(5, 4, 4), dtype="uint16")
    with pytest.raises(UsageError, match="needs dims"):
        gv.load_volume(p)
    with pytest.raises(UsageError, match="unknown raw type"):
        gv.load_volume(p, dims=(5, 4, 3), dtype="complex64")
    named = tmp_path / "thing_5x4x3_uint16.raw"
    named.write_bytes(data.astype("<u2").tobytes())
    assert np.array_equal(gv.load_volume(named).data, gv.load_volume(p, dims=(5, 4, 3), dtype="uint16",
                                                                      byte_order="big").data)
    np.save(tmp_path / "a.npy", data)
    np.savez(tmp_path / "b.npz", vol=data, other=data)
    assert gv.load_volume(tmp_path / "a.npy").dims == (5, 4, 3)
    assert gv.load_volume(tmp_path / "b.npz", key="vol", window=(0, 30)).normalised().max() == 1.0
    with pytest.raises(UsageError, match="key"):
        gv.load_volume(tmp_path / "b.npz")
    np.save(tmp_path / "c.npy", np.zeros((3, 3)))
    with pytest.raises(FormatError, match="3-D"):
        gv.load_volume(tmp_path / "c.npy")


def test_volume_values_are_read_only_without_freezing_the_callers_array():
    a = np.random.default_rng(3).random((4, 5, 6)).astype(np.float32)
    v = gv.Volume(a)
    with pytest.raises(ValueError):
        v.data[0, 0, 0] = 1.0
    a[0, 0, 0] = 0.5  # the caller's array is still writable
    assert v.block_ranges().shape == (1, 2)


def test_stored_types_pass_through_and_others_convert_once():
    rng = np.random.default_rng(5)
    for dt in (np.uint8, np.uint16, np.int16, np.float32):
        a = rng.integers(0, 200, (3, 4, 5)).astype(dt)
        v = gv.Volume.from_array(a)
        assert v.data.dtype == dt and np.array_equal(v.data, a) and v.window == (a.min(), a.max())
        assert v.nbytes == a.nbytes
    big = gv.Volume.from_array(np.zeros((2, 2, 2), ">u2") + 7, window=(0, 14))  # big-endian: native order
    assert big.data.dtype == np.dtype("=u2") and big.normalised().ravel().tolist() == [0.5] * 8
    assert gv.Volume.from_array(np.arange(8, dtype=np.int8).reshape(2, 2, 2) - 4).data.dtype == np.int16
    f64 = np.linspace(-2.0, 6.0, 24).reshape(2, 3, 4)
    v = gv.Volume.from_array(f64)
    assert v.data.dtype == np.float32 and np.array_equal(v.data, f64.astype(np.float32))
    img = gv.render_volume(v, tf="phantom", planes=8, size=(8, 8))
    assert img.shape == (8, 8, 4)
    huge = np.full((2, 2, 2), -3e38, np.float32)
    huge[1] = 3e38  # differences overflow float32: normalised once instead
    v = gv.Volume.from_array(huge)
    assert v.window == (0.0, 1.0) and v.meta["window"] == [pytest.approx(-3e38), pytest.approx(3e38)]
    assert v.data.ravel().tolist() == [0.0] * 4 + [1.0] * 4
    for bad in (np.zeros((2, 2, 2), bool), np.zeros((2, 2, 2), np.complex64)):
        with pytest.raises(FormatError, match="integers or floats"):
            gv.Volume.from_array(bad)
        with pytest.raises(FormatError, match="integers or floats"):
            gv.Volume(bad)
    with pytest.raises(UsageError, match="3-D"):
        gv.Volume.from_array(np.zeros((2, 2), np.uint16))
    nan = np.zeros((2, 2, 2), np.float32)
    nan[1, 0, 1] = np.nan
    with pytest.raises(FormatError, match=r"voxel \(1, 0, 1\) is NaN"):
        gv.Volume(nan)  # the native copy is checked once, at construction


def test_the_native_copy_cannot_be_changed_and_follows_assignments():
    v = gv.Volume.from_array(np.arange(27, dtype=np.uint16).reshape(3, 3, 3))
    with pytest.raises(ValueError):
        v.data.flags.writeable = True  # NumPy refuses: the base has no writable buffer
    with pytest.raises(ValueError):
        np.copyto(v.data, 0)
    before = gv.render_volume(v, tf="phantom", planes=16, size=(8, 8))
    v.window = (0.0, 13.0)  # a new window: a new copy and new block ranges
    assert v.block_ranges().tolist() == [[0.0, 26.0]]
    after = gv.render_volume(v, tf="phantom", planes=16, size=(8, 8))
    assert not np.array_equal(before, after)
    import pickle

    w = pickle.loads(pickle.dumps(v))  # what a Dask worker gets: the values, copied once more
    assert w.data.dtype == np.uint16 and np.array_equal(w.data, v.data) and w.window == v.window
    assert np.array_equal(gv.render_volume(w, tf="phantom", planes=16, size=(8, 8)), after)
    v.data = np.full((3, 3, 3), 26, np.uint16)
    assert v.data.dtype == np.uint16 and not v.data.flags.writeable and v.block_ranges().tolist() == [[26.0, 26.0]]


def test_window_and_builtins():
    v = gv.Volume.from_array(np.arange(8, dtype=np.int16).reshape(2, 2, 2) * 100, window=(100, 500))
    assert v.data.dtype == np.int16 and v.window == (100, 500)
    assert v.normalised().ravel().tolist() == pytest.approx([0, 0, 0.25, 0.5, 0.75, 1, 1, 1])
    with pytest.raises(UsageError):
        gv.Volume.from_array(np.zeros((2, 2, 2)), window=(5, 1))
    assert gv.load_volume("mlobb:21").dims == (21, 21, 21)
    assert gv.load_volume("phantom:32").tf == "phantom"
    with pytest.raises(UsageError):
        gv.load_volume("mlobb:1")
    with pytest.raises(FileNotFoundError):
        gv.load_volume("no-such-file.nrrd")


def test_the_read_only_view_stays_read_only_through_other_views():
    v = gv.Volume.from_array(np.arange(27, dtype=np.int16).reshape(3, 3, 3) - 13)
    for view in (np.asarray(v.data), np.frombuffer(v.data, np.uint8), v.data.view(np.uint16),
                 np.ndarray(v.data.shape, v.data.dtype, buffer=v.data),
                 np.lib.stride_tricks.as_strided(v.data, writeable=True)):
        with pytest.raises(ValueError, match="read-only"):
            view[(0,) * view.ndim] = 1
    assert v.data.min() == -13 and v.block_ranges().tolist() == [[-13.0, 13.0]]


def test_a_window_of_one_value_is_refused_unless_nothing_lies_above_it():
    v = gv.Volume.from_array(np.arange(27, dtype=np.uint16).reshape(3, 3, 3))
    with pytest.raises(UsageError, match="high end must exceed"):
        v.window = (10.0, 10.0)  # values above would render, normalised() says 0 everywhere
    const = gv.Volume.from_array(np.full((2, 3, 4), 7, np.uint16))
    assert const.window == (7.0, 7.0) and const.normalised().max() == 0.0
    img = gv.render_volume(const, tf="phantom", planes=8, size=(8, 8))
    zero = gv.render_volume(gv.Volume.from_array(np.zeros((2, 3, 4), np.float32), window=(0, 1)),
                            tf="phantom", planes=8, size=(8, 8))
    assert np.array_equal(img, zero)  # every voxel at the window's low end: the LUT's entry 0


def test_values_float32_cannot_resolve_in_their_window_are_normalised_in_float64():
    # float64 and int32 values far from 0 with a narrow range: as float32 they would collapse
    # onto a few values (float32's spacing at 1e6 is 1/16, at 2e9 it is 256)
    for a in (1e6 + np.linspace(0.0, 1e-3, 27).reshape(3, 3, 3),
              (2_000_000_000 + np.arange(27, dtype=np.int64) * 3).astype(np.int32).reshape(3, 3, 3)):
        v = gv.Volume.from_array(a)
        lo, hi = float(a.min()), float(a.max())
        assert v.window == (0.0, 1.0) and v.meta["window"] == [lo, hi]
        want = (a.astype(np.float64) - lo) / (hi - lo)
        assert np.abs(v.normalised() - want).max() < 1e-6  # float32 rounding of [0, 1] only
    # in range, a wide type stays in float32 as it is
    small = np.arange(27, dtype=np.int32).reshape(3, 3, 3) * 37
    v = gv.Volume.from_array(small)
    assert v.data.dtype == np.float32 and np.array_equal(v.data, small) and v.window == (0.0, 962.0)
