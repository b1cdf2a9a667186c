"""``gridweave bench WHAT``: speed as ratios measured side by side in one run (:mod:`gridweave.bench`)."""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from gridweave import bench
from gridweave.errors import UsageError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="benchmarks (ratios measured in one run)",
                       description="Benchmarks: " + "; ".join(f"{k}: {v[2]}" for k, v in bench.BENCHES.items()),
                       epilog="example: gridweave bench periodogram --json")
    p.add_argument("what", choices=[*bench.BENCHES, "all"])
    p.add_argument("--json", action="store_true")
    p.add_argument("--quick", action="store_true", help="smaller sizes")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--volume", default=None,
                   help="volume benchmark: the volume file (default CThead.nhdr in the shared data beside "
                        "the checkout, else the built-in phantom)")
    p.add_argument("--view", default=None,
                   help="volume benchmark: direction to the eye, X,Y,Z or anatomical words (default 0,-1,0)")
    p.add_argument("--up", default=None,
                   help="volume benchmark: image up, X,Y,Z or words (default superior; CThead's own 0,0,-1)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from gridweave.cli.progress import track

    names = list(bench.BENCHES) if args.what == "all" else [args.what]
    volume_options: dict[str, Any] = {}
    for flag in ("volume", "view", "up"):
        if getattr(args, flag) is not None and "volume" not in names:
            raise UsageError(f"--{flag} is for the volume benchmark (gridweave bench volume), not {args.what}")
    if args.volume is not None:
        from gridweave.volume import load_volume

        volume_options["volume"] = load_volume(args.volume)  # a bad file fails here, before any benchmark runs
    from gridweave.io.orientation import direction

    volume_options.update({flag: direction(getattr(args, flag)) for flag in ("view", "up")
                           if getattr(args, flag) is not None})
    out: dict[str, Any] = {"machine": bench.machine()}
    for name in track(names, "benchmarks", quiet=args.json or args.quiet):
        options = volume_options if name == "volume" else {}
        out[name] = bench.run(name, quick=args.quick, **options)
    if args.json:
        print(json.dumps(out, indent=2, default=lambda o: float(o) if isinstance(o, np.floating) else str(o)))
    else:
        for name in names:
            print(f"== {name}")
            for row in out[name]["rows"]:
                print("  " + "  ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()))
    return 0
