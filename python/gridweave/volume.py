"""Volumes: the :class:`Volume` type, built-in synthetic volumes, loading (the file formats are
in :mod:`gridweave.io.volumes`), transfer functions and rendering by texture-based slicing,
interleaved slicing or ray marching (the renderers are in Rust; this module wraps them).

A :class:`Volume` holds the voxels in their stored type (uint8, uint16, int16 or float32; other
types are converted once) in C order (z, y, x), the window of stored values that the transfer
function's 0 and 1 stand for (by default the data's range), the voxel spacing (sx, sy, sz) and
what the file said. The renderers interpolate the stored values and fold the window into the
transfer function's lookup (see docs/volume.md), so no normalised copy is ever made.

NaN policy: a volume with NaN voxels is refused (:class:`~gridweave.errors.FormatError`) unless
``nan="zero"`` is given, which maps them to the bottom of the window (0 after normalisation).
"""

from __future__ import annotations

import json
import numbers
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gridweave import _native, checks
from gridweave.errors import FormatError, UsageError, usage_errors
from gridweave.io import orientation
from gridweave.io.atomic import STDIO, input_path
from gridweave.io.volumes import check_spacing, dtype_name, pick_volume, read_volume_file
from gridweave.layout import parse_size

BUILTINS: dict[str, int] = {"mlobb": 41, "phantom": 128}
#: The volume methods and the depth-offset kinds, as the core names them.
METHODS: tuple[str, ...] = tuple(_native.VOLUME_METHODS)
OFFSETS: tuple[str, ...] = tuple(_native.DEPTH_OFFSETS)
#: The core's limits: most planes of a render, largest interleaving tile side.
MAX_PLANES: int = int(_native.MAX_PLANES)
MAX_TILE: int = int(_native.MAX_TILE)


