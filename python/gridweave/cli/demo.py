"""``gridweave demo --out DIR``: the main job, every figure at a quick size."""

from __future__ import annotations

import argparse

from gridweave import figures
from gridweave.cli.progress import track


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="make every figure at a quick size",
                       epilog="example: gridweave demo --out out/report")
    p.add_argument("--out", default="out/report", help="output folder")
    p.add_argument("--full", action="store_true", help="paper-size images")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    for name in track(list(figures.FIGURES), "figures", args.quiet):
        figures.make(name, args.out, quick=not args.full, quiet=True)
    print(f"figures {', '.join(figures.FIGURES)} written to {args.out}/")
    return 0
