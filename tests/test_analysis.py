"""Spectral and spatial measures against exact, independent references."""

import itertools

import numpy as np
import pytest

from gridweave import Layout, analysis, patterns
from gridweave.errors import UsageError


def test_periodogram_equals_direct_sum():
    pts = patterns.generate("random", 64, seed=3)
    r = 33
    f = analysis.frequencies(r)
    fast = analysis.periodogram(pts, r)
    direct = np.empty((r, r))
    for a, fy in enumerate(f):
        for b, fx in enumerate(f):
            s = sum(np.exp(-2j * np.pi * (fx * x + fy * y)) for x, y in pts)
            direct[a, b] = abs(s) ** 2 / len(pts)
    # 1e-9 relative to the largest power (values near 0 are compared absolutely on that scale)
    np.testing.assert_allclose(fast, direct, rtol=1e-9, atol=1e-9 * direct.max())
    assert fast[(r - 1) // 2, (r - 1) // 2] == pytest.approx(64.0, rel=1e-12)  # DC at the centre


def test_periodogram_axes_rows_are_fy():
    # points varying only in y: power only in the column f_x = 0
    pts = np.column_stack([np.zeros(5), np.arange(5) / 5])
    p = analysis.periodogram(pts, 11)
    c = 5
    assert p[c + 5, c] == pytest.approx(5.0) and p[c, c + 5] == pytest.approx(5.0)
    assert p[c + 1, c] == pytest.approx(0.0, abs=1e-12) and p[c, c + 1] == pytest.approx(5.0)


def test_regular_grid_power_sits_at_grid_frequencies():
    k = 8
    g = (np.arange(k) + 0.5) / k
    pts = np.array(list(itertools.product(g, g)))
    p = analysis.periodogram(pts, 41)
    f = analysis.frequencies(41)
    on = (f[:, None] % k == 0) & (f[None, :] % k == 0)
    assert np.allclose(p[on], k * k)
    assert np.max(p[~on]) < 1e-20


def test_radial_average_of_random_points_is_flat():
    sets = [patterns.generate("random", 256, seed=s) for s in range(8)]
    rad = analysis.radial(analysis.averaged_periodogram(sets, 65))
    # E[P] = 1 off DC for uniform random points; each annulus averages >= 8 frequencies x 8 sets
    # of exponential-like values (sd 1), so 5 sigma is about 5 / sqrt(64) = 0.63.
    assert np.all(np.abs(rad.power[rad.count >= 8] - 1) < 0.63)


def _integrate_local_disc(pts, anchor_nearest):
    """Exact integral over [0,1]^d of (vol(J(x)) - #(J(x))/N)^2 where J(x) is the box from x to
    its anchor (the origin, or the nearest corner): piecewise by the cells of the points'
    coordinates (and 1/2), where the count and the anchor are constant and vol is a product of
    linear functions."""
    n, d = pts.shape
    cuts = []
    for k in range(d):
        c = set(pts[:, k].tolist()) | {0.0, 1.0}
        if anchor_nearest:
            c.add(0.5)
        cuts.append(sorted(c))
    total = 0.0
    for cell in itertools.product(*[range(len(c) - 1) for c in cuts]):
        lo = np.array([cuts[k][i] for k, i in enumerate(cell)])
        hi = np.array([cuts[k][i + 1] for k, i in enumerate(cell)])
        mid = (lo + hi) / 2
        a = np.where(mid < 0.5, 0.0, 1.0) if anchor_nearest else np.zeros(d)
        inside = np.all(np.where(a == 0, pts < mid, pts > mid), axis=1)
        c = inside.sum() / n
        # integral of prod |x_k - a_k| and of prod |x_k - a_k|^2 over the cell
        i1 = np.prod([abs((h - ak) ** 2 - (l_ - ak) ** 2) / 2 for l_, h, ak in zip(lo, hi, a, strict=True)])
        i2 = np.prod([abs((h - ak) ** 3 - (l_ - ak) ** 3) / 3 for l_, h, ak in zip(lo, hi, a, strict=True)])
        vol = np.prod(hi - lo)
        total += c * c * vol - 2 * c * i1 + i2
    return total


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_l2_star_equals_brute_force(seed):
    pts = np.random.default_rng(seed).random((6, 2))
    assert analysis.l2_star(pts) ** 2 == pytest.approx(_integrate_local_disc(pts, False), rel=1e-10)
    pts3 = np.random.default_rng(seed).random((4, 3))
    assert analysis.l2_star(pts3) ** 2 == pytest.approx(_integrate_local_disc(pts3, False), rel=1e-10)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_centered_l2_equals_brute_force(seed):
    """Hickernell's closed form equals the sum over all non-empty projections u of the
    integrated squared local discrepancy with corner-anchored boxes."""
    pts = np.random.default_rng(seed).random((5, 2))
    brute = sum(_integrate_local_disc(pts[:, list(u)], True)
                for r in (1, 2) for u in itertools.combinations(range(2), r))
    assert analysis.centered_l2(pts) ** 2 == pytest.approx(brute, rel=1e-10)


def test_min_distances_of_a_hexagonal_like_lattice():
    # a regular 16x16 grid has nearest distance 1/16 = sqrt(sqrt(3)/2) times the hex distance
    g = (np.arange(16) + 0.5) / 16
    pts = np.array(list(itertools.product(g, g)))
    d, davg = analysis.min_distances(pts)
    want = (1 / 16) / np.sqrt(2 / (np.sqrt(3) * 256))
    assert d == pytest.approx(want, rel=1e-12) and davg == pytest.approx(want, rel=1e-12)


def test_analyze_keys_and_blue_noise_nyquist():
    m_bn = analysis.analyze(patterns.generate("fpo", 1024, seed=1))
    m_rand = analysis.analyze(patterns.generate("random", 1024, seed=1))
    assert set(m_bn) == {"n", "dims", "delta_min", "delta_avg", "nu_eff", "oscillations", "l2_star", "centered_l2"}
    assert m_bn["nu_eff"] > 0.4 > m_rand["nu_eff"]


def test_window_of_an_interleaved_layout():
    lay = Layout("blue-noise", tile=2, size=(16, 16), n=16, seed=0)
    w = analysis.window_points(lay, 8)
    assert w.shape == (8 * 8 * 4, 2) and np.all((w >= 0) & (w < 1))
    # the window of a tiled pattern is periodic with the tile: peaks at multiples of 8/2 = 4
    p = analysis.periodogram(w, 17)
    c = 8
    assert p[c, c + 4] > 10 * np.median(p)


@pytest.mark.parametrize("bad", [np.zeros((0, 2)), np.full((3, 2), np.nan), np.ones((3, 2)), np.zeros((3, 1))])
def test_bad_points(bad):
    with pytest.raises(UsageError):
        analysis.periodogram(bad, 5)
    with pytest.raises(UsageError):
        analysis.periodogram(np.zeros((3, 2)), 4)
