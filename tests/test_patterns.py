"""Basis patterns through the Python API: ranges, determinism, structure, bad input."""

import numpy as np
import pytest

from gridweave import analysis, patterns
from gridweave.errors import UsageError


@pytest.mark.parametrize("kind", patterns.KINDS)
@pytest.mark.parametrize("dims", [2, 3, 5])
def test_generators_in_unit_cube_and_seeded(kind, dims):
    a = patterns.generate(kind, 37, dims=dims, seed=5)
    assert a.shape == (37, dims) and a.dtype == np.float64
    assert np.all((a >= 0) & (a < 1))
    assert np.array_equal(a, patterns.generate(kind, 37, dims=dims, seed=5))
    if kind != "regular":
        assert not np.array_equal(a, patterns.generate(kind, 37, dims=dims, seed=6))


def _is_02_net(p, m):
    for i in range(m + 1):
        j = m - i
        cells = (np.floor(p[:, 0] * 2**i).astype(int) << j) | np.floor(p[:, 1] * 2**j).astype(int)
        if len(np.unique(cells)) != 2**m:
            return False
    return True


@pytest.mark.parametrize("kind", ["sobol", "hammersley"])
@pytest.mark.parametrize("m", [3, 6, 9])
def test_nets(kind, m):
    assert _is_02_net(patterns.generate(kind, 2**m, seed=3), m)
    assert _is_02_net(patterns.generate(kind, 2**m, randomize=False), m)


def test_hand_computed_halton_and_fibonacci_lattice():
    h = patterns.generate("halton", 4, dims=2, randomize=False)
    assert np.allclose(h, [[0, 0], [1 / 2, 1 / 3], [1 / 4, 2 / 3], [3 / 4, 1 / 9]], atol=1e-15)
    lat = patterns.generate("lattice", 8, randomize=False)  # F_6 = 8, generator (1, 5)
    assert np.allclose(lat, [[k / 8, (5 * k % 8) / 8] for k in range(8)])


@pytest.mark.parametrize("n", [256, 1024, 4096])
def test_blue_noise_and_fpo_spacing(n):
    for seed in (0, 7):
        d, davg = analysis.min_distances(patterns.generate("blue-noise", n, seed=seed))
        assert d >= 0.78 and davg <= 0.94, (d, davg)
        d, davg = analysis.min_distances(patterns.generate("fpo", n, seed=seed))
        assert d >= 0.90 and davg <= 0.94, (d, davg)


@pytest.mark.parametrize("kind", ["blue-noise", "fpo"])
def test_tiles_without_seam(kind):
    """The minimum distance without wrap-around on the 3x3 tiled copy equals the toroidal one."""
    from scipy.spatial import cKDTree

    p = patterns.generate(kind, 1024, seed=4)
    shifts = np.array([(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)], float)
    tiled = (p[None] + shifts[:, None]).reshape(-1, 2)
    dist, _ = cKDTree(tiled).query(p, k=2)
    plain = dist[:, 1].min()
    tor = cKDTree(p, boxsize=1.0).query(p, k=2)[0][:, 1].min()
    assert plain == pytest.approx(tor, rel=1e-12)
    # and our own toroidal distance agrees with SciPy's periodic k-d tree
    d, _ = analysis.min_distances(p)
    from gridweave import _native

    assert d * _native.hex_distance(len(p)) == pytest.approx(tor, rel=1e-12)


def test_blue_noise_beats_random_in_spacing():
    d_rand, _ = analysis.min_distances(patterns.generate("random", 1024, seed=1))
    d_bn, _ = analysis.min_distances(patterns.generate("blue-noise", 1024, seed=1))
    assert d_bn > 10 * d_rand


@pytest.mark.parametrize(
    "args",
    [("random", 0), ("random", -3), ("sobol", 8, 11), ("nope", 8), ("random", 8, 1)],
)
def test_bad_input(args):
    with pytest.raises(UsageError):
        patterns.generate(*args)