@dataclass(eq=False)
class Volume:
    """A 3-D scalar field in its stored type, with the window of values the transfer function
    spans and its voxel spacing.

    The values live in one native copy made at construction (float data is checked for NaN there,
    once); ``data`` is a read-only view of it (NumPy refuses to make it writable), so the block
    ranges of empty-space skipping always describe the values rendered. Assigning ``data`` or
    ``window`` makes a new copy. uint8, uint16, int16 and float32 are kept as they are; int8 is
    widened to int16; other real types are converted to float32 once.

    Attributes
    ----------
    data : (nz, ny, nx) uint8, uint16, int16 or float32, C-contiguous, read-only
    spacing : (sx, sy, sz) voxel spacing (physical units)
    name : where it came from
    source_dtype : the file's type (``uint16``, ...), with byte order for multi-byte types
    value_range : (min, max) of the stored values (after any NIfTI scaling)
    window : the (low, high) values of ``data`` that the transfer function's 0 and 1 stand for;
        values outside it take the transfer function's end colours
    tf : the suggested transfer-function preset

    Examples
    --------
    >>> import numpy as np
    >>> v = Volume.from_array(np.arange(24, dtype=np.uint8).reshape(2, 3, 4), spacing=(1, 1, 2))
    >>> v.dims, v.data.dtype.name, v.window, float(v.normalised().max())
    ((4, 3, 2), 'uint8', (0.0, 23.0), 1.0)
    """

    data: np.ndarray
    spacing: tuple[float, float, float] = (1.0, 1.0, 1.0)
    name: str = "array"
    source_dtype: str = "float32"
    value_range: tuple[float, float] = (0.0, 1.0)
    window: tuple[float, float] = (0.0, 1.0)
    tf: str = "ct-skin-bone"
    meta: dict[str, Any] = field(default_factory=dict)
    _ranges: np.ndarray | None = field(default=None, init=False, repr=False, compare=False)
    _stored: Any = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        self._store()

    def __setattr__(self, name: str, value: Any) -> None:
        super().__setattr__(name, value)
        if name in ("data", "window") and self.__dict__.get("_stored") is not None:
            self._store()  # the native copy follows the values and the window

    def _store(self) -> None:
        """Make the native copy of ``data`` (in its stored type) with ``window``."""
        lo, hi = window_pair(self.window)
        if isinstance(self.data, _native.StoredVolume) and self.data.window == (lo, hi):
            self._keep(self.data)  # made natively (the built-ins): no copy
            return
        a = storable(self.data)
        if not (np.isfinite(lo) and np.isfinite(hi)) or hi < lo:
            raise UsageError(f"a volume's window needs finite low <= high, got {lo}, {hi}")
        if hi == lo and a.size and float(a.max()) > lo:
            # (normalised() maps everything to 0 then; a wider window would render values above)
            raise UsageError(f"the window's high end must exceed its low end, got {lo}, {hi}")
        # a constant volume's window (low == high): every value is at most low, index 0
        window = (lo, hi if hi > lo else lo + max(1.0, abs(lo)))
        try:  # the window is an argument (usage); what the constructor refuses then is the data
            _native.check_window(*window)
        except ValueError as e:
            raise UsageError(str(e)) from None
        try:
            stored = _native.StoredVolume(a, window)
        except ValueError as e:
            raise FormatError(f"{self.name}: {e}") from None
        self._keep(stored)

    def _keep(self, stored: Any) -> None:
        """Hold ``stored`` as the native copy, ``data`` its read-only view (no new copy)."""
        object.__setattr__(self, "_stored", stored)
        object.__setattr__(self, "data", stored.data)
        object.__setattr__(self, "_ranges", None)

    def __getstate__(self) -> dict[str, Any]:
        # the native copy does not pickle: the values travel as an array and are copied again
        return {**self.__dict__, "_stored": None, "_ranges": None}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._store()

    def normalised(self) -> np.ndarray:
        """The values mapped by the window to [0, 1] (clipped), as a new float32 array: what the
        transfer function reads, for displays and for peers that take normalised floats.

        Examples
        --------
        >>> import numpy as np
        >>> Volume.from_array(np.array([[[0, 2], [4, 8]]] * 2, np.uint8), window=(0, 4)).normalised()[0].tolist()
        [[0.0, 0.5], [1.0, 1.0]]
        """
        lo, hi = (float(w) for w in self.window)
        return _normalise(self.data, lo, hi)

    def block_ranges(self) -> np.ndarray:
        """(min, max) stored value of each 8^3 block (for empty-space skipping), computed once.

        Examples
        --------
        >>> builtin("mlobb", 17).block_ranges().shape
        (8, 2)
        """
        if self._ranges is None:
            object.__setattr__(self, "_ranges", self._stored.block_ranges())
        return self._ranges

    @classmethod
    def from_nibabel(cls, img: Any, *, window: tuple[float, float] | None = None, nan: str = "error",
                     volume_index: int | None = None, tf: str = "mr-head") -> Volume:
        """A volume from a nibabel image (NIfTI, MGH, ...): its scaled data and its affine,
        brought to the canonical RAS+ frame as :func:`load_volume` does.

        Examples
        --------
        >>> import numpy as np, nibabel
        >>> img = nibabel.Nifti1Image(np.zeros((4, 3, 2), np.float32), np.diag([-1.0, 1, 1, 1]))
        >>> v = Volume.from_nibabel(img)
        >>> v.dims, v.meta["axcodes"]
        ((4, 3, 2), 'LAS')
        """
        data = np.asanyarray(img.dataobj)
        if data.ndim == 4:
            data = data[..., pick_volume(volume_index, data.shape[3], "the image")]
        elif data.ndim != 3:
            raise UsageError(f"a volume needs a 3-D (or 4-D) image, got shape {data.shape}")
        arr = np.ascontiguousarray(data.transpose(2, 1, 0))  # nibabel's (i, j, k) to (z, y, x)
        meta: dict[str, Any] = {"format": "nibabel", "dtype": dtype_name(data.dtype),
                                "affine_source": "nibabel image affine"}
        aff = np.asarray(img.affine, dtype=np.float64)
        return _placed(arr, aff, orientation.spacing_of(aff), None, window, nan, "nibabel image", tf, meta)

    @classmethod
    def from_sitk(cls, img: Any, *, window: tuple[float, float] | None = None, nan: str = "error",
                  tf: str = "ct-skin-bone") -> Volume:
        """A volume from a SimpleITK image: its voxels, spacing, origin and direction (ITK's LPS
        world, turned into RAS+), brought to the canonical frame as :func:`load_volume` does."""
        import SimpleITK as sitk  # noqa: N813 - the library's own name

        if img.GetDimension() != 3:
            raise UsageError(f"a volume needs a 3-D image, got {img.GetDimension()}-D")
        arr = sitk.GetArrayViewFromImage(img)  # (z, y, x)
        m = np.asarray(img.GetDirection(), dtype=np.float64).reshape(3, 3) * np.asarray(img.GetSpacing())
        lps_to_ras = np.array([-1.0, -1.0, 1.0])
        aff = np.eye(4)
        aff[:3, :3] = m * lps_to_ras[:, None]
        aff[:3, 3] = np.asarray(img.GetOrigin()) * lps_to_ras
        meta: dict[str, Any] = {"format": "simpleitk", "dtype": dtype_name(arr.dtype),
                                "affine_source": "ITK direction, spacing and origin"}
        return _placed(np.array(arr), aff, orientation.spacing_of(aff), None, window, nan, "SimpleITK image", tf,
                       meta)

    def _repr_png_(self) -> bytes:
        """A quick render (interleaved slicing, 128 planes, 256 x 256, seen from the front), as
        Jupyter shows a volume."""
        from gridweave.io.images import png_bytes

        return png_bytes(render_volume(self, planes=128, size=(256, 256)))

    @property
    def dims(self) -> tuple[int, int, int]:
        """Voxel counts (nx, ny, nz)."""
        nz, ny, nx = self.data.shape
        return int(nx), int(ny), int(nz)

    @property
    def nbytes_float32(self) -> int:
        """Size of the volume as float32, in bytes."""
        return int(self.data.size) * 4

    @property
    def nbytes(self) -> int:
        """Size of the stored values, in bytes.

        Examples
        --------
        >>> import numpy as np
        >>> v = Volume.from_array(np.zeros((2, 3, 4), np.uint16))
        >>> v.nbytes, v.nbytes_float32
        (48, 96)
        """
        return int(self.data.nbytes)

    @classmethod
    def from_array(cls, array: np.ndarray, spacing: tuple[float, float, float] = (1.0, 1.0, 1.0),
                   window: tuple[float, float] | None = None, nan: str = "error", name: str = "array",
                   tf: str = "ct-skin-bone") -> Volume:
        """A volume from a (nz, ny, nx) array of real numbers, its window the data's range or ``window``.

        uint8, uint16, int16 and float32 values are kept in their type (the window is folded into the
        transfer function's lookup), other types converted once (:func:`storable`); float values so
        large that their differences would overflow float32, and values of other types that float32
        cannot resolve within their window, are normalised to [0, 1] in float64 instead (window (0, 1)).
        With ``nan="zero"``, NaN voxels of float data become the window's low end.

        Examples
        --------
        >>> import numpy as np
        >>> v = Volume.from_array(np.array([[[0.0, 2.0], [4.0, 8.0]]] * 2), window=(0, 4))
        >>> v.data.dtype.name, v.normalised()[0].tolist()
        ('float32', [[0.0, 0.5], [1.0, 1.0]])
        """
        a = np.asarray(array)
        if a.ndim != 3 or min(a.shape) < 2:
            raise UsageError(f"a volume needs a 3-D array with at least 2 voxels per axis, got shape {a.shape}")
        if a.dtype.kind not in "iuf":
            raise FormatError(f"volume values must be integers or floats, got type {a.dtype}")
        sp = check_spacing(spacing)
        if nan not in ("error", "zero"):
            raise UsageError(f"nan must be 'error' or 'zero', got {nan!r}")
        if a.dtype.kind == "f":
            bad = int(np.count_nonzero(~np.isfinite(a)))
            if bad and nan == "error":
                raise FormatError(f"{name}: {bad} voxels are NaN or infinite (pass nan='zero', --nan zero, to map "
                                  "them to 0)")
        else:
            bad = 0
        if bad:
            finite = a[np.isfinite(a)]
            lo_v, hi_v = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 0.0)
        else:
            lo_v, hi_v = float(a.min()), float(a.max())
        lo, hi = (lo_v, hi_v) if window is None else window_pair(window)
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise UsageError(f"the window must be finite, got {lo}, {hi}")
        if window is not None and hi <= lo:
            raise UsageError(f"the window's high end must exceed its low end, got {lo}, {hi}")
        dt = a.dtype.newbyteorder("=") if a.dtype.byteorder in ("=", "|") else a.dtype
        # float32 is kept unless its values reach so far that differences would overflow
        reach = max(abs(lo_v), abs(hi_v), abs(lo), abs(hi))
        wide = max(reach, hi - lo) > float(np.finfo(np.float32).max) / 4
        # a type converted to float32 (float64, wide integers) whose window is too narrow for
        # float32's spacing at the values' magnitude to tell the LUT's entries apart is
        # normalised in float64 instead (float32 input has that spacing already)
        coarse = storable_type(a.dtype) == np.float32 and a.dtype != np.float32 and \
            reach * float(np.finfo(np.float32).eps) > (hi - lo) / _native.LUT_SIZE
        if not (wide or coarse):
            if window is None and hi > lo:
                try:  # the data's own range: one the lookup cannot take is the data's fault, not an argument's
                    _native.check_window(lo, hi)
                except ValueError:
                    raise FormatError(f"{name}: its values span only {lo:g} to {hi:g}, too narrow a range for the "
                                      "transfer function's lookup; give a wider window (--window LO,HI)") from None
            out = storable(a)
            if bad:  # NaN to the window's low end (0 after normalisation), in a copy
                out = np.where(np.isfinite(out), out, np.float32(lo)).astype(np.float32)
            return cls(out, sp, name, dtype_name(dt), (lo_v, hi_v), (lo, hi), tf)
        out = _normalise(a, lo, hi, nonfinite_to_zero=bool(bad))
        vol = cls(out, sp, name, dtype_name(dt), (lo_v, hi_v), (0.0, 1.0), tf)
        vol.meta["window"] = [lo, hi]  # the window the values were normalised by
        return vol


