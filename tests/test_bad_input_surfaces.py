"""Bad inputs to stored-type volumes and their windows, sweeps, instant
radiosity, interleaved-bn patterns, ``bench`` options and the output paths every command writes.
Each command case must give one line on stderr naming what was wrong, exit 2 (usage) or 1 (bad
data), no traceback, nothing left behind, an existing output kept; each API case one of
gridweave's errors."""

from __future__ import annotations

import gzip
import os
import stat
import struct
import threading
import tracemalloc
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cli_run import run_strict

import gridweave
from gridweave import lights, patterns, sweep
from gridweave import volume as gv
from gridweave.cli import main

U16 = (np.arange(64) * 1000).astype(np.uint16).reshape(4, 4, 4)


def _npy(a: np.ndarray) -> Callable[[Path], None]:
    def write(p: Path) -> None:
        np.save(p, a)
    return write


def _toml(*lines: str) -> bytes:
    return ("[[grid]]\n" + "\n".join(lines) + "\n").encode()


STAR = ('scenes = ["siemens-star"]', 'size = "8x8"', "spp = [2]")
MLOBB = ('volumes = ["mlobb:8"]', 'size = "8x8"', "planes = [4]")
SWEEP = ["sweep", "c.toml", "--out", "res", "--serial", "--quiet", "--no-plots"]
VOL = ["volume", "v.npy", "-o", "out.png", "--size", "8x8", "--planes", "4", "--quiet"]
BUILTIN = ["volume", "mlobb:8", "-o", "out.png", "--size", "8x8", "--planes", "4", "--quiet"]
RADIOSITY = ["radiosity", "cornell", "--vpls", "4", "--tile", "1", "--size", "4x4", "-o", "out.png", "--quiet"]
HUGE = str(10**20)

