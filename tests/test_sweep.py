"""``gridweave sweep``: a grid run on a Dask LocalCluster of 2 workers gives the same table as a
serial run, a second run resumes (finished cells are not rendered again), and Ctrl-C stops a
running sweep promptly, keeping what finished."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from gridweave import sweep
from gridweave.cli import main
from gridweave.errors import UsageError

CONFIG = """
[[grid]]
scenes = ["siemens-star"]
methods = ["accumulation", "interleaved", "independent"]
patterns = ["blue-noise", "interleaved-bn"]
spp = [2]
tiles = [2]
seeds = "0-1"
size = "24x24"

[[grid]]
volumes = ["mlobb"]
methods = ["slices", "interleaved"]
planes = [8]
tiles = [2]
seeds = [0, 1]
size = "16x16"
view = [1.0, 0.0, 0.0]
reference_planes = 32
"""


@pytest.fixture(scope="module")
def config(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "tiny.toml"
    path.write_text(CONFIG)
    return path


@pytest.fixture(scope="module")
def serial(config, tmp_path_factory):
    return sweep.run(sweep.load_config(config), tmp_path_factory.mktemp("serial"), serial=True)


def _numbers(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=["seconds", "basis_seconds"]).reset_index(drop=True)


def test_local_cluster_equals_serial_run(config, serial, tmp_path):
    cfg = sweep.load_config(config)
    cells = sweep.expand(cfg)
    # 3 methods x 2 patterns x 2 seeds (tile only for interleaved) + slices once + interleaved x 2 seeds
    assert len(cells) == 12 + 1 + 2
    dask = sweep.run(cfg, tmp_path / "dask", workers=2)
    assert len(serial) == len(cells)
    pd.testing.assert_frame_equal(_numbers(serial), _numbers(dask))
    # the table on disk is the returned one
    pd.testing.assert_frame_equal(_numbers(pd.read_parquet(tmp_path / "dask" / sweep.RESULTS)), _numbers(dask))
    # and a cell's numbers are those of the render itself
    row = serial[(serial.method == "interleaved") & (serial.kind == "scene") & (serial.seed == 1)
                 & (serial.pattern == "interleaved-bn")].iloc[0]
    assert sweep.run_cell(sweep._cell_of(row.to_dict()))["visible_rmse"] == row.visible_rmse


def test_resume_skips_finished_cells(config, serial, tmp_path):
    cfg = sweep.load_config(config)
    seen: list[int] = []

    def count(rows, total):
        seen.append(total)
        return rows

    # a folder with a finished table: nothing is left to render
    serial.to_parquet(tmp_path / sweep.RESULTS, index=False)
    first = sweep.run(cfg, tmp_path, serial=True, progress=count)
    assert seen == []
    again = sweep.run(cfg, tmp_path, serial=True, progress=count)
    assert seen == []
    pd.testing.assert_frame_equal(first, again)
    pd.testing.assert_frame_equal(first, serial)
    # drop two finished cells: exactly those are rendered again, with the same numbers
    pd.read_parquet(tmp_path / sweep.RESULTS).iloc[2:].to_parquet(tmp_path / sweep.RESULTS, index=False)
    third = sweep.run(cfg, tmp_path, serial=True, progress=count)
    assert seen[-1] == 2
    pd.testing.assert_frame_equal(_numbers(first), _numbers(third))


def test_a_table_from_before_a_measurement_was_added_resumes(config, serial, tmp_path):
    old = serial.drop(columns=["basis_seconds"]).iloc[1:]  # as written before basis_seconds
    old.to_parquet(tmp_path / sweep.RESULTS, index=False)
    back = sweep.read_results(tmp_path)
    assert back["basis_seconds"].isna().all() and len(back) == len(serial) - 1
    df = sweep.run(sweep.load_config(config), tmp_path, serial=True)
    assert len(df) == len(serial) and df["basis_seconds"].isna().sum() == len(serial) - 1
    pd.testing.assert_frame_equal(_numbers(df), _numbers(serial))


def test_command_writes_table_summary_and_plots(config, serial, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    serial.iloc[1:].to_parquet(out / sweep.RESULTS, index=False)  # one cell left to render
    assert main(["sweep", str(config), "--out", str(out), "--serial", "--quiet"]) == 0
    pd.testing.assert_frame_equal(_numbers(pd.read_parquet(out / sweep.RESULTS)), _numbers(serial))
    assert {p.name for p in out.iterdir()} == {"results.parquet", "summary.csv", "siemens-star.png", "mlobb.png"}
    s = pd.read_csv(out / "summary.csv")
    assert (s["seeds"] == s["method"].map(lambda m: 1 if m == "slices" else 2)).all()


def test_bad_configurations_are_usage_errors(tmp_path, capsys):
    with pytest.raises(UsageError, match="unknown keys"):
        sweep.expand({"grid": [{"scenes": ["siemens-star"], "spps": [4]}]})
    with pytest.raises(UsageError, match="unknown methods"):
        sweep.expand({"grid": [{"scenes": ["siemens-star"], "methods": ["magic"]}]})
    with pytest.raises(UsageError, match="at least one"):
        sweep.expand({})
    bad = tmp_path / "bad.toml"
    bad.write_text("[[grid]\n")
    assert main(["sweep", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert main(["sweep", str(tmp_path / "missing.toml")]) == 2
    assert "not found" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


_WORKER_LOGS = r"""
import logging
from dask.distributed import Client, LocalCluster
from distributed.comm.core import CommClosedError

