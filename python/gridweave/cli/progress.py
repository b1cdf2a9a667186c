"""Progress on a terminal (rich), silence when piped or with --quiet."""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator
from typing import TypeVar

T = TypeVar("T")


def enabled(quiet: bool) -> bool:
    """True when progress should be drawn: stderr is a terminal and not --quiet."""
    return not quiet and sys.stderr.isatty()


def track(items: Iterable[T], description: str, quiet: bool, total: int | None = None) -> Iterator[T]:
    """Iterate with a rich progress bar when enabled.

    Examples
    --------
    >>> list(track([1, 2], "work", quiet=True))
    [1, 2]
    """
    if not enabled(quiet):
        yield from items
        return
    from rich.console import Console
    from rich.progress import track as rich_track

    # on stderr, the stream enabled() checked, so stdout (--json, data) stays clean
    yield from rich_track(items, description=description, total=total, transient=True,
                          console=Console(stderr=True))


def status(message: str, quiet: bool) -> None:
    """One line of status on stderr unless quiet or piped."""
    if enabled(quiet):
        print(message, file=sys.stderr)
