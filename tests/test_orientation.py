"""Volumes in their true orientation, checked against nibabel (``as_closest_canonical``) and
pynrrd on generated files in all 48 axis orientations, and the NIfTI/NRRD variants."""

import itertools
import struct

import numpy as np
import pytest

import gridweave
from gridweave.io import orientation

nib = pytest.importorskip("nibabel")
nrrd = pytest.importorskip("nrrd")

SHAPE = (4, 5, 6)  # (i, j, k)
ORIENTATIONS = [(perm, signs) for perm in itertools.permutations(range(3))
                for signs in itertools.product((1, -1), repeat=3)]


def _affine(perm, signs, tilt=0.08):
    """Voxel axis v points along world axis perm[v] with sign signs[v], zoomed, a little tilted."""
    m = np.zeros((3, 3))
    for v, (w, s) in enumerate(zip(perm, signs, strict=True)):
        m[w, v] = s * (1.0 + 0.5 * v)
    c, s = np.cos(tilt), np.sin(tilt)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])  # small enough to keep the closest axes
    aff = np.eye(4)
    aff[:3, :3] = rot @ m
    aff[:3, 3] = (-10.0, 20.5, 3.25)
    return aff


def _data(seed):
    return np.random.default_rng(seed).integers(0, 256, SHAPE).astype(np.uint8)


def _check(vol, ref_img, atol=1e-5):
    """``vol`` (loaded by gridweave) against nibabel's closest canonical form of ``ref_img``."""
    ref = nib.as_closest_canonical(ref_img)
    # the stored values, unconverted, permuted and flipped into the canonical frame
    want = np.asarray(ref.dataobj)
    assert vol.data.dtype == want.dtype
    np.testing.assert_array_equal(vol.data.transpose(2, 1, 0), want)
    np.testing.assert_allclose(vol.meta["canonical_affine"], ref.affine, atol=atol)
    np.testing.assert_allclose(vol.spacing, ref.header.get_zooms()[:3], rtol=1e-5)
    assert vol.meta["axcodes"] == "".join(nib.aff2axcodes(ref_img.affine))


@pytest.mark.parametrize("form", ["sform", "qform"])
def test_nifti_in_all_48_orientations_matches_nibabel(tmp_path, form):
    for n, (perm, signs) in enumerate(ORIENTATIONS):
        aff = _affine(perm, signs)
        img = nib.Nifti1Image(_data(n), aff)
        if form == "qform":  # nibabel falls back to the qform when the sform code is 0
            img.set_sform(np.diag([9.0, 9.0, 9.0, 1.0]), code=0)
            img.set_qform(aff, code=1)
        path = tmp_path / f"o{n}.nii"
        nib.save(img, path)
        vol = gridweave.load_volume(path, window=(0, 255))
        assert vol.meta["affine_source"] == form
        # a qform is a float32 quaternion: near 180-degree turns its first component
        # a = sqrt(1 - b^2 - c^2 - d^2) magnifies float32 rounding (1e-7) to about sqrt(1e-7)
        _check(vol, nib.load(path), atol=1e-5 if form == "sform" else 1e-3)


def test_nrrd_in_all_48_orientations_matches_nibabel(tmp_path):
    lps = np.diag([-1.0, -1.0, 1.0, 1.0])
    for n, (perm, signs) in enumerate(ORIENTATIONS):
        ras = _affine(perm, signs)
        world = lps @ ras  # the same placement in the NRRD's left-posterior-superior space
        header = {"space": "left-posterior-superior", "space directions": world[:3, :3].T,
                  "space origin": world[:3, 3], "encoding": "raw"}
        path = tmp_path / f"o{n}.nrrd"
        nrrd.write(str(path), _data(n), header)  # pynrrd: the array in (i, j, k) order
        vol = gridweave.load_volume(path, window=(0, 255))
        _check(vol, nib.Nifti1Image(_data(n), ras))


def test_volume_without_orientation_keeps_its_axes():
    vol = gridweave.load_volume("mlobb")
    assert "axcodes" not in vol.meta or vol.meta["axcodes"] == "RAS"
    a = np.arange(2 * 3 * 4, dtype=np.uint8).reshape(2, 3, 4)
    assert np.array_equal(orientation.to_canonical(a, np.diag([1.0, 2.0, 3.0, 1.0]))[0], a)


