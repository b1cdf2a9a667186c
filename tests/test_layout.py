"""Layouts: samples in their pixels, union of grids = tiled basis, counts, methods."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gridweave import Layout, patterns
from gridweave.errors import UsageError


def direct_counts(pts, tile, size):
    tx, ty = tile
    w, h = size
    c = np.zeros((h, w), int)
    for x0, y0 in pts[:, :2]:
        for b in range(int(h / ty) + 2):
            for a in range(int(w / tx) + 2):
                x, y = x0 * tx + a * tx, y0 * ty + b * ty
                if x < w and y < h:
                    c[int(y), int(x)] += 1
    return c


@pytest.mark.parametrize("tile", [(1.5, 1.5), (2.5, 1.0), (2.0, 2.0), (3.3, 0.7)])
def test_counts_match_direct_counting(tile):
    pts = patterns.generate("blue-noise", 20, seed=1)
    lay = Layout(pts, tile, (17, 9))
    assert np.array_equal(lay.counts(), direct_counts(pts, tile, (17, 9)))
    assert lay.counts().sum() == lay.sample_count


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 30), tx=st.floats(0.4, 4.0), ty=st.floats(0.4, 4.0),
       w=st.integers(1, 20), h=st.integers(1, 20), seed=st.integers(0, 10_000))
def test_samples_lie_in_their_pixels_and_union_is_tiled_basis(n, tx, ty, w, h, seed):
    pts = patterns.generate("random", n, seed=seed)
    lay = Layout(pts, (tx, ty), (w, h))
    s = lay.samples()
    assert np.all(np.floor(s.positions).astype(int) == s.pixels)
    # each sample is basis point `grid` plus an integer number of tiles
    rel = (s.positions - pts[s.grid] * [tx, ty]) / [tx, ty]
    assert np.allclose(rel, np.rint(rel), atol=1e-9)
    assert len(s.positions) == direct_counts(pts, (tx, ty), (w, h)).sum() == lay.sample_count


def test_unit_tile_is_the_accumulation_buffer():
    lay = Layout.for_method("accumulation", 4, pattern="jittered", size=(6, 5), seed=2)
    s = lay.samples()
    frac = s.positions - s.pixels
    per_pixel = {}
    for (i, j), f in zip(map(tuple, s.pixels), frac, strict=True):
        per_pixel.setdefault((i, j), []).append(tuple(np.round(f, 9)))
    first = sorted(per_pixel[(0, 0)])
    assert all(sorted(v) == first for v in per_pixel.values())
    assert len(per_pixel) == 30


def test_methods_at_equal_spp():
    for method in ("accumulation", "interleaved", "independent"):
        lay = Layout.for_method(method, 4, tile=2, size=(16, 16), seed=1)
        assert lay.sample_count == 16 * 16 * 4
    ind = Layout.for_method("independent", 4, size=(8, 8))
    assert ind.per_pixel and len(ind.grids) == 0


def test_grids_are_regular_with_the_tile_spacing():
    lay = Layout("jittered", tile=(2.5, 1.5), size=(10, 6), n=6, seed=0)
    g = lay.grids
    assert g.spacing == (2.5, 1.5)
    assert np.allclose(g.offsets, lay.pattern * [2.5, 1.5])
    assert np.all(g.sizes == np.stack([np.ceil((10 - g.offsets[:, 0]) / 2.5),
                                       np.ceil((6 - g.offsets[:, 1]) / 1.5)], axis=1))


@pytest.mark.parametrize("kwargs", [
    {"tile": 0}, {"tile": -1}, {"tile": float("nan")}, {"size": (0, 4)}, {"size": "10"},
    {"size": (100_000, 100_000)},
])
def test_bad_layouts(kwargs):
    args = {"pattern": "random", "n": 4, "tile": 2, "size": (8, 8)}
    args.update(kwargs)
    with pytest.raises(UsageError):
        Layout(args.pop("pattern"), n=args.pop("n"), **args)