def window_pair(window: Any) -> tuple[float, float]:
    """A window as two floats (low, high), or a :class:`~gridweave.errors.UsageError`.

    Examples
    --------
    >>> window_pair((0, 255))
    (0.0, 255.0)
    """
    try:
        lo, hi = window
    except (TypeError, ValueError):
        lo = hi = None
    if isinstance(window, (str, bytes)) or not all(
            isinstance(w, (numbers.Real, np.integer, np.floating)) and not isinstance(w, (bool, np.bool_))
            for w in (lo, hi)):
        raise UsageError(f"a window is two numbers (low, high), got {window!r}")
    return float(lo), float(hi)  # type: ignore[arg-type]


def _normalise(a: np.ndarray, lo: float, hi: float, nonfinite_to_zero: bool = False) -> np.ndarray:
    """``a`` mapped by the window (lo, hi) to [0, 1] (clipped) as float32, computed in float64
    slab by slab (no float64 copy of the whole volume); non-finite results become 0 if asked."""
    out = np.empty(a.shape, np.float32)
    span = hi - lo if hi > lo else np.inf
    for k in range(a.shape[0]):
        with np.errstate(over="ignore", invalid="ignore"):
            s = (a[k].astype(np.float64) - lo) / span
        if nonfinite_to_zero:
            s[~np.isfinite(s)] = 0.0
        np.clip(s, 0.0, 1.0, out=s)
        out[k] = s
    return out