def log(exc):
    try:
        raise exc
    except Exception:
        logging.getLogger("distributed.worker").exception("Failed during heartbeat.")

if __name__ == "__main__":
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                      preload=["gridweave.sweep"]) as cluster, Client(cluster) as client:
        client.run(log, CommClosedError("in <TCP (closed)>: Stream is closed"))
        client.run(log, ValueError("a failed cell"))
"""


def test_a_sweep_workers_lost_scheduler_is_not_logged_and_other_errors_are(tmp_path):
    # the race of every close: a heartbeat in flight when the command's scheduler goes away
    script = tmp_path / "worker_logs.py"
    script.write_text(_WORKER_LOGS)
    p = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "a failed cell" in p.stderr and "Stream is closed" not in p.stderr


#: Closing a LocalCluster of 2 worker processes: 1.2-2.3 s measured on the shared 2-core
#: machine at load 10; the bound leaves room for a busier one.
CLOSE_SECONDS = 10.0


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals and process groups")
def test_ctrl_c_stops_a_dask_sweep_promptly_and_keeps_the_finished_cells(tmp_path):
    cfg = tmp_path / "long.toml"
    # far more cells than run before the signal
    cfg.write_text('[[grid]]\nscenes = ["siemens-star"]\nmethods = ["interleaved"]\nspp = [16]\n'
                   'tiles = [4]\nseeds = "0-999"\nsize = "128x128"\n')
    out = tmp_path / "out"
    # a session of its own: the signal goes to the whole process group, as a terminal's Ctrl-C does;
    # SIGINT at its default even when this run inherited it ignored (a shell's background job)
    p = subprocess.Popen([sys.executable, "-m", "gridweave", "sweep", str(cfg), "--out", str(out), "--workers",
                          "2", "--no-plots"], start_new_session=True, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120
        while not (out / sweep.RESULTS).exists() and p.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        assert (out / sweep.RESULTS).exists(), "no cell finished in two minutes"
        sent = time.monotonic()
        os.killpg(p.pid, signal.SIGINT)
        _, err = p.communicate(timeout=60)
        took = time.monotonic() - sent
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    assert p.returncode == 130
    assert err.strip().splitlines()[-1] == "gridweave: error: interrupted"
    assert "Traceback" not in err  # the workers ignore the signal; only the command reports it
    # the cluster's worker processes (and multiprocessing's resource tracker) end with it
    while time.monotonic() - sent < CLOSE_SECONDS:
        try:
            os.killpg(p.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.05)
    took_all = time.monotonic() - sent
    assert took < CLOSE_SECONDS and took_all < CLOSE_SECONDS, (took, took_all)
    done = pd.read_parquet(out / sweep.RESULTS)
    assert 0 < len(done) < 1000
    assert done["visible_rmse"].notna().all()
    assert not list(out.glob("*.tmp*"))


@pytest.mark.parametrize("planes", [0, -8, [32, 64], "32-64", True, 32.0])
def test_a_volume_reference_of_no_planes_or_several_is_a_usage_error(planes):
    bad = {"grid": [{"volumes": ["mlobb"], "methods": ["slices"], "planes": [8], "reference_planes": planes}]}
    with pytest.raises(UsageError, match="reference_planes must be one integer, at least 1"):
        sweep.expand(bad)
