"""Running the ``gridweave`` command in-process the way the bad-input tests need it."""

from __future__ import annotations

import warnings

from gridweave.cli import main


def run_strict(argv: list[str]) -> int:
    """The exit status of ``gridweave ARGV``, any warning raised as an error (a refused input
    must say so in its one error line, not in a warning beside it)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            return main(argv)
        except SystemExit as e:  # argparse's own usage errors
            return int(e.code or 0)