def storable(a: np.ndarray) -> np.ndarray:
    """``a`` in a type the renderers keep (uint8, uint16, int16, float32; native byte order,
    C order), converted only when it is in another one.

    Examples
    --------
    >>> import numpy as np
    >>> storable(np.zeros((2, 2, 2), ">u2")).dtype.str, storable(np.zeros((2, 2, 2), np.float64)).dtype.name
    ('<u2', 'float32')
    """
    a = np.asarray(a)
    return np.ascontiguousarray(a, dtype=storable_type(a.dtype))


def storable_type(dt: np.dtype) -> np.dtype:
    """The type :func:`storable` keeps values of type ``dt`` in.

    Examples
    --------
    >>> import numpy as np
    >>> [storable_type(np.dtype(t)).str for t in ("i1", ">u2", "<i2", "i4", "f8")]
    ['<i2', '<u2', '<i2', '<f4', '<f4']
    """
    if dt.kind not in "iuf":
        raise FormatError(f"volume values must be integers or floats, got type {dt}")
    if dt == np.int8:
        return np.dtype(np.int16)
    if dt.kind in "ui" and dt.itemsize <= 2:
        return dt.newbyteorder("=")
    return np.dtype(np.float32)


# ---------------------------------------------------------------- built-ins

def builtin(name: str, n: int | None = None) -> Volume:
    """A synthetic volume: ``mlobb`` (Marschner–Lobb, 41³ by default) or ``phantom`` (128³).

    Examples
    --------
    >>> builtin("mlobb").dims
    (41, 41, 41)
    """
    if name not in BUILTINS:
        raise UsageError(f"unknown built-in volume {name!r}; known: {', '.join(BUILTINS)}")
    n = BUILTINS[name] if n is None else int(n)
    if not 2 <= n <= 1024:
        raise UsageError(f"a built-in volume's side must be between 2 and 1024, got {n}")
    data: Any = _native.synthetic_volume(name, n)  # a native volume: Volume keeps it, no copy
    return Volume(data, (1.0, 1.0, 1.0), f"{name}:{n}", "float32", (0.0, 1.0), (0.0, 1.0),
                  "mlobb" if name == "mlobb" else "phantom")


