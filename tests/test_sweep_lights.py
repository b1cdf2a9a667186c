"""``gridweave sweep`` on a lit scene: soft shadows with the three methods, measured against the
ray-cast reference, give the same table on a Dask LocalCluster of 2 workers as in one process."""

from __future__ import annotations

import pandas as pd
import pytest

from gridweave import sweep
from gridweave.errors import UsageError
from gridweave.metrics import compare
from gridweave.render import reference, render

_LIT = {"scenes": ["soft-shadows"], "spp": [4], "tiles": [2], "seeds": "0-1", "size": "24x24", "reference_spp": 64}
# (independent sampling with sobol: its interleaved-bn pool of per-pixel sets takes seconds to make)
CONFIG = {"grid": [{**_LIT, "methods": ["accumulation", "interleaved"], "patterns": ["interleaved-bn"]},
                   {**_LIT, "methods": ["independent"], "patterns": ["sobol"]}]}


def _numbers(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=["seconds", "basis_seconds"]).reset_index(drop=True)


def test_a_lit_scene_sweeps_the_same_on_a_local_cluster_as_serially(tmp_path):
    cells = sweep.expand(CONFIG)
    assert len(cells) == 3 * 2 and {c.reference for c in cells} == {64}
    serial = sweep.run(CONFIG, tmp_path / "serial", serial=True)
    dask = sweep.run(CONFIG, tmp_path / "dask", workers=2)
    assert len(serial) == len(cells)
    pd.testing.assert_frame_equal(_numbers(serial), _numbers(dask))
    # a cell's numbers are those of its render against the 64-sample ray-cast reference
    row = serial[(serial.method == "interleaved") & (serial.pattern == "interleaved-bn") & (serial.seed == 1)].iloc[0]
    img = render("soft-shadows", "interleaved", 4, 2, "interleaved-bn", (24, 24), 1)
    m = compare(img, reference("soft-shadows", (24, 24), spp=64), flip=False)
    assert row.visible_rmse == float(m["visible_rmse"]) and row.rmse == float(m["rmse"])
    # 4 light samples against 64: every cell has an error to measure
    assert (serial.rmse > 0).all()


@pytest.mark.parametrize("spp", [0, -4, [64, 128], "64-128", True, 64.0])
def test_a_reference_of_no_samples_or_several_is_a_usage_error(spp):
    bad = {"grid": [{**_LIT, "methods": ["interleaved"], "reference_spp": spp}]}
    with pytest.raises(UsageError, match="reference_spp must be one integer, at least 1"):
        sweep.expand(bad)