# (name, files {name: bytes | writer}, argv after 'gridweave', exit code, words in the message)
CASES: list[tuple[str, dict[str, Any], list[str], int, str]] = [
    # volumes: options a file's header overrules, or a built-in ignores, are refused
    ("npy volume index", {"v.npy": _npy(U16)}, [*VOL, "--volume-index", "3"], 2, "no volume 3"),
    ("npy dims", {"v.npy": _npy(U16)}, [*VOL, "--dims", "4,4,4"], 2, "raw files only"),
    ("npy dtype", {"v.npy": _npy(U16)}, [*VOL, "--dtype", "uint8"], 2, "raw files only"),
    ("npy byte order", {"v.npy": _npy(U16)}, [*VOL, "--byte-order", "big"], 2, "raw files only"),
    ("built-in dims", {}, [*BUILTIN, "--dims", "8,8,8"], 2, "not for the built-in"),
    ("built-in volume index", {}, [*BUILTIN, "--volume-index", "1"], 2, "no volume 1"),
    ("built-in side 5000", {}, ["volume", "mlobb:5000", "-o", "out.png"], 2, "at most 1024"),
    ("planes 10^20", {"v.npy": _npy(U16)}, [*VOL, "--planes", HUGE], 2, "at most 65536"),
    ("tile 10^20", {"v.npy": _npy(U16)}, [*VOL, "--tile", HUGE], 2, "at most 32"),
    ("metrics not json", {"v.npy": _npy(U16)}, [*VOL, "--metrics", "out.png"], 2, ".json"),
    ("stdout twice", {"v.npy": _npy(U16)}, [*VOL[:2], "-o", "-", "--json"], 2, "not both"),
    # the data's own range too narrow for the lookup is the data's fault (1), not an argument's
    ("denormal range", {"v.npy": _npy(np.arange(8, dtype=np.float32).reshape(2, 2, 2) * np.float32(1e-44))},
     VOL, 1, "too narrow"),
    # instant radiosity and patterns: counts and seeds beyond the native integers
    ("radiosity seed -1", {}, [*RADIOSITY, "--seed", "-1"], 2, "seed must be at least 0"),
    ("radiosity seed 10^20", {}, [*RADIOSITY, "--seed", HUGE], 2, "seed must be at most"),
    ("interleaved-bn tile 10^20", {}, ["pattern", "interleaved-bn", "-n", "4", "--tile", HUGE, "-o", "p.txt"], 2,
     "tile must be at most 8192"),
    ("pattern sets 10^8", {}, ["pattern", "sobol", "-n", "4", "--sets", "100000000", "-o", "p.txt"], 2, "limit"),
    # bench options
    ("bench --volume elsewhere", {}, ["bench", "patterns", "--volume", "v.nrrd", "--quick"], 2,
     "for the volume benchmark"),
    ("bench --up elsewhere", {}, ["bench", "raster", "--up", "superior", "--quick"], 2, "for the volume benchmark"),
    ("bench volume, bad view", {}, ["bench", "volume", "--view", "sideways", "--quick"], 2, "unknown direction"),
    ("bench all, volume missing", {}, ["bench", "all", "--volume", "none.nrrd", "--quick"], 1, "no such volume"),
    # sweeps: every value checked before anything renders or any folder is made
    ("sweep tiles words", {"c.toml": _toml(*STAR, 'tiles = [2, "x"]')}, SWEEP, 2, "grid 1: tiles"),
    ("sweep tiles string", {"c.toml": _toml(*STAR, 'tiles = "24"')}, SWEEP, 2, "grid 1: tiles"),
    ("sweep tiles bool", {"c.toml": _toml(*STAR, "tiles = [true]")}, SWEEP, 2, "grid 1: tiles"),
    ("sweep tile beyond image", {"c.toml": _toml(*STAR, "tiles = [9]")}, SWEEP, 2, "larger than"),
    ("sweep seeds downwards", {"c.toml": _toml(*STAR, 'seeds = "5-2"')}, SWEEP, 2, "run upwards"),
    ("sweep seeds 10^8", {"c.toml": _toml(*STAR, 'seeds = "0-100000000"')}, SWEEP, 2, "run upwards"),
    ("sweep seed -1", {"c.toml": _toml(*STAR, "seeds = [-1]")}, SWEEP, 2, "seeds must lie between 0"),
    ("sweep spp 0 after good", {"c.toml": _toml(*STAR[:2], "spp = [2, 0]")}, SWEEP, 2, "spp must lie between 1"),
    ("sweep pattern", {"c.toml": _toml(*STAR, 'patterns = ["bogus"]')}, SWEEP, 2, "unknown patterns"),
    ("sweep filter", {"c.toml": _toml(*STAR, 'filter = "bogus"')}, SWEEP, 2, "unknown filter"),
    ("sweep filter type", {"c.toml": _toml(*STAR, "filter = 3")}, SWEEP, 2, "filter must be"),
    ("sweep independent tent", {"c.toml": _toml(*STAR, 'methods = ["independent"]', 'filter = "tent"')}, SWEEP, 2,
     "box filter"),
    ("sweep scene", {"c.toml": _toml('scenes = ["nonexist"]', 'size = "8x8"')}, SWEEP, 2, "unknown scene"),
    ("sweep cells", {"c.toml": _toml(*STAR[:2], 'spp = "1-20000"', 'seeds = "0-9"')}, SWEEP, 2, "limit of 100000"),
    ("sweep volume tile 2.5", {"c.toml": _toml(*MLOBB, "tiles = [2.5]")}, SWEEP, 2, "integers"),
    ("sweep volume missing", {"c.toml": _toml('volumes = ["none.nrrd"]')}, SWEEP, 2, "neither a built-in"),
    ("sweep volume planes", {"c.toml": _toml(*MLOBB[:2], "planes = [4, 70000]")}, SWEEP, 2, "planes must lie"),
    ("sweep volume view", {"c.toml": _toml(*MLOBB, "view = [0, 0, 0]")}, SWEEP, 2, "non-zero"),
    ("sweep volume offsets", {"c.toml": _toml(*MLOBB, 'patterns = ["sobol"]')}, SWEEP, 2, "depth offsets"),
    ("sweep reference planes", {"c.toml": _toml(*MLOBB, "reference_planes = 100000")}, SWEEP, 2, "at most 65536"),
    ("sweep config folder", {"c.toml/x": b""}, SWEEP, 2, "not a file"),
    ("sweep out is a file", {"c.toml": _toml(*STAR), "res": b"keep me"}, SWEEP, 2, "is a file"),
    ("sweep garbage table", {"c.toml": _toml(*STAR), "res/results.parquet": b"keep me"}, SWEEP, 1,
     "not a results table"),
    ("sweep workers 1000", {"c.toml": _toml(*STAR)}, [*SWEEP[:4], "--workers", "1000"], 2, "per CPU thread"),
    ("sweep scheduler", {"c.toml": _toml(*STAR)}, [*SWEEP[:4], "--scheduler", "notaurl"], 2, "missing port"),
    ("sweep scheduler scheme", {"c.toml": _toml(*STAR)}, [*SWEEP[:4], "--scheduler", "bogus://h:1"], 2,
     "unknown address scheme"),
    # outputs that cannot be written: the message names the output, not a temporary name
    ("output is a folder", {"out.png/x": b""}, ["render", "siemens-star", "--size", "8x8", "-o", "out.png"], 1,
     "out.png: Is a directory"),
    ("output under a file", {"f": b"keep me"}, ["render", "siemens-star", "--size", "8x8", "-o", "f/x.png"], 1,
     "f/x.png: Not a directory"),
]