def builtin_spec(name: str) -> tuple[str, int | None] | None:
    """``(name, side)`` when ``name`` names a built-in volume (``mlobb``, ``phantom:64``) and no
    file of that name exists, else None; a bad side is a :class:`~gridweave.errors.UsageError`.

    Examples
    --------
    >>> builtin_spec("mlobb:81"), builtin_spec("head.nrrd")
    (('mlobb', 81), None)
    """
    base, _, arg = str(name).partition(":")
    if base not in BUILTINS or Path(name).exists():
        return None
    if not arg:
        return base, None
    try:
        n = int(arg)
    except ValueError:
        raise UsageError(f"built-in size {arg!r} is not an integer (e.g. mlobb:81)") from None
    return base, checks.integer("built-in size", n, 2, 1024)


def load_volume(path: str | os.PathLike[str], *, dims: tuple[int, int, int] | None = None,
                dtype: str | None = None, byte_order: str = "little", header_bytes: int = 0,
                spacing: tuple[float, float, float] | None = None, window: tuple[float, float] | None = None,
                nan: str = "error", key: str | None = None, tf: str | None = None,
                volume_index: int | None = None, allow_external: bool = False) -> Volume:
    """Load a volume file, or a built-in (``mlobb``, ``phantom``, ``mlobb:81``), in its stored type
    with its window (the data's range unless ``window`` is given; :meth:`Volume.from_array`),
    brought to the canonical RAS+ frame (:mod:`gridweave.io.orientation`: the array's x, y, z
    point Right, Anterior, Superior; the file's own affine is kept in ``meta["affine"]``).

    Formats by name (see :func:`gridweave.io.volumes.read_volume_file`): ``.nrrd``/``.nhdr`` (NRRD),
    ``.nii``/``.nii.gz`` (NIfTI-1), ``.npy``/``.npz`` (arrays in C order z, y, x), anything else raw
    with ``dims`` = (nx, ny, nz), ``dtype`` and ``byte_order`` (the dims and type may also come
    from a name like ``x_41x41x41_uint8.raw``).
    ``spacing`` overrides the file's; ``window`` = (low, high) stored values mapped to 0 and 1;
    ``volume_index`` picks a volume of a 4-D file. A detached NRRD header may name a data file
    outside its own folder only with ``allow_external=True``.

    Examples
    --------
    >>> load_volume("mlobb").dims
    (41, 41, 41)
    """
    s = str(path)
    spec = builtin_spec(s)
    if spec is not None:
        base, n = spec
        ignored = [k for k, given in (("dims", dims is not None), ("dtype", dtype is not None),
                                       ("header_bytes", header_bytes != 0), ("key", key is not None)) if given]
        if ignored:
            raise UsageError(f"{', '.join(ignored)}: for volume files, not for the built-in {base!r}")
        if volume_index not in (None, 0):
            raise UsageError(f"the built-in {base!r} is one 3-D volume; it has no volume {volume_index}")
        v = builtin(base, n)
        if spacing is not None:
            v.spacing = check_spacing(spacing)
        if window is not None:
            v.window = window_pair(window)
        if tf:
            v.tf = tf
        return v
    if s == STDIO:  # a volume file on standard input, its format told by its first bytes
        if dims is not None or dtype is not None or header_bytes:
            raise UsageError("a raw volume cannot come on standard input (its format is told by its first bytes)")
        with input_path(s, _VOLUME_MAGIC) as tmp:
            if tmp.suffix == "":
                raise FormatError("standard input: not a NRRD, NIfTI (.nii, .nii.gz) or NumPy volume")
            try:
                vol = load_volume(tmp, spacing=spacing, window=window, nan=nan, key=key, tf=tf,
                                  volume_index=volume_index)
            except (FormatError, UsageError) as e:  # the message names the input, not its temporary copy
                raise type(e)(str(e).replace(str(tmp), "standard input").replace(tmp.name, "standard input")) from None
            vol.name = "standard input"
            return vol
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{p}: no such volume file (built-ins: {', '.join(BUILTINS)})")
    arr, sp, meta = read_volume_file(p, dims=dims, dtype=dtype, byte_order=byte_order, header_bytes=header_bytes,
                                     key=key, volume_index=volume_index, allow_external=allow_external)
    suggested = "mr-head" if str(meta["format"]).startswith("nifti") else "ct-skin-bone"
    return _placed(arr, meta.pop("affine", None), sp, spacing, window, nan, str(p), tf or suggested, meta)


