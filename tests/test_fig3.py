"""Figure 3 (the interleaving diagram): its numbers are the layout's, and every pixel of the
image is filled by exactly one sample of exactly one low-resolution image."""

import json

import numpy as np

from gridweave import figures, patterns
from gridweave.layout import Layout


def test_fig3_numbers_match_the_layout(tmp_path):
    res = figures.make("3", tmp_path, quick=True)
    assert (tmp_path / "fig3.png").read_bytes()[:4] == b"\x89PNG"
    assert json.loads((tmp_path / "fig3.json").read_text()) == res
    n = res["size"] ** 2
    assert res["pixels_with_one_sample"] == res["pixels"] == n
    assert sum(g["pixels_filled"] for g in res["grids"].values()) == n
    assert all(g["pixels_filled"] == n // 4 for g in res["grids"].values())
    lay = Layout(patterns.generate("jittered", 4, dims=3, seed=3), tile=2, size=(res["size"],) * 2)
    for k, g in res["grids"].items():
        assert np.allclose([g["offset_x"], g["offset_y"]], lay.grids.offsets[int(k)], rtol=0, atol=0)
        assert [g["columns"], g["rows"]] == lay.grids.sizes[int(k)].tolist()
        assert g["depth_offset"] == lay.grids.extra[int(k), 0]