OUTPUTS = ("out.png", "p.txt")


def _write(root: Path, files: dict[str, Any]) -> None:
    for name, content in files.items():
        p = root / name
        p.parent.mkdir(parents=True, exist_ok=True)
        if callable(content):
            content(p)
        else:
            p.write_bytes(content)


def _listing(root: Path) -> dict[str, bytes | None]:
    return {str(p.relative_to(root)): p.read_bytes() if p.is_file() else None for p in sorted(root.rglob("*"))}


@pytest.mark.parametrize(("name", "files", "argv", "code", "words"), CASES, ids=[c[0] for c in CASES])
def test_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
                   name: str, files: dict[str, Any], argv: list[str], code: int, words: str) -> None:
    monkeypatch.chdir(tmp_path)
    _write(tmp_path, files)
    for out in OUTPUTS:  # an existing output must survive a failed run
        if not (tmp_path / out).exists():
            (tmp_path / out).write_bytes(b"keep me")
    before = _listing(tmp_path)
    rc = run_strict(argv)
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == code, err
    assert len(lines) == 1 and lines[0].startswith("gridweave: error: "), err
    assert words in lines[0], err
    assert "Traceback" not in err and "/." not in err  # no temporary name
    assert _listing(tmp_path) == before, "a file was left behind or changed"


def test_a_built_in_volume_takes_its_window(tmp_path: Path) -> None:
    windowed = gv.load_volume("mlobb:8", window=(0.0, 0.5))
    same = gv.Volume.from_array(np.array(gv.builtin("mlobb", 8).data), window=(0.0, 0.5), tf="mlobb")
    kw: dict[str, Any] = dict(planes=8, size=(8, 8))
    img = gv.render_volume(windowed, **kw)
    assert windowed.window == (0.0, 0.5)
    assert np.array_equal(img, gv.render_volume(same, **kw))
    assert not np.array_equal(img, gv.render_volume("mlobb:8", **kw))


def test_a_device_or_pipe_output_is_written_into_not_replaced(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.npy"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    try:
        assert main(["render", "siemens-star", "--size", "4x4", "--spp", "1", "-o", str(fifo), "--quiet"]) == 0
    finally:
        if reader.is_alive():  # the command failed before opening the pipe: let the reader go
            with open(fifo, "wb"):
                pass
        reader.join(10)
    assert stat.S_ISFIFO(fifo.stat().st_mode)
    assert got and got[0].startswith(b"\x93NUMPY")
    assert [p.name for p in tmp_path.iterdir()] == ["pipe.npy"]


def test_a_link_is_written_through(tmp_path: Path) -> None:
    target = tmp_path / "real.npy"
    target.write_bytes(b"old")
    link = tmp_path / "link.npy"
    link.symlink_to(target.name)
    assert main(["render", "siemens-star", "--size", "4x4", "--spp", "1", "-o", str(link), "--quiet"]) == 0
    assert link.is_symlink() and np.load(target).shape == (4, 4, 4)


def test_a_failed_sweep_cell_before_any_result_leaves_no_table(tmp_path: Path) -> None:
    cfg = {"grid": [{"scenes": ["siemens-star"], "methods": ["accumulation"], "spp": [1], "size": "4x4"}]}

    def broken(rows: Any, total: int) -> Any:
        raise RuntimeError("lost the machine")
        yield from rows

    with pytest.raises(RuntimeError):
        sweep.run(cfg, tmp_path / "res", serial=True, progress=broken)
    assert not (tmp_path / "res").exists()


def _nifti4(dims: tuple[int, int, int], volumes: int, datatype: int, body: bytes) -> bytes:
    h = bytearray(352)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, 4, *dims, volumes, 1, 1, 1)
    struct.pack_into("<2h", h, 70, datatype, 64)
    struct.pack_into("<8f", h, 76, 1, 1, 1, 1, 1, 1, 1, 1)
    struct.pack_into("<f", h, 108, 352.0)
    h[344:348] = b"n+1\0"
    return bytes(h) + body


def test_a_huge_declared_first_volume_is_refused_without_its_memory(tmp_path: Path) -> None:
    p = tmp_path / "v.nii.gz"
    p.write_bytes(gzip.compress(_nifti4((1024, 1024, 512), 2, 64, bytes(64))))  # 2 x 4 GiB of float64 declared
    tracemalloc.start()
    try:
        with pytest.raises(gridweave.FormatError, match="truncated"):
            gv.load_volume(p, volume_index=0)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 100 << 20


