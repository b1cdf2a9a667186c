"""Where a volume's voxels lie: the affine of a file and the one canonical frame.

Every file format says (or implies) an *affine*: the 4 x 4 matrix from voxel indices (i, j, k),
i fastest, to world millimetres in **RAS+** (x to the subject's Right, y Anterior, z Superior),
the frame of NIfTI and nibabel. NRRD spaces (``left-posterior-superior``, ...) are turned into
RAS+ by the readers. A loaded :class:`~gridweave.volume.Volume` is brought to the **canonical
frame**: its array axes (x, y, z) point R, A, S, reached from the file's order by axis
permutations and flips only (no resampling), the axis of each voxel index chosen as the world
axis it is closest to, as nibabel's ``as_closest_canonical`` does. The file's own affine is
kept in ``Volume.meta["affine"]``; ``meta["axcodes"]`` names its orientation (``"LPS"``, ...).

So the renderer's view and up vectors are anatomical: ``anterior`` = (0, 1, 0) looks at the
face, ``superior`` = (0, 0, 1) is up. :func:`direction` reads such words.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gridweave.errors import FormatError, UsageError

#: Anatomical direction words in the canonical RAS+ frame.
DIRECTIONS: dict[str, tuple[float, float, float]] = {
    "right": (1.0, 0.0, 0.0), "left": (-1.0, 0.0, 0.0),
    "anterior": (0.0, 1.0, 0.0), "posterior": (0.0, -1.0, 0.0),
    "superior": (0.0, 0.0, 1.0), "inferior": (0.0, 0.0, -1.0),
}
_ALIASES = {"front": "anterior", "back": "posterior", "up": "superior", "down": "inferior",
            "top": "superior", "bottom": "inferior", "r": "right", "l": "left", "a": "anterior",
            "p": "posterior", "s": "superior", "i": "inferior"}
#: The volumes whose files do not say how they lie, framed in their own axes: (view, up).
#: In these CT heads z runs from the crown down.
UNORIENTED: dict[str, tuple[tuple[float, float, float], tuple[float, float, float] | None]] = {
    "CThead": ((0.0, -1.0, 0.0), (0.0, 0.0, -1.0)),
    "headsq": ((0.0, -1.0, 0.0), (0.0, 0.0, -1.0)),
    "phantom": ((0.0, -1.0, 0.5), None),
}
_LETTERS = ("LR", "PA", "IS")  # (negative, positive) letter of each RAS+ axis


def unoriented_framing(name: str) -> tuple[tuple[float, float, float], tuple[float, float, float] | None] | None:
    """The (view, up) of a known volume of :data:`UNORIENTED` from its file name or source
    (``".../CThead.nhdr"``, ``"phantom:256"``); None for any other.

    Examples
    --------
    >>> unoriented_framing("/data/CThead.nhdr"), unoriented_framing("phantom:64")
    (((0.0, -1.0, 0.0), (0.0, 0.0, -1.0)), ((0.0, -1.0, 0.5), None))
    >>> unoriented_framing("brain.nii.gz") is None
    True
    """
    return UNORIENTED.get(name.replace("\\", "/").rsplit("/", 1)[-1].split(".")[0].split(":")[0])


def direction(text: str | tuple[float, float, float] | list[float]) -> tuple[float, float, float]:
    """A direction: three numbers (``"0,-1,0"`` or a sequence) or anatomical words, one or a
    sum (``"anterior"``, ``"left+superior"``, ``"a"``), in the canonical RAS+ frame.

    Examples
    --------
    >>> direction("anterior"), direction("left+superior"), direction("1,0,0.5")
    ((0.0, 1.0, 0.0), (-1.0, 0.0, 1.0), (1.0, 0.0, 0.5))
    """
    if not isinstance(text, str):
        try:
            v = tuple(float(c) for c in text)
        except (TypeError, ValueError):
            raise UsageError(f"a direction must be three numbers or anatomical words, got {text!r}") from None
    elif any(c.isalpha() for c in text):
        acc = np.zeros(3)
        for word in text.lower().replace(" ", "").split("+"):
            word = _ALIASES.get(word, word)
            if word not in DIRECTIONS:
                raise UsageError(f"unknown direction {word!r}; use three numbers like 0,-1,0 or "
                                 f"{', '.join(DIRECTIONS)} (joined with +)")
            acc += DIRECTIONS[word]
        v = tuple(float(c) for c in acc)
    else:
        try:
            v = tuple(float(c) for c in text.split(","))
        except ValueError:
            raise UsageError(f"a direction must be three numbers like 0,-1,0 or anatomical words, "
                             f"got {text!r}") from None
    if len(v) != 3 or not all(np.isfinite(v)) or not any(v):
        raise UsageError(f"a direction must be a non-zero 3-vector, got {text!r}")
    return v  # type: ignore[return-value]


def axis_assignment(affine: np.ndarray) -> list[tuple[int, int]]:
    """For each voxel axis (i, j, k), the RAS+ world axis it is closest to and the sign.

    Voxel axes are taken strongest first; each gets the world axis of its largest remaining
    component, and that world axis is then used up (the greedy choice of nibabel's
    ``io_orientation``, on the orthogonal matrix closest to the normalised direction matrix).

    Examples
    --------
    >>> import numpy as np
    >>> axis_assignment(np.diag([-1.0, 2.0, 0.5, 1.0]))
    [(0, -1), (1, 1), (2, 1)]
    """
    m = np.asarray(affine, dtype=np.float64)[:3, :3]
    norms = np.linalg.norm(m, axis=0)
    if not np.all(np.isfinite(m)) or np.any(norms <= 0):
        raise FormatError(f"the voxel-to-world matrix {m.tolist()} is degenerate (a zero or non-finite axis)")
    u, _, vt = np.linalg.svd(m / norms)
    r = u @ vt  # the closest orthogonal matrix: shears and rounding do not sway the choice
    order = np.argsort(-np.max(np.abs(r), axis=0), kind="stable")
    out: list[tuple[int, int] | None] = [None, None, None]
    free = [True, True, True]
    for vox in order:
        col = np.where(free, np.abs(r[:, vox]), -1.0)
        world = int(np.argmax(col))
        free[world] = False
        out[vox] = (world, -1 if r[world, vox] < 0 else 1)
    return out  # type: ignore[return-value]


def axcodes(affine: np.ndarray) -> str:
    """The orientation letters of an affine: where each voxel axis points (``"RAS"``, ``"LPS"``).

    Examples
    --------
    >>> import numpy as np
    >>> axcodes(np.diag([-1.0, -1.0, 1.0, 1.0]))
    'LPS'
    """
    return "".join(_LETTERS[w][1 if s > 0 else 0] for w, s in axis_assignment(affine))


def to_canonical(array: np.ndarray, affine: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """An array in C order (z, y, x) and its affine, brought to the canonical RAS+ frame by axis
    permutations and flips (views, no copy); returns the array and its new affine.

    Examples
    --------
    >>> import numpy as np
    >>> a = np.arange(8).reshape(2, 2, 2)            # (z, y, x)
    >>> b, aff = to_canonical(a, np.diag([-1.0, 1.0, 1.0, 1.0]))   # x runs to the left
    >>> b[0, 0].tolist(), aff[0, 0], aff[0, 3]
    ([1, 0], np.float64(1.0), np.float64(-1.0))
    """
    aff = np.asarray(affine, dtype=np.float64)
    assign = axis_assignment(aff)
    vol = np.asarray(array).transpose(2, 1, 0)  # (i, j, k)
    dims = vol.shape
    t = np.zeros((4, 4))
    t[3, 3] = 1.0
    perm = [0, 0, 0]
    for vox, (world, sign) in enumerate(assign):
        if sign < 0:
            vol = np.flip(vol, axis=vox)
        perm[world] = vox
        # new index along `world` -> old index along `vox`
        t[vox, world] = float(sign)
        t[vox, 3] = dims[vox] - 1.0 if sign < 0 else 0.0
    vol = vol.transpose(perm)
    return vol.transpose(2, 1, 0), aff @ t


def spacing_of(affine: np.ndarray) -> tuple[float, float, float]:
    """The voxel spacing (lengths of the affine's three columns).

    Examples
    --------
    >>> import numpy as np
    >>> spacing_of(np.diag([-2.0, 1.0, 3.0, 1.0]))
    (2.0, 1.0, 3.0)
    """
    s = np.linalg.norm(np.asarray(affine, dtype=np.float64)[:3, :3], axis=0)
    return float(s[0]), float(s[1]), float(s[2])


def describe(affine: np.ndarray) -> dict[str, Any]:
    """What ``Volume.meta`` keeps of a file's orientation: its affine and orientation letters."""
    aff = np.asarray(affine, dtype=np.float64)
    return {"affine": aff.tolist(), "axcodes": axcodes(aff)}
