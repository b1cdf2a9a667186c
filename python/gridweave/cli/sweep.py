"""``gridweave sweep CONFIG.toml [--out DIR] [--scheduler tcp://HOST:PORT] [--workers N]``."""

from __future__ import annotations

import argparse
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="run a grid of renders on Dask distributed into one Parquet table and plots",
        description="Render every cell of a sweep configuration (scenes or volumes x methods x patterns x "
        "spp x tiles x seeds, see docs/sweeps.md) on a Dask LocalCluster or a running scheduler, measure "
        "each against its reference and keep the results in DIR/results.parquet, with DIR/summary.csv "
        "(mean, min and max over seeds) and one plot per scene. Cells already in the table are skipped.",
        epilog="example: gridweave sweep sweeps/targets.toml --out out/sweeps/targets --workers 2",
    )
    p.add_argument("config", help="sweep configuration (.toml)")
    p.add_argument("--out", help="results folder (default out/sweeps/<config name>)")
    p.add_argument("--scheduler", help="address of a running Dask scheduler, tcp://HOST:PORT "
                   "(default: a LocalCluster on this machine)")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    p.add_argument("--serial", action="store_true", help="run the cells in this process, without Dask")
    p.add_argument("--no-plots", action="store_true", help="only the table and the summary")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from gridweave import sweep
    from gridweave.cli.progress import status, track
    from gridweave.errors import UsageError
    from gridweave.io.atomic import atomic_path

    if args.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {args.workers}")
    # each worker is a process with its own copy of the renderers: more than a few per CPU
    # thread only costs memory (every render is multithreaded already)
    most = 4 * (os.cpu_count() or 1)
    if args.workers > most and not args.scheduler:
        raise UsageError(f"--workers {args.workers} is more than 4 per CPU thread ({most} here)")
    if args.scheduler:
        _check_address(args.scheduler)
    config = sweep.load_config(args.config)
    out = Path(args.out) if args.out else Path("out") / "sweeps" / Path(args.config).stem
    cells = sweep.expand(config)

    def progress(rows: Iterable[dict[str, Any]], total: int) -> Iterable[dict[str, Any]]:
        return track(rows, f"sweep ({total} of {len(cells)} cells to render)", args.quiet, total=total)

    df = sweep.run(config, out, scheduler=args.scheduler, workers=args.workers, serial=args.serial,
                   quiet=args.quiet, progress=progress)
    with atomic_path(out / "summary.csv") as tmp:
        sweep.summary(df).to_csv(tmp, index=False)
    if not args.no_plots:
        sweep.plot(df, out)
    status(f"{len(df)} cells in {out / sweep.RESULTS}", args.quiet)
    return 0


def _check_address(address: str) -> None:
    """Refuse a scheduler address that Dask cannot parse, before anything connects.

    Examples
    --------
    >>> _check_address("tcp://10.0.0.1:8786")
    >>> _check_address("10.0.0.1")
    Traceback (most recent call last):
    ...
    gridweave.errors.UsageError: --scheduler '10.0.0.1': missing port number in address '10.0.0.1' (use tcp://HOST:PORT)
    """
    from distributed.comm import parse_address
    from distributed.comm.addressing import parse_host_port
    from distributed.comm.registry import get_backend

    from gridweave.errors import UsageError

    try:
        scheme, loc = parse_address(address)
        get_backend(scheme)
        if scheme in ("tcp", "tls"):
            parse_host_port(loc)
    except (ValueError, TypeError) as e:
        raise UsageError(f"--scheduler {address!r}: {e} (use tcp://HOST:PORT)") from None
