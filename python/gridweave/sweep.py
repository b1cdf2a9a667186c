"""Parameter sweeps: grids of scenes x methods x patterns x spp x tiles x seeds, rendered on Dask
distributed, measured with :mod:`gridweave.metrics`, kept as one Parquet table.

A sweep is described by a TOML file of ``[[grid]]`` blocks; each block is the product of its
lists. Triangle scenes::

    [[grid]]
    scenes = ["siemens-star", "checkerboard"]
    methods = ["accumulation", "interleaved", "independent"]
    patterns = ["blue-noise", "interleaved-bn"]
    spp = [4, 16]
    tiles = [2, 4, 8]            # interleaved only; the other methods have no tile
    seeds = "0-7"                # a list or an inclusive range
    size = "256x256"
    reference_spp = 1024         # optional: samples of a rendered reference (moving, thin-lens, lit)

Lit scenes (``soft-shadows``, ``cornell``, scene files with an ``"area_light"``) take the same keys:
their basis' dimensions 2 and 3 are the light sample, and their reference is a ray-cast render.

Volumes (``spp`` is the number of planes, ``patterns`` the depth offsets)::

    [[grid]]
    volumes = ["mlobb"]
    methods = ["slices", "interleaved"]
    patterns = ["blue-noise"]
    planes = [60]
    tiles = [2, 4]
    view = [1.0, 0.0, 0.0]
    reference_planes = 2048

Every cell is one render against its reference (cached per worker process). Cells already in
the table are not computed again, so an interrupted sweep resumes where it stopped; the table is
rewritten (atomically) as results come in. Plain slicing has no depth offsets and the
accumulation buffer and independent sampling no tile, so those cells are made once per seed with
``tile = 1`` (``slices`` once, with seed 0).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import logging
import os
import signal
import threading
import time
import tomllib
from collections.abc import Callable, Iterable, Iterator
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from gridweave.errors import UsageError

#: Columns that identify a cell (the rest are its measurements).
KEY_COLUMNS: tuple[str, ...] = ("kind", "scene", "method", "pattern", "spp", "tile", "seed", "width", "height",
                                "filter", "view", "reference")
#: Measurements of every cell. ``seconds``: the render's wall time; ``basis_seconds``: the
#: time to generate an ``interleaved-bn`` basis (cached in the core, so the render's time does
#: not include it; 0 for the other patterns, whose render times include their basis).
METRICS: tuple[str, ...] = ("rmse", "visible_rmse", "neighbor_corr", "seconds", "basis_seconds")
RESULTS = "results.parquet"
#: Most cells one sweep may hold (a typo such as ``seeds = "0-100000000"`` is refused before
#: any cell is made).
MAX_CELLS: int = 100_000
#: Largest sweep configuration file read.
MAX_CONFIG_BYTES: int = 1 << 24
_SCENE_KEYS = {"scenes", "methods", "patterns", "spp", "tiles", "seeds", "size", "filter", "reference_spp"}
_VOLUME_KEYS = {"volumes", "methods", "patterns", "planes", "tiles", "seeds", "size", "view", "reference_planes"}


@dataclass(frozen=True, order=True)
class Cell:
    """One render of a sweep: a scene (or volume) with one method, pattern, spp, tile and seed."""

    kind: str  # "scene" or "volume"
    scene: str
    method: str
    pattern: str  # basis pattern kind; the depth offsets for volumes
    spp: int  # samples per pixel; the number of planes for volumes
    tile: float
    seed: int
    width: int
    height: int
    filter: str = "box"
    view: str = ""  # volumes: the view direction, "x,y,z"
    reference: int = 0  # volumes: planes of the reference; scenes: samples of a rendered one (0: default)

    @property
    def key(self) -> str:
        """A stable text key of the cell (its identity in the results table)."""
        return json.dumps(asdict(self), sort_keys=True)


def _one_int(g: dict[str, Any], key: str, default: int, hi: int) -> int:
    """A grid's one reference count: an integer from 1 to ``hi``, else `default` when absent.

    One reference per grid: a list would silently keep its first entry, so it is refused.
    """
    v = g.get(key, default)
    if key in g and not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
        raise UsageError(f"{key} must be one integer, at least 1, got {v!r}")
    if v > hi:
        raise UsageError(f"{key} must be at most {hi}, got {v!r}")
    return v


def _ints(value: Any, name: str, lo: int, hi: int) -> list[int]:
    """A list of integers in [lo, hi], or an inclusive range 'A-B' of at most MAX_CELLS of them."""
    if isinstance(value, str):
        try:
            a, _, b = value.partition("-")
            first, last = int(a), int(b or a)
        except ValueError:
            raise UsageError(f"{name} must be a list of integers or a range 'A-B', got {value!r}") from None
        if last < first or last - first >= MAX_CELLS:
            raise UsageError(f"{name} range {value!r} must run upwards over 1 to {MAX_CELLS} values")
        vals = [first, last]
    else:
        vals = value if isinstance(value, list) else [value]
    if not vals or not all(isinstance(v, int) and not isinstance(v, bool) for v in vals):
        raise UsageError(f"{name} must be a list of integers or a range 'A-B', got {value!r}")
    if bad := [v for v in vals if not lo <= v <= hi]:
        raise UsageError(f"{name} must lie between {lo} and {hi}, got {bad[0]}")
    return list(range(first, last + 1)) if isinstance(value, str) else vals


def _tiles(value: Any, volume: bool) -> list[float]:
    """Tiles: positive real numbers (volumes: whole numbers up to the core's largest tile)."""
    from gridweave.volume import MAX_TILE

    vals = value if isinstance(value, list) else [value]
    kinds = (int,) if volume else (int, float)
    if not vals or not all(isinstance(v, kinds) and not isinstance(v, bool) for v in vals):
        raise UsageError(f"tiles must be a list of {'integers' if volume else 'numbers'}, got {value!r}")
    if bad := [v for v in vals if not (np.isfinite(v) and 0 < v <= (MAX_TILE if volume else np.inf))]:
        raise UsageError(f"tiles must be {'from 1 to ' + str(MAX_TILE) if volume else 'finite and positive'}, "
                         f"got {bad[0]}")
    return [float(v) for v in vals]


def _strings(value: Any, name: str) -> list[str]:
    vals = value if isinstance(value, list) else [value]
    if not vals or not all(isinstance(v, str) for v in vals):
        raise UsageError(f"{name} must be a list of names, got {value!r}")
    return vals


def _check_grid(volume: bool, names: list[str], methods: list[str], patterns: list[str], tiles: list[float],
                size: tuple[int, int], filt: str) -> None:
    """Refuse a grid's scenes (or volumes), patterns, filter and tiles before anything renders:
    the renderers' own checks, on the arguments alone."""
    from gridweave import volume as gv
    from gridweave.errors import usage_errors
    from gridweave.patterns import KINDS
    from gridweave.render import Scene, check_tile, render

    if volume:
        for name in names:
            if gv.builtin_spec(name) is None and not Path(name).is_file():
                raise UsageError(f"volume {name!r} is neither a built-in ({', '.join(gv.BUILTINS)}, name:N) "
                                 "nor a file")
        with usage_errors():
            for p in patterns:
                gv._native.volume_name("offsets", p)
        return
    for name in names:
        Scene(name)
    if bad := [p for p in patterns if p not in KINDS]:
        raise UsageError(f"unknown patterns {bad}; known: {', '.join(KINDS)}")
    if "interleaved" in methods:
        check_tile(max(tiles), size)
    for m in methods:  # the filter's grammar (and what each method takes) is the core's: a 1-pixel render reads it
        render("constant", m, 1, 1, "regular", (1, 1), 0, filt)


def expand(config: dict[str, Any]) -> list[Cell]:
    """The cells of a sweep configuration (a parsed TOML document), sorted, without duplicates.

    Every value is checked here, before anything renders: a bad scene, pattern, count, tile,
    seed, filter or view is a :class:`~gridweave.errors.UsageError` that names its grid.

    Examples
    --------
    >>> cfg = {"grid": [{"scenes": ["siemens-star"], "methods": ["accumulation", "interleaved"],
    ...                  "patterns": ["blue-noise"], "spp": [4], "tiles": [2, 4], "seeds": "0-1",
    ...                  "size": "32x32"}]}
    >>> cells = expand(cfg)
    >>> len(cells), sorted({(c.method, c.tile) for c in cells})
    (6, [('accumulation', 1.0), ('interleaved', 2.0), ('interleaved', 4.0)])
    """
    grids = config.get("grid")
    if not isinstance(grids, list) or not grids:
        raise UsageError("a sweep needs at least one [[grid]] block")
    cells: set[Cell] = set()
    for i, g in enumerate(grids):
        if not isinstance(g, dict):
            raise UsageError(f"grid {i + 1} must be a table")
        try:
            cells.update(_grid_cells(g, MAX_CELLS - len(cells)))
        except UsageError as e:
            raise UsageError(f"grid {i + 1}: {e}") from None
    return sorted(cells)


def _grid_cells(g: dict[str, Any], room: int) -> list[Cell]:
    """The cells of one ``[[grid]]`` block (at most ``room`` of them), every value checked."""
    from gridweave.checks import MAX_SEED
    from gridweave.io.orientation import direction
    from gridweave.layout import METHODS, parse_size
    from gridweave.render import MAX_SPP
    from gridweave.volume import MAX_PLANES

    volume = "volumes" in g
    allowed = _VOLUME_KEYS if volume else _SCENE_KEYS
    if unknown := set(g) - allowed:
        raise UsageError(f"unknown keys {sorted(unknown)}; allowed: {sorted(allowed)}")
    names = _strings(g.get("volumes" if volume else "scenes"), "volumes" if volume else "scenes")
    methods = _strings(g.get("methods", ["interleaved"]), "methods")
    known = ("slices", "interleaved", "raymarch") if volume else METHODS
    if bad := [m for m in methods if m not in known]:
        raise UsageError(f"unknown methods {bad}; known: {', '.join(known)}")
    patterns = _strings(g.get("patterns", ["blue-noise"]), "patterns")
    counts = _ints(g.get("planes" if volume else "spp", [60] if volume else [4]), "planes" if volume else "spp",
                   1, MAX_PLANES if volume else MAX_SPP)
    tiles = _tiles(g.get("tiles", [2]), volume)
    seeds = _ints(g.get("seeds", [0]), "seeds", 0, MAX_SEED)
    w, h = parse_size(g.get("size", "256x256"))
    if volume:
        view = g.get("view", [0.0, -1.0, 0.0])
        if not (isinstance(view, list) and len(view) == 3 and all(isinstance(v, (int, float)) for v in view)):
            raise UsageError(f"view must be three numbers, got {view!r}")
        view_s = ",".join(f"{float(v):g}" for v in direction(view))
        ref = _one_int(g, "reference_planes", 2048, MAX_PLANES)
        filt = "box"
    else:
        view_s = ""
        ref = _one_int(g, "reference_spp", 0, MAX_SPP)
        filt = g.get("filter", "box")
        if not isinstance(filt, str):
            raise UsageError(f"filter must be a name like 'box' or 'tent:1.5', got {filt!r}")
    n_tiled = sum(m in ("interleaved", "raymarch") for m in methods)
    if len(names) * (n_tiled * len(tiles) + len(methods) - n_tiled) * len(patterns) * len(counts) * len(seeds) > room:
        raise UsageError(f"the sweep would hold more than the limit of {MAX_CELLS} cells")
    _check_grid(volume, names, methods, patterns, tiles if n_tiled else [1.0], (w, h), filt)
    cells = []
    for name in names:
        for m in methods:
            plain = m == "slices"
            tiled = m in ("interleaved", "raymarch")
            for p in ["zero"] if plain else patterns:
                for n in counts:
                    for t in tiles if tiled else [1.0]:
                        for s in seeds[:1] if plain else seeds:
                            cells.append(Cell("volume" if volume else "scene", name, m, p, n, t, s, w, h, filt,
                                              view_s, ref))
    return cells


def load_config(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a sweep's TOML file (a clear error for a missing or malformed file)."""
    from gridweave.errors import FormatError
    from gridweave.io import bounded

    p = Path(path)
    if not p.exists():
        raise UsageError(f"sweep configuration not found: {p}")
    if not p.is_file():
        raise UsageError(f"sweep configuration {p} is not a file")
    try:
        return tomllib.loads(bounded.read_text(p, MAX_CONFIG_BYTES))
    except FormatError as e:
        raise UsageError(str(e)) from None
    except tomllib.TOMLDecodeError as e:
        raise UsageError(f"{p}: not a valid TOML file: {e}") from None


@functools.lru_cache(maxsize=16)
def _reference(cell_kind: str, scene: str, width: int, height: int, view: str, samples: int) -> np.ndarray:
    """A cell's reference: plain slicing with ``samples`` planes for volumes; for scenes their
    exact or rendered reference (``samples`` per pixel when rendered, 0: the default)."""
    if cell_kind == "volume":
        from gridweave.volume import render_volume

        v = tuple(float(x) for x in view.split(","))
        return render_volume(scene, planes=samples, method="slices", size=(width, height), view=v)
    from gridweave.render import reference

    return reference(scene, (width, height), spp=samples or None)


def run_cell(cell: Cell) -> dict[str, Any]:
    """Render one cell and measure it against its reference: the cell's row of the table.

    Examples
    --------
    >>> row = run_cell(Cell("scene", "siemens-star", "interleaved", "blue-noise", 4, 2.0, 0, 16, 16))
    >>> sorted(k for k in row if k in METRICS)
    ['basis_seconds', 'neighbor_corr', 'rmse', 'seconds', 'visible_rmse']
    """
    from gridweave.metrics import compare

    ref = _reference(cell.kind, cell.scene, cell.width, cell.height, cell.view, cell.reference)
    basis = _generate_basis(cell)
    t0 = time.perf_counter()
    if cell.kind == "volume":
        from gridweave.volume import render_volume

        v = tuple(float(x) for x in cell.view.split(","))
        img = render_volume(cell.scene, planes=cell.spp, method=cell.method, tile=int(cell.tile),
                            size=(cell.width, cell.height), view=v, offsets=cell.pattern, seed=cell.seed)
    else:
        from gridweave.render import render

        img = render(cell.scene, cell.method, cell.spp, cell.tile, cell.pattern, (cell.width, cell.height),
                     cell.seed, cell.filter)
    seconds = time.perf_counter() - t0
    m = compare(img, ref, flip=False)
    row: dict[str, Any] = asdict(cell)
    row.update({k: float(m[k]) for k in METRICS if k not in ("seconds", "basis_seconds")})
    row["seconds"] = seconds
    row["basis_seconds"] = basis
    return row


def _generate_basis(cell: Cell) -> float:
    """Generate the ``interleaved-bn`` basis of a tiled scene cell ahead of its render (the
    core caches it per (n, tile, dims, seed), so the render finds it); its time in seconds."""
    if cell.kind != "scene" or cell.pattern != "interleaved-bn" or cell.method == "independent":
        return 0.0
    from gridweave import patterns
    from gridweave.render import Scene

    tile = int(cell.tile) if cell.method == "interleaved" and float(cell.tile).is_integer() else 1
    if cell.method == "interleaved" and tile != cell.tile:
        return 0.0  # a fractional tile: one set over the tile, generated by the render
    t0 = time.perf_counter()
    patterns.generate(cell.pattern, cell.spp * tile * tile, dims=Scene(cell.scene).dims, seed=cell.seed,
                      tile=tile)
    return time.perf_counter() - t0


def _frame(rows: list[dict[str, Any]]) -> Any:
    import pandas as pd

    df = pd.DataFrame(rows, columns=[*KEY_COLUMNS, *METRICS])
    return df.sort_values(list(KEY_COLUMNS), kind="stable").reset_index(drop=True)


def read_results(out: str | os.PathLike[str]) -> Any:
    """The results table of a sweep folder (empty when there is none yet)."""
    import pandas as pd

    path = Path(out) / RESULTS
    if not path.exists():
        return _frame([])
    from gridweave.errors import FormatError

    try:
        df = pd.read_parquet(path)
    except Exception as e:  # noqa: BLE001 - any unreadable table gets the same message
        raise FormatError(f"{path} is not a results table of a sweep ({e}); move it away to start anew") from None
    if missing := [k for k in KEY_COLUMNS if k not in df.columns]:
        raise FormatError(f"{path} is not a results table of a sweep (no columns {missing}); move it away to start "
                          "anew")
    for m in METRICS:  # a table from before a measurement was added: not measured
        if m not in df.columns:
            df[m] = np.nan
    return df


def _write(out: Path, rows: list[dict[str, Any]]) -> None:
    from gridweave.io.atomic import atomic_path

    with atomic_path(out / RESULTS) as tmp:
        _frame(rows).to_parquet(tmp, index=False)


def _cell_of(row: dict[str, Any]) -> Cell:
    types = {f.name: f.type for f in fields(Cell)}
    cast = {"str": str, "int": int, "float": float}
    return Cell(**{k: cast[types[k]](row[k]) for k in KEY_COLUMNS})


def _serial(cells: list[Cell]) -> Iterator[dict[str, Any]]:
    for c in cells:
        yield run_cell(c)


class _SyncCancelNoise(logging.Filter):
    """Drops the error that distributed's ``sync`` logs (through tornado) when a Ctrl-C arrives
    before the call it waits for has started: its cancel callback then finds no future to cancel
    (a ``NameError``, harmless: there is nothing to cancel)."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "sync.<locals>.cancel" not in record.getMessage()


@contextlib.contextmanager
def _silenced(name: str) -> Iterator[None]:
    """Mute the logger ``name`` (and its children) for the duration of the block."""
    log = logging.getLogger(name)
    level = log.level
    log.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        log.setLevel(level)


class _SchedulerGone(logging.Filter):
    """Drops the connection errors a worker of the sweep's own ``LocalCluster`` logs when the
    scheduler closes under a heartbeat in flight (a race of every close after a Ctrl-C or a failed
    cell): that scheduler goes away only when the command closes it, and the command reports why."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not (record.exc_info and isinstance(record.exc_info[1], OSError))


def dask_setup(worker: Any) -> None:
    """Dask's hook in every worker process of the sweep's ``LocalCluster`` (its ``preload``):
    ignore SIGINT there. A Ctrl-C on the terminal reaches the whole process group; the command
    alone handles it (keeps the finished cells, closes the cluster, exits 130), instead of every
    worker printing its own traceback. Dask's warnings in the workers (the tasks a closing
    cluster cancels) are muted too, and so are the connection errors of its closing scheduler
    (``_SchedulerGone``): a failed cell comes back to the command as its exception.

    Examples
    --------
    >>> import logging, signal
    >>> log = logging.getLogger("distributed")
    >>> before = signal.getsignal(signal.SIGINT), log.level
    >>> dask_setup(None)
    >>> signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    True
    >>> _ = signal.signal(signal.SIGINT, before[0]); log.setLevel(before[1])
    >>> for h in log.handlers + logging.getLogger("tornado").handlers:
    ...     h.filters = [f for f in h.filters if not isinstance(f, _SchedulerGone)]
    """
    logging.getLogger("distributed").setLevel(logging.ERROR)
    for name in ("distributed", "tornado"):  # the loggers that Dask gives handlers of their own
        for handler in logging.getLogger(name).handlers:
            if not any(isinstance(f, _SchedulerGone) for f in handler.filters):
                handler.addFilter(_SchedulerGone())
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def _dask(cells: list[Cell], scheduler: str | None, workers: int) -> Iterator[dict[str, Any]]:
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        # one thread a worker: the renders are multithreaded in Rust already
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                               preload=["gridweave.sweep"])
        client = Client(cluster)
    quiet: contextlib.AbstractContextManager[None] = contextlib.nullcontext()
    noise = _SyncCancelNoise()
    tornado_log = logging.getLogger("tornado.application")
    tornado_log.addFilter(noise)
    try:
        futures = [client.submit(run_cell, c, key="cell-" + hashlib.sha1(c.key.encode()).hexdigest(), pure=False)
                   for c in cells]
        for fut in as_completed(futures):
            yield fut.result()
            fut.release()
    except BaseException:
        # stopped early (Ctrl-C, a failed cell): the scheduler's and workers' reports of the
        # tasks that the closing cluster drops are expected, not news
        quiet = _silenced("distributed")
        raise
    finally:
        with quiet:
            client.close()
            if cluster is not None:
                cluster.close()
        tornado_log.removeFilter(noise)


def run(config: dict[str, Any], out: str | os.PathLike[str], *, scheduler: str | None = None, workers: int = 2,
        serial: bool = False, quiet: bool = True, flush_seconds: float = 5.0,
        progress: Callable[[Iterable[dict[str, Any]], int], Iterable[dict[str, Any]]] | None = None) -> Any:
    """Run a sweep into the folder ``out``; returns the results table (a pandas DataFrame).

    The cells already in ``out/results.parquet`` are skipped. ``serial=True`` runs the cells
    in this process, one after the other (the reference the distributed runs are tested
    against); otherwise they run on a Dask ``LocalCluster`` of ``workers`` processes or on the
    cluster at ``scheduler`` (``tcp://HOST:PORT``).

    Examples
    --------
    >>> import tempfile
    >>> cfg = {"grid": [{"scenes": ["siemens-star"], "methods": ["accumulation"], "spp": [2],
    ...                  "seeds": [0], "size": "16x16"}]}
    >>> d = tempfile.mkdtemp()
    >>> len(run(cfg, d, serial=True)), len(run(cfg, d, serial=True))
    (1, 1)
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"{out} is a file; the results go into a folder")
    cells = expand(config)
    done = read_results(out)
    rows = done.to_dict("records")
    try:
        have = {_cell_of(r).key for r in rows}
    except (TypeError, ValueError) as e:
        from gridweave.errors import FormatError

        raise FormatError(f"{out / RESULTS} holds a row that is not a cell ({e}); move it away to start anew") from None
    todo = [c for c in cells if c.key not in have]
    if workers < 1:
        raise UsageError(f"workers must be at least 1, got {workers}")
    if not todo:
        return _frame(rows)
    known = len(rows)
    stream = _serial(todo) if serial else _dask(todo, scheduler, workers)
    if progress is not None:
        stream = iter(progress(stream, len(todo)))
    last = time.monotonic()
    try:
        for row in stream:
            rows.append(row)
            if time.monotonic() - last > flush_seconds:
                _write(out, rows)
                last = time.monotonic()
    finally:
        if len(rows) > known:  # what finished is kept, also on Ctrl-C or a failed cell
            _write(out, rows)
    return _frame(rows)


def summary(df: Any) -> Any:
    """Mean, minimum and maximum over seeds of every measurement, per cell without its seed.

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame([{"kind": "scene", "scene": "a", "method": "m", "pattern": "p", "spp": 4,
    ...                     "tile": 1.0, "seed": s, "width": 8, "height": 8, "filter": "box", "view": "",
    ...                     "reference": 0, "rmse": r, "visible_rmse": r, "neighbor_corr": 0.0,
    ...                     "seconds": 0.1, "basis_seconds": 0.0} for s, r in [(0, 1.0), (1, 3.0)]])
    >>> float(summary(df)["visible_rmse_mean"].iloc[0]), int(summary(df)["seeds"].iloc[0])
    (2.0, 2)
    """
    keys = [k for k in KEY_COLUMNS if k != "seed"]
    g = df.groupby(keys, sort=True, dropna=False)
    res = g[list(METRICS)].agg(["mean", "min", "max"])
    res.columns = [f"{a}_{b}" for a, b in res.columns]
    res["seeds"] = g.size()
    return res.reset_index()


def plot(df: Any, out: str | os.PathLike[str]) -> list[Path]:
    """Plots of a sweep into ``out``: per scene, visible RMSE against spp (each method and
    pattern, interleaved at its best tile), and against the tile size the visible RMSE, the
    neighbour correlation and the render time (interleaved, each spp and pattern; the tile-less
    methods' visible RMSE as flat lines), the mean over seeds with the seeds' range.
    Returns the files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gridweave.io.atomic import atomic_path

    def bars(ax: Any, x: Any, t: Any, col: str, label: str) -> None:
        yerr = [t[f"{col}_mean"] - t[f"{col}_min"], t[f"{col}_max"] - t[f"{col}_mean"]]
        ax.errorbar(x, t[f"{col}_mean"], yerr=yerr, marker="o", capsize=3, label=label)

    s = summary(df)
    written: list[Path] = []
    for scene, d in s.groupby("scene"):
        fig, axes = plt.subplots(2, 2, figsize=(11, 8.4))
        a, b, c, t_ax = axes.ravel()
        for (method, pattern), e in d.groupby(["method", "pattern"]):
            best = e.loc[e.groupby("spp")["visible_rmse_mean"].idxmin()].sort_values("spp")
            bars(a, best["spp"], best, "visible_rmse", f"{method}, {pattern}")
            tiled = e[e["method"].isin(["interleaved", "raymarch"])]
            for spp, t in tiled.groupby("spp"):
                t = t.sort_values("tile")
                if len(t) > 1:
                    label = f"{method}, {pattern}, {spp}"
                    bars(b, t["tile"], t, "visible_rmse", label)
                    bars(c, t["tile"], t, "neighbor_corr", label)
                    bars(t_ax, t["tile"], t, "seconds", label)
            if method not in ("interleaved", "raymarch"):
                for _, t in e.groupby("spp"):
                    b.axhline(float(t["visible_rmse_mean"].iloc[0]), ls="--", lw=0.8, color="grey")
        unit = "planes" if (d["kind"] == "volume").any() else "spp"
        a.set(xscale="log", yscale="log", xlabel=unit, ylabel="visible RMSE (σ = 1 px)",
              title=f"{scene}: against {unit} (interleaved: best tile)")
        b.set(xscale="log", yscale="log", xlabel="tile (px)", ylabel="visible RMSE (σ = 1 px)",
              title=f"{scene}: against the tile (dashed: no tile)")
        c.set(xscale="log", xlabel="tile (px)", ylabel="neighbour correlation of the error",
              title=f"{scene}: neighbour correlation")
        t_ax.set(xscale="log", yscale="log", xlabel="tile (px)", ylabel="render time (s)",
                 title=f"{scene}: render time (the basis apart)")
        for ax in axes.ravel():
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7)
            ax.grid(True, which="both", alpha=0.3)
        fig.tight_layout()
        path = Path(out) / f"{scene}.png"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110, format="png")
        plt.close(fig)
        written.append(path)
    return written