A = U16
API: list[tuple[str, Callable[[], Any], str]] = [
    ("planes 2^70", lambda: gv.render_volume("mlobb:8", planes=2**70, size=(8, 8)), "planes must be at most"),
    ("tile 2^70", lambda: gv.render_volume("mlobb:8", tile=2**70, size=(8, 8)), "tile must be at most"),
    ("window of three", lambda: gv.Volume.from_array(A, window=(1, 2, 3)), "two numbers"),
    ("window text", lambda: gv.Volume.from_array(A, window="0,1"), "two numbers"),
    ("window words", lambda: gv.Volume.from_array(A, window=("a", "b")), "two numbers"),
    ("window None", lambda: gv.Volume.from_array(A, window=(None, 1)), "two numbers"),
    ("window scalar", lambda: gv.Volume.from_array(A, window=5), "two numbers"),
    ("window bools", lambda: gv.Volume.from_array(A, window=(False, True)), "two numbers"),
    ("window assigned", lambda: setattr(gv.Volume.from_array(A), "window", (1, 2, 3)), "two numbers"),
    ("built-in window", lambda: gv.load_volume("mlobb:8", window=(1, 0)), "window"),
    ("npy volume index", lambda: gv.load_volume(_saved(A), volume_index=5), "no volume 5"),
    ("npy dims", lambda: gv.load_volume(_saved(A), dims=(4, 4, 4)), "raw files only"),
    ("raw header bytes", lambda: gv.load_volume(_raw(bytes(8)), dims=(2, 2, 2), header_bytes=100),
     "header_bytes 100 is more than the file's 8 bytes"),
    ("radiosity seed -1", lambda: lights.radiosity("cornell", vpls=4, tile=1, size=(4, 4), seed=-1), "seed"),
    ("radiosity seed 1.5", lambda: lights.radiosity("cornell", vpls=4, tile=1, size=(4, 4), seed=1.5), "seed"),
    ("radiosity clamp text", lambda: lights.radiosity("cornell", vpls=4, tile=1, size=(4, 4), clamp="x"), "clamp"),
    ("radiosity clamp None", lambda: lights.radiosity("cornell", vpls=4, tile=1, size=(4, 4), clamp=None), "clamp"),
    ("pattern tile 2^70", lambda: patterns.generate("interleaved-bn", 4, tile=2**70), "tile must be at most"),
    ("pattern tile 2.0", lambda: patterns.generate("interleaved-bn", 4, tile=2.0), "whole number"),
    ("pattern tile 0", lambda: patterns.generate("interleaved-bn", 4, tile=(2, 0)), "at least 1"),
    ("sweep tiles text", lambda: sweep.expand({"grid": [{"scenes": ["siemens-star"], "tiles": "24"}]}), "tiles"),
    ("sweep garbage table", lambda: sweep.read_results(_garbage_table()), "not a results table"),
]


def _saved(a: np.ndarray) -> Path:
    import tempfile

    p = Path(tempfile.mkdtemp()) / "v.npy"
    np.save(p, a)
    return p


def _raw(data: bytes) -> Path:
    import tempfile

    p = Path(tempfile.mkdtemp()) / "v.raw"
    p.write_bytes(data)
    return p


def _garbage_table() -> Path:
    import tempfile

    d = Path(tempfile.mkdtemp())
    (d / sweep.RESULTS).write_bytes(b"PAR1 not really")
    return d


@pytest.mark.parametrize(("name", "call", "words"), API, ids=[a[0] for a in API])
def test_the_api_raises_documented_errors(name: str, call: Callable[[], Any], words: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(gridweave.Error) as e:
            call()
    assert words in str(e.value)


@pytest.mark.parametrize(("extra", "code", "words"), [([], 1, "standard input: 8 voxels are NaN"),
                                                      (["--dims", "2,2,2"], 2, "cannot come on standard input")])
def test_a_volume_on_standard_input_is_named_so(tmp_path: Path, extra: list[str], code: int, words: str) -> None:
    import subprocess
    import sys

    src = tmp_path / "v.npy"
    np.save(src, np.full((2, 2, 2), np.nan, np.float32))
    with open(src, "rb") as stdin:
        p = subprocess.run([sys.executable, "-m", "gridweave", "volume", "-", "-o", str(tmp_path / "out.png"),
                            "--size", "4x4", "--planes", "2", "--quiet", *extra], stdin=stdin, capture_output=True,
                           text=True, timeout=60)
    assert p.returncode == code, p.stderr
    assert p.stderr.startswith("gridweave: error: ") and words in p.stderr and str(tempfile_root()) not in p.stderr
    assert sorted(q.name for q in tmp_path.iterdir()) == ["v.npy"]


def tempfile_root() -> Path:
    import tempfile

    return Path(tempfile.gettempdir()) / "gridweave-"