# first bytes of the volume formats that can come on standard input
_VOLUME_MAGIC = {b"NRRD000": ".nrrd", b"\x1f\x8b": ".nii.gz", b"\x5c\x01\x00\x00": ".nii",
                 b"\x00\x00\x01\x5c": ".nii", b"\x1c\x02\x00\x00": ".nii", b"\x00\x00\x02\x1c": ".nii",
                 b"\x93NUMPY": ".npy", b"PK\x03\x04": ".npz"}


def _placed(arr: np.ndarray, affine: np.ndarray | None, file_spacing: tuple[float, float, float],
            spacing: tuple[float, float, float] | None, window: tuple[float, float] | None, nan: str, name: str,
            tf: str, meta: dict[str, Any]) -> Volume:
    """A volume in the canonical RAS+ frame from an array (z, y, x) and its voxel-to-RAS+ affine
    (None: the axes are taken as R, A, S with the file's spacing); the file's affine goes to meta."""
    meta["oriented"] = affine is not None and meta.get("affine_source") != "none"
    if affine is None:
        affine = np.diag([*file_spacing, 1.0])
        meta["affine_source"] = "spacing only (axes taken as R, A, S)"
    arr, canonical = orientation.to_canonical(arr, affine)
    meta.update(orientation.describe(affine))
    meta["canonical_affine"] = canonical.tolist()
    sp = spacing if spacing is not None else orientation.spacing_of(canonical)
    vol = Volume.from_array(arr, sp, window, nan, name, tf)
    vol.source_dtype = str(meta.get("dtype", vol.source_dtype))
    vol.meta = meta
    return vol


# ---------------------------------------------------------------- transfer functions

def presets() -> list[str]:
    """Names of the preset transfer functions.

    Examples
    --------
    >>> "ct-bone" in presets()
    True
    """
    return list(_native.tf_presets())


def transfer_function(tf: str | os.PathLike[str] | np.ndarray) -> np.ndarray:
    """Control points (n, 5) of (value, r, g, b, alpha): a preset name, a file or an array.

    A file has one point per line, ``value r g b alpha`` (``#`` comments), or is a JSON list of
    5-lists; values are normalised volume values in [0, 1], alpha the opacity per voxel step.

    Examples
    --------
    >>> transfer_function("mlobb").shape[1]
    5
    """
    if isinstance(tf, np.ndarray):
        if tf.dtype.kind not in "biuf":
            raise UsageError(f"a transfer function holds real numbers, got an array of {tf.dtype}")
        pts = np.asarray(tf, dtype=np.float64)
    elif str(tf) in presets():
        return np.asarray(_native.tf_preset(str(tf)), dtype=np.float32)
    else:
        p = Path(tf)
        if not p.exists():
            raise UsageError(f"transfer function {str(tf)!r} is neither a preset ({', '.join(presets())}) nor a file")
        from gridweave.io import bounded

        text = bounded.read_text(p, 1 << 24)
        try:
            if text.lstrip().startswith("["):
                pts = np.asarray(json.loads(text), dtype=np.float64)
            else:
                rows = [ln.split("#")[0].replace(",", " ").split() for ln in text.splitlines()]
                pts = np.asarray([[float(x) for x in r] for r in rows if r], dtype=np.float64)
        except (ValueError, TypeError, RecursionError):
            raise FormatError(f"{p}: a transfer function is lines of 'value r g b alpha' numbers") from None
    if pts.ndim != 2 or pts.shape[1] != 5 or pts.shape[0] < 1:
        raise FormatError(f"a transfer function needs rows of 5 numbers (value r g b alpha), got shape {pts.shape}")
    if not (np.isfinite(pts).all() and (np.abs(pts) <= 1e30).all()):
        raise FormatError("a transfer function's numbers must be finite (and at most 1e30)")
    pts = pts.astype(np.float32)
    try:
        _native.tf_eval(np.ascontiguousarray(pts), [0.0])
    except ValueError as e:
        raise FormatError(str(e)) from None
    return np.ascontiguousarray(pts)


