"""``gridweave pattern KIND -n N [-d D] [--seed S] [--sets K] [--tile M] -o FILE``."""

from __future__ import annotations

import argparse

from gridweave import patterns
from gridweave.io import pointsets


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "pattern",
        help="generate a basis pattern",
        description="Generate a basis pattern and write it as .txt (utk), .npy or .json.",
        epilog="example: gridweave pattern blue-noise -n 1024 --seed 3 -o bn.txt",
    )
    p.add_argument("kind", help=f"one of: {', '.join(patterns.KINDS)}")
    p.add_argument("-n", type=int, required=True, help="number of points")
    p.add_argument("-d", "--dims", type=int, default=2, help="dimension (default 2)")
    p.add_argument("-s", "--seed", type=int, default=0, help="seed (default 0)")
    p.add_argument("--sets", type=int, default=1, help="number of point sets, seeds S, S+1, ...")
    p.add_argument("--tile", type=int, default=1,
                   help="tile in whole pixels the pattern is made for (interleaved-bn; default 1)")
    p.add_argument("--no-randomize", action="store_true", help="textbook low-discrepancy sets")
    p.add_argument("-o", "--output", required=True, help="output file (.txt, .npy, .json, .bin, .pspec, .f32)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from gridweave.errors import UsageError

    if args.sets < 1:
        raise UsageError(f"--sets must be at least 1, got {args.sets}")
    if args.sets > 1 and args.sets * max(args.n, 1) > patterns.MAX_POINTS:
        # one file holds every set: their points together stay within one pattern's limit
        raise UsageError(f"--sets {args.sets} of {args.n} points is more than the limit of {patterns.MAX_POINTS} "
                         "points in one file")
    from gridweave.cli.progress import NativeBar, track

    with NativeBar(f"{args.kind} relaxation", args.quiet or args.sets > 1) as bar:
        sets = [
            patterns.generate(args.kind, args.n, args.dims, args.seed + i, not args.no_randomize, tile=args.tile,
                              progress=bar)
            for i in track(range(args.sets), f"{args.kind} sets", args.quiet or args.sets == 1, total=args.sets)
        ]
    pointsets.write_points(args.output, sets if args.sets > 1 else sets[0])
    return 0
