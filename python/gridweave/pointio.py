"""Point-set files: utk's text format (one point a line, coordinates separated by spaces,
sets separated by a line ``#``), NumPy ``.npy`` and JSON. Every reader checks the shape and
the values, so a malformed file gives one clear error."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from gridweave.errors import FormatError, UsageError
from gridweave.files import atomic_path

FORMATS: tuple[str, ...] = (".txt", ".npy", ".json")


def _validate(sets: list[np.ndarray], where: str) -> list[np.ndarray]:
    if not sets:
        raise FormatError(f"{where}: no points")
    dims = sets[0].shape[1] if sets[0].ndim == 2 else -1
    for i, s in enumerate(sets):
        if s.ndim != 2 or s.shape[0] == 0:
            raise FormatError(f"{where}: point set {i} is empty or not a 2-D table")
        if s.shape[1] != dims:
            raise FormatError(f"{where}: point set {i} has {s.shape[1]} dimensions, set 0 has {dims}")
        if not np.all(np.isfinite(s)):
            raise FormatError(f"{where}: point set {i} contains NaN or infinite values")
        bad = (s < 0) | (s >= 1)
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            raise FormatError(f"{where}: point {row} of set {i} has a value outside [0, 1): {s[row].tolist()}")
    return sets


def _read_txt(path: Path) -> list[np.ndarray]:
    sets: list[list[list[float]]] = [[]]
    width = None
    for lineno, line in enumerate(path.read_text().splitlines(), 1):
        t = line.strip()
        if not t:
            continue
        if t.startswith("#"):
            if sets[-1]:
                sets.append([])
            continue
        try:
            row = [float(v) for v in t.replace(",", " ").split()]
        except ValueError:
            raise FormatError(f"{path}:{lineno}: not a row of numbers: {t[:60]!r}") from None
        if width is None:
            width = len(row)
        elif len(row) != width:
            raise FormatError(f"{path}:{lineno}: {len(row)} coordinates, earlier rows have {width}")
        sets[-1].append(row)
    if not sets[-1]:
        sets.pop()
    return [np.array(s, dtype=np.float64) for s in sets]


def read_points(path: str | os.PathLike[str]) -> list[np.ndarray]:
    """Read every point set of a file.

    Returns
    -------
    list of numpy.ndarray
        One ``(n, d)`` array per set.

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "p.txt"
    >>> _ = f.write_text("0.1 0.2\\n0.3 0.4\\n#\\n0.5 0.6\\n")
    >>> [s.shape for s in read_points(f)]
    [(2, 2), (1, 2)]
    """
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"no such point file: {p}")
    ext = p.suffix.lower()
    try:
        if ext == ".txt" or ext == ".dat" or ext == ".pts":
            sets = _read_txt(p)
        elif ext == ".npy":
            a = np.load(p, allow_pickle=False)
            if a.dtype.kind not in "fiu":
                raise FormatError(f"{p}: array of type {a.dtype} is not numeric")
            sets = [a[i] for i in range(a.shape[0])] if a.ndim == 3 else [np.atleast_2d(a)]
        elif ext == ".json":
            doc = json.loads(p.read_text())
            if isinstance(doc, dict):
                doc = doc.get("sets", [doc.get("points")])
            if doc and isinstance(doc[0], (int, float)):
                raise FormatError(f"{p}: expected a list of points (lists of numbers)")
            if doc and doc[0] and isinstance(doc[0][0], (int, float)):
                doc = [doc]
            sets = []
            for s in doc:
                widths = {len(r) for r in s} if s else set()
                if len(widths) > 1:
                    raise FormatError(f"{p}: rows of different lengths {sorted(widths)}")
                sets.append(np.array(s, dtype=np.float64))
        else:
            raise UsageError(f"{p}: unknown point format {ext!r}; use one of {', '.join(FORMATS)}")
    except (ValueError, TypeError, IndexError, KeyError, EOFError) as e:
        if isinstance(e, (FormatError, UsageError)):
            raise
        raise FormatError(f"{p}: not a valid {ext} point file ({e})") from None
    return _validate([np.asarray(s, dtype=np.float64) for s in sets], str(p))


def write_points(path: str | os.PathLike[str], sets: np.ndarray | list[np.ndarray]) -> Path:
    """Write one point set (an array) or several (a list) atomically.

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "p.json"
    >>> _ = write_points(f, np.array([[0.25, 0.5]]))
    >>> read_points(f)[0].tolist()
    [[0.25, 0.5]]
    """
    p = Path(path)
    ext = p.suffix.lower()
    if ext not in FORMATS:
        raise UsageError(f"{p}: unknown point format {ext!r}; use one of {', '.join(FORMATS)}")
    lst = [sets] if isinstance(sets, np.ndarray) and sets.ndim == 2 else list(sets)
    lst = _validate([np.asarray(s, dtype=np.float64) for s in lst], str(p))
    with atomic_path(p) as tmp:
        if ext == ".txt":
            chunks = ["\n".join(" ".join(repr(float(v)) for v in row) for row in s) for s in lst]
            tmp.write_text("\n#\n".join(chunks) + "\n")
        elif ext == ".npy":
            arr = lst[0] if len(lst) == 1 else np.stack(lst)
            with open(tmp, "wb") as fh:
                np.save(fh, arr)
        else:
            doc = {"sets": [s.tolist() for s in lst]} if len(lst) > 1 else {"points": lst[0].tolist()}
            tmp.write_text(json.dumps(doc))
    return p