# ---------------------------------------------------------------- rendering

def render_volume(volume: Volume | str | os.PathLike[str], tf: str | os.PathLike[str] | np.ndarray | None = None,
                  planes: int = 60, method: str = "interleaved", tile: int = 2,
                  size: tuple[int, int] | str = (512, 512),
                  view: tuple[float, float, float] | str = (0.0, -1.0, 0.0),
                  *, up: tuple[float, float, float] | str | None = None, projection: str = "orthographic",
                  offsets: str = "blue-noise", seed: int = 0, bits8: bool = False,
                  early_termination: float = 0.999, backend: str = "cpu",
                  progress: Callable[[int, int], object] | None = None) -> np.ndarray:
    """Render a volume by emission–absorption: (H, W, 4) premultiplied linear RGBA over black.

    Parameters
    ----------
    volume : a :class:`Volume`, a built-in name (``mlobb``, ``phantom``) or a file path
    tf : preset name, transfer-function file or (n, 5) array; default the volume's suggestion
    planes : P, the number of view-aligned planes (samples over the box's depth)
    method : ``slices`` (plain), ``interleaved`` (m x m pixel classes with depth offsets) or
        ``raymarch`` (ray marcher with the same interleaved start offsets; none for tile 1)
    tile : m, the side of the interleaving tile
    size : (W, H) or ``"WxH"``
    view : direction from the volume centre to the eye, three numbers or anatomical words in the
        canonical RAS+ frame (``"anterior"`` looks at the face; default posterior, 0, -1, 0)
    up, projection : image up vector, numbers or words (default +z, ``"superior"``);
        ``orthographic`` or ``perspective[:FOV]``
    offsets : 1-D basis pattern of the depth offsets: ``blue-noise``, ``interleaved-bn`` (the blue-noise
        offsets swapped between the classes against the low-passed error of sloped surfaces),
        ``jittered``, ``regular``, ``zero``
    bits8 : composite in an 8-bit framebuffer (rounded after every plane)
    backend : ``cpu`` (default) or ``gpu`` (``gridweave.gpu``: orthographic only; raises
        :class:`gridweave.gpu.GpuError` without an adapter)
    progress : ``progress(done, total)`` (image rows), called about every 50 ms while the CPU
        renders; Ctrl-C stops the render within an image row (``KeyboardInterrupt``)

    Examples
    --------
    >>> img = render_volume("mlobb", planes=20, size=(32, 32))
    >>> img.shape, bool(img[..., 3].max() > 0)
    ((32, 32, 4), True)
    """
    vol = volume if isinstance(volume, Volume) else load_volume(volume)
    with usage_errors():  # the names the core accepts, in its spelling
        method = _native.volume_name("method", str(method))
        offsets = _native.volume_name("offsets", str(offsets))
    planes = checks.integer("planes", planes, 1, MAX_PLANES)
    tile = checks.integer("tile", tile, 1, MAX_TILE)
    seed = checks.seed(seed)
    early_termination = checks.real("early_termination", early_termination, 0, 1)
    w, h = parse_size(size)
    v = orientation.direction(view)
    up = None if up is None else orientation.direction(up)
    pts = transfer_function(vol.tf if tf is None else tf)
    data = vol._stored
    from gridweave import gpu

    backend = gpu.check_backend(backend)
    kw: dict[str, Any] = dict(method=method, planes=int(planes), tile=int(tile), offsets=offsets,
                              seed=int(seed), size=(w, h), view=v, up=up, projection=projection,
                              bits8=bool(bits8), early_termination=float(early_termination), backend=backend)
    if backend == "gpu":
        return gpu._call(_native.render_volume, data, vol.spacing, pts, **kw)
    with usage_errors():
        return _native.render_volume(data, vol.spacing, pts, progress=progress, **kw)