def test_from_nibabel_agrees_with_the_file_reader(tmp_path):
    img = nib.Nifti1Image(_data(7), _affine((2, 0, 1), (1, -1, 1)))
    nib.save(img, tmp_path / "a.nii.gz")
    a = gridweave.load_volume(tmp_path / "a.nii.gz", window=(0, 255))
    b = gridweave.Volume.from_nibabel(nib.load(tmp_path / "a.nii.gz"), window=(0, 255))
    assert np.array_equal(a.data, b.data) and np.allclose(a.meta["canonical_affine"], b.meta["canonical_affine"])


def test_nifti_pair_nifti2_and_4d(tmp_path):
    data4 = np.stack([_data(s) for s in range(3)], axis=3)
    aff = _affine((1, 0, 2), (-1, 1, 1))
    nib.save(nib.Nifti1Pair(data4, aff), tmp_path / "p.hdr")
    nib.save(nib.Nifti2Image(data4, aff), tmp_path / "v2.nii")
    for name in ("p.hdr", "p.img", "v2.nii"):
        with pytest.raises(gridweave.UsageError, match="holds 3 volumes"):
            gridweave.load_volume(tmp_path / name)
        vol = gridweave.load_volume(tmp_path / name, window=(0, 255), volume_index=2)
        _check(vol, nib.Nifti1Image(data4[..., 2], aff))
        assert vol.meta["format"] == ("nifti-2" if name == "v2.nii" else "nifti-1")
    with pytest.raises(gridweave.UsageError, match="out of range"):
        gridweave.load_volume(tmp_path / "v2.nii", volume_index=3)


@pytest.mark.parametrize("slope", [0.0, float("nan")])
def test_zero_or_nan_slope_means_no_scaling(tmp_path, slope):
    img = nib.Nifti1Image(_data(1), np.eye(4))
    nib.save(img, tmp_path / "s.nii")
    raw = bytearray((tmp_path / "s.nii").read_bytes())
    struct.pack_into("<2f", raw, 112, slope, 5.0)
    (tmp_path / "s.nii").write_bytes(bytes(raw))
    vol = gridweave.load_volume(tmp_path / "s.nii")
    assert vol.value_range == (float(_data(1).min()), float(_data(1).max()))  # no NaN, no offset
    ref = nib.load(tmp_path / "s.nii")
    assert np.array_equal(np.asanyarray(ref.dataobj), _data(1))  # nibabel reads it the same way


@pytest.mark.parametrize("style", ["LIST", "printf"])
def test_nrrd_with_a_list_of_data_files(tmp_path, style):
    data = _data(4)  # (i, j, k): one file per k slice
    for k in range(SHAPE[2]):
        (tmp_path / f"slice{k + 1:02d}.raw").write_bytes(np.ascontiguousarray(data[:, :, k].T).tobytes())
    files = "LIST 2\n" + "".join(f"slice{k + 1:02d}.raw\n" for k in range(SHAPE[2])) if style == "LIST" \
        else f"slice%02d.raw 1 {SHAPE[2]} 1 2\n"
    (tmp_path / "v.nhdr").write_text(
        f"NRRD0004\ntype: uint8\ndimension: 3\nsizes: {SHAPE[0]} {SHAPE[1]} {SHAPE[2]}\nencoding: raw\n"
        f"data file: {files}")
    vol = gridweave.load_volume(tmp_path / "v.nhdr", window=(0, 255))
    assert vol.data.dtype == np.uint8
    np.testing.assert_array_equal(vol.data.transpose(2, 1, 0), data)
    np.testing.assert_array_equal(vol.normalised().transpose(2, 1, 0), data.astype(np.float32) / np.float32(255))
    (tmp_path / f"slice{SHAPE[2]:02d}.raw").write_bytes(b"\0")
    with pytest.raises(gridweave.FormatError, match="truncated"):
        gridweave.load_volume(tmp_path / "v.nhdr")


def test_anatomical_words_are_directions_in_the_canonical_frame():
    assert orientation.direction("anterior") == (0.0, 1.0, 0.0)
    assert orientation.direction("Left + superior") == (-1.0, 0.0, 1.0)
    with pytest.raises(gridweave.UsageError, match="unknown direction"):
        orientation.direction("north")
    with pytest.raises(gridweave.UsageError, match="non-zero"):
        orientation.direction("left+right")
    vol = gridweave.load_volume("mlobb:17")
    a = gridweave.render_volume(vol, planes=8, size=(8, 8), view="anterior", up="superior")
    b = gridweave.render_volume(vol, planes=8, size=(8, 8), view=(0, 1, 0), up=(0, 0, 1))
    assert np.array_equal(a, b)
