"""Volume files: NRRD (attached or detached header), NIfTI-1 and -2, headerless raw and NumPy
arrays. Readers of formats that place their voxels in the world (NRRD space directions, NIfTI
sform/qform) return that placement as ``meta["affine"]`` (voxel to RAS+, see
:mod:`gridweave.io.orientation`).

Each reader returns the stored array in C order (z, y, x) and native byte order, the voxel
spacing (sx, sy, sz) and what the file said; :func:`gridweave.volume.load_volume` normalises
the result into a :class:`~gridweave.volume.Volume`. Every reader checks the header against the
data, so a truncated or mislabelled file gives one clear :class:`~gridweave.errors.FormatError`.
"""

from __future__ import annotations

import bz2
import contextlib
import gzip
import os
import re
import struct
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

from gridweave import _native
from gridweave.errors import FormatError, UsageError

#: Most voxels a volume file may hold (the core's limit, 2^31).
MAX_VOXELS: int = int(_native.MAX_VOXELS)


def dtype_name(dt: np.dtype) -> str:
    """The stored type with its byte order, as a volume reports it.

    Examples
    --------
    >>> import numpy as np
    >>> dtype_name(np.dtype(">u2")), dtype_name(np.dtype("u1"))
    ('uint16 big-endian', 'uint8')
    """
    if dt.itemsize == 1:
        return dt.name
    order = {"<": "little", ">": "big", "=": "little" if np.little_endian else "big"}[dt.byteorder]
    return f"{dt.name} {order}-endian"


def check_spacing(spacing: Any) -> tuple[float, float, float]:
    """Three positive finite voxel spacings (sx, sy, sz), or a :class:`~gridweave.errors.UsageError`.

    Examples
    --------
    >>> check_spacing([1, 1, 2.5])
    (1.0, 1.0, 2.5)
    """
    try:
        sp = tuple(float(s) for s in spacing)
    except (TypeError, ValueError):
        raise UsageError(f"spacing must be three positive numbers, got {spacing!r}") from None
    if len(sp) != 3 or not all(np.isfinite(s) and s > 0 for s in sp):
        raise UsageError(f"spacing must be three positive numbers, got {spacing!r}")
    return sp  # type: ignore[return-value]

# ---------------------------------------------------------------- NRRD

_NRRD_TYPES: dict[str, str] = {}
for _names, _code in [
    (("signed char", "int8", "int8_t"), "i1"),
    (("uchar", "unsigned char", "uint8", "uint8_t"), "u1"),
    (("short", "short int", "signed short", "signed short int", "int16", "int16_t"), "i2"),
    (("ushort", "unsigned short", "unsigned short int", "uint16", "uint16_t"), "u2"),
    (("int", "signed int", "int32", "int32_t"), "i4"),
    (("uint", "unsigned int", "uint32", "uint32_t"), "u4"),
    (("longlong", "long long", "long long int", "signed long long", "signed long long int", "int64",
      "int64_t"), "i8"),
    (("ulonglong", "unsigned long long", "unsigned long long int", "uint64", "uint64_t"), "u8"),
    (("float",), "f4"),
    (("double",), "f8"),
]:
    for _n in _names:
        _NRRD_TYPES[_n] = _code

_NIFTI_TYPES = {2: "u1", 4: "i2", 8: "i4", 16: "f4", 64: "f8", 256: "i1", 512: "u2", 768: "u4",
                1024: "i8", 1280: "u8"}


#: Bytes read at a time from (possibly compressed) data: memory grows with the data actually
#: present, never with the size a header declares.
_CHUNK = 1 << 24


def _read_exact(f: IO[bytes], nbytes: int, what: str, last: bool = True) -> bytearray:
    """Read exactly ``nbytes`` in chunks and, if ``last``, check nothing follows."""
    buf = bytearray()
    try:
        while len(buf) < nbytes:
            part = f.read(min(_CHUNK, nbytes - len(buf)))
            if not part:
                break
            buf += part
        extra = f.read(1) if last else b""
    except (EOFError, OSError, zlib.error) as e:
        raise FormatError(f"{what}: the data is corrupt or truncated ({type(e).__name__})") from None
    if len(buf) < nbytes:
        raise FormatError(f"{what}: truncated: the header promises {nbytes} bytes of data, the file has {len(buf)}")
    if extra:
        raise FormatError(f"{what}: the data is longer than the header's sizes say ({nbytes} bytes); "
                          "sizes and data disagree")
    return buf


def _check_voxels(sizes: list[int], what: str) -> int:
    n = 1
    for v in sizes:
        n *= v
    if n > MAX_VOXELS:
        raise FormatError(f"{what}: the header declares {' x '.join(map(str, sizes))} = {n} voxels, more than the "
                          f"limit of {MAX_VOXELS}")
    return n


def _header_int(fields: dict[str, str], names: tuple[str, ...], what: str, default: int | None = None,
                lo: int = 0) -> int:
    """An integer header field (under any of ``names``) at least ``lo``."""
    for k in names:
        if k in fields:
            try:
                v = int(fields[k])
            except ValueError:
                raise FormatError(f"{what}: the NRRD field '{k}' is not an integer") from None
            if v < lo:
                raise FormatError(f"{what}: the NRRD field '{k}' must be at least {lo}, got {v}")
            return v
    if default is None:
        raise FormatError(f"{what}: the NRRD header has no '{names[0]}' field")
    return default


def resolve_reference(base: Path, name: str, what: str, allow_external: bool = False) -> Path:
    """The file ``name`` that the file ``base`` refers to, inside ``base``'s folder.

    Absolute names and names that climb out of the folder (``../``, symbolic links) are
    refused unless ``allow_external``: a file shared by someone else must not make the reader
    open other files on this machine.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp()); (d / "v.raw").touch()
    >>> resolve_reference(d / "v.nhdr", "v.raw", "v.nhdr").name
    'v.raw'
    >>> resolve_reference(d / "v.nhdr", "/etc/hosts", "v.nhdr")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    gridweave.errors.FormatError: v.nhdr: it names a file outside its folder; pass --allow-external ...
    """
    folder = base.parent.resolve()
    target = (folder / name).resolve()
    if not allow_external and not target.is_relative_to(folder):
        raise FormatError(f"{what}: it names a file outside its folder; pass --allow-external "
                          "(allow_external=True) to read it")
    return target


@contextlib.contextmanager
def _open_encoded(path: Path, encoding: str, offset: int, what: str) -> Iterator[IO[bytes]]:
    if encoding not in ("raw", "gzip", "gz", "bzip2", "bz2"):
        raise FormatError(f"{what}: unsupported NRRD encoding; supported: raw, gzip, bzip2, ascii")
    with open(path, "rb") as raw:
        raw.seek(offset)
        if encoding == "raw":
            yield raw
        elif encoding in ("gzip", "gz"):
            with gzip.GzipFile(fileobj=raw, mode="rb") as f:
                yield f  # type: ignore[misc]
        else:
            with bz2.BZ2File(raw, "rb") as f:
                yield f  # type: ignore[misc]


#: Longest NRRD header line and header read, in bytes.
_NRRD_LINE = 1 << 16
_NRRD_HEADER = 1 << 20


def _parse_nrrd_header(path: Path) -> tuple[dict[str, str], int]:
    with open(path, "rb") as f:
        magic = f.readline(16)
        if not magic.startswith(b"NRRD000"):
            raise FormatError(f"{path}: not a NRRD file (no NRRD000x magic line)")
        fields: dict[str, str] = {}
        listed: list[str] | None = None  # 'data file: LIST': the file names that follow
        lineno = 1
        while True:
            line = f.readline(_NRRD_LINE + 1)
            lineno += 1
            if not line or line in (b"\n", b"\r\n"):
                break
            if len(line) > _NRRD_LINE or f.tell() > _NRRD_HEADER:
                raise FormatError(f"{path}: line {lineno}: the NRRD header is longer than the limit "
                                  f"of {_NRRD_HEADER} bytes (lines of at most {_NRRD_LINE})")
            text = line.decode("latin-1").rstrip("\r\n")
            if listed is not None:
                listed.append(text.strip())
                continue
            if text.startswith("#") or ":=" in text:
                continue
            if ": " not in text:
                raise FormatError(f"{path}: line {lineno}: not a NRRD header line ('field: value')")
            k, v = text.split(": ", 1)
            fields[k.strip().lower()] = v.strip()
            if k.strip().lower() in ("data file", "datafile") and v.strip().split()[:1] == ["LIST"]:
                listed = []
        if listed is not None:
            fields["data file list"] = "\n".join(n for n in listed if n)
        return fields, f.tell()


def load_nrrd(path: str | os.PathLike[str], volume_index: int | None = None, allow_external: bool = False,
              ) -> tuple[np.ndarray, tuple[float, float, float], dict[str, Any]]:
    """Read a 3-D NRRD (attached or detached header, one data file, a ``LIST`` or a printf-style
    list of them; raw, gzip, bzip2 or ascii; either byte order), or volume ``volume_index`` of a
    4-D one.

    Returns the (nz, ny, nx) array in native byte order, the spacing and the header fields, with
    ``meta["affine"]`` (voxel to RAS+, from ``space``, ``space directions``, ``space origin``)
    where the header has space directions. Detached data files must lie in the header's folder
    unless ``allow_external``.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "a.nrrd"
    >>> hdr = b"NRRD0004\\ntype: uint16\\ndimension: 3\\nsizes: 2 2 2\\nendian: big\\nencoding: raw\\n\\n"
    >>> _ = p.write_bytes(hdr + np.arange(8, dtype=">u2").tobytes())
    >>> a, sp, _ = load_nrrd(p)
    >>> a[1, 1, 1], a.dtype.byteorder in "=<|"
    (np.uint16(7), True)
    """
    path = Path(path)
    what = str(path)
    fields, data_start = _parse_nrrd_header(path)
    for req in ("type", "dimension", "sizes", "encoding"):
        if req not in fields:
            raise FormatError(f"{what}: the NRRD header has no '{req}' field")
    t = fields["type"].lower()
    if t not in _NRRD_TYPES:
        raise FormatError(f"{what}: unknown NRRD type; known: int8..uint64, float, double")
    dim = _header_int(fields, ("dimension",), what, lo=1)
    try:
        sizes = [int(s) for s in fields["sizes"].split()]
    except ValueError:
        raise FormatError(f"{what}: the NRRD sizes are not integers") from None
    if dim != len(sizes):
        raise FormatError(f"{what}: dimension {dim} but {len(sizes)} sizes")
    all_sizes = sizes
    extra = _nrrd_extra_axis(fields, sizes, what)  # a 4-D file's non-spatial axis, or None
    if extra is not None:
        sizes = [n for a, n in enumerate(sizes) if a != extra]
    if len(sizes) != 3 or min(sizes) < 1 or min(all_sizes) < 1:
        raise FormatError(f"{what}: a volume needs 3 positive sizes (and maybe a 4th axis), the NRRD has "
                          f"{' '.join(map(str, all_sizes))}")
    code = _NRRD_TYPES[t]
    enc = fields["encoding"].lower()
    item = int(code[1])
    if item > 1 and enc not in ("ascii", "text", "txt"):
        endian = fields.get("endian", "").lower()
        if endian not in ("little", "big"):
            raise FormatError(f"{what}: a {t} NRRD needs 'endian: little' or 'endian: big'")
        code = ("<" if endian == "little" else ">") + code
    dt = np.dtype(code)
    n = _check_voxels(all_sizes, what)
    nbytes = n * dt.itemsize
    files = _nrrd_data_files(fields, path, what, allow_external)
    if len(files) > 1:
        arr = _read_nrrd_list(files, enc, dt, nbytes, fields, what)
        return _nrrd_result(arr, all_sizes, extra, volume_index, dt, fields, what)
    if files:
        data_path, offset = files[0], 0
    else:
        data_path, offset = path, data_start
    skip = _header_int(fields, ("byte skip", "byteskip"), what, default=0, lo=-1)
    lines = _header_int(fields, ("line skip", "lineskip"), what, default=0)
    size = data_path.stat().st_size
    if lines:
        # every skipped line holds at least its newline
        if lines > size - offset:
            raise FormatError(f"{what}: line skip {lines} is more than the data file's {size - offset} bytes")
        with open(data_path, "rb") as f:
            f.seek(offset)
            for k in range(lines):
                if not f.readline(_CHUNK):
                    raise FormatError(f"{what}: line skip {lines}, but the data file has {k} lines")
            offset = f.tell()
    if skip > size - offset:
        raise FormatError(f"{what}: byte skip {skip} is more than the data file's {size - offset} bytes")
    if enc == "raw" and size - offset - max(skip, 0) < nbytes:
        raise FormatError(f"{what}: truncated: the header promises {nbytes} bytes of data, the file has "
                          f"{size - offset - max(skip, 0)}")
    if enc in ("ascii", "text", "txt"):
        # a value takes at least 2 bytes (a digit and a separator) but the last
        if 2 * n - 1 > size - offset:
            raise FormatError(f"{what}: truncated: {n} ascii values need at least {2 * n - 1} bytes, "
                              f"the file has {size - offset}")
        with open(data_path, "rb") as f:
            f.seek(offset)
            try:
                vals = np.array(f.read().split(), dtype=np.float64)
            except ValueError:
                raise FormatError(f"{what}: ascii data contains something that is not a number") from None
        if vals.size != n:
            raise FormatError(f"{what}: ascii data has {vals.size} values, sizes say {n}")
        arr = cast_values(vals, dt, what)
    elif enc == "raw" and skip == -1:
        arr = np.fromfile(data_path, dtype=dt, count=n, offset=size - nbytes)
    else:
        with _open_encoded(data_path, enc, offset if enc != "raw" else offset + skip, what) as f:
            if enc != "raw" and skip > 0:
                f.read(skip)
            buf = _read_exact(f, nbytes, what)
        arr = np.frombuffer(buf, dtype=dt)
    return _nrrd_result(arr, all_sizes, extra, volume_index, dt, fields, what)


def _nrrd_result(arr: np.ndarray, sizes: list[int], extra: int | None, volume_index: int | None, dt: np.dtype,
                 fields: dict[str, str], what: str) -> tuple[np.ndarray, tuple[float, float, float], dict[str, Any]]:
    arr = arr.reshape(sizes[::-1])  # C order: the slowest axis first
    if extra is not None:
        arr = np.take(arr, pick_volume(volume_index, sizes[extra], what), axis=len(sizes) - 1 - extra)
    elif volume_index not in (None, 0):
        raise UsageError(f"{what}: a 3-D volume has no volume {volume_index}")
    if not dt.isnative:
        arr = arr.byteswap().view(dt.newbyteorder("="))
    affine = _nrrd_affine(fields, extra, what)
    meta = {"format": "nrrd", "dtype": dtype_name(dt), **fields}
    if affine is not None:
        meta["affine"], meta["affine_source"] = affine, "space directions"
    return arr, _nrrd_spacing(fields, what), meta


def pick_volume(index: int | None, count: int, what: str) -> int:
    """The volume of a 4-D file to read: ``index``, or the only one.

    Examples
    --------
    >>> pick_volume(None, 1, "f.nii"), pick_volume(2, 5, "f.nii")
    (0, 2)
    """
    if index is None:
        if count == 1:
            return 0
        raise UsageError(f"{what} holds {count} volumes (4-D); pick one with volume_index=K "
                         f"(--volume-index K), 0 <= K < {count}")
    if not 0 <= int(index) < count:
        raise UsageError(f"{what}: volume index {index} is out of range; the file holds {count} volumes")
    return int(index)


def _nrrd_extra_axis(fields: dict[str, str], sizes: list[int], what: str) -> int | None:
    """The non-spatial axis of a 4-D NRRD: the one whose space direction is ``none``, or whose
    kind is not a domain, or else the last (slowest) axis."""
    if len(sizes) == 3:
        return None
    if len(sizes) != 4:
        raise FormatError(f"{what}: a volume needs 3 axes (or 4, one of them a list of volumes), "
                          f"the NRRD has sizes {fields['sizes']}")
    dirs = re.findall(r"\([^)]*\)|none", fields.get("space directions", ""))
    if len(dirs) == 4 and dirs.count("none") == 1:
        return dirs.index("none")
    kinds = fields.get("kinds", "").split()
    if len(kinds) == 4:
        other = [a for a, k in enumerate(kinds) if k.lower() not in ("domain", "space")]
        if len(other) == 1:
            return other[0]
    for a in (0, 3):  # a leading or trailing axis of size 1 (a one-component 4-D file)
        if sizes[a] == 1:
            return a
    return 3


def _nrrd_data_files(fields: dict[str, str], path: Path, what: str, allow_external: bool = False) -> list[Path]:
    """The detached data files: one, a ``LIST`` or a printf-style ``FORMAT MIN MAX STEP`` list."""
    df = fields.get("data file", fields.get("datafile"))
    if df is None:
        return []
    words = df.split()
    if words[:1] == ["LIST"]:
        names = fields.get("data file list", "").splitlines()
        if len(words) > 2:
            raise FormatError(f"{what}: 'data file: {df}' is not LIST [SUBDIM]")
    elif len(words) >= 4 and "%" in words[0]:
        try:
            lo, hi, step = int(words[1]), int(words[2]), int(words[3])
        except ValueError:
            raise FormatError(f"{what}: 'data file: {df}' needs integer MIN MAX STEP") from None
        if step == 0 or (hi - lo) * step < 0:
            raise FormatError(f"{what}: 'data file: {df}': the step {step} never reaches {hi} from {lo}")
        try:
            names = [words[0] % i for i in range(lo, hi + (1 if step > 0 else -1), step)]
        except (TypeError, ValueError):
            raise FormatError(f"{what}: 'data file: {df}': {words[0]!r} is not a printf-style name") from None
    elif len(words) == 1:
        names = [df]
    else:
        raise FormatError(f"{what}: 'data file: {df}' is neither a file, LIST nor FORMAT MIN MAX STEP")
    if not names:
        raise FormatError(f"{what}: 'data file: {df}' lists no files")
    if len(names) > 1 << 16:
        raise FormatError(f"{what}: the header lists {len(names)} data files, more than the limit of {1 << 16}")
    files = [resolve_reference(path, n, what, allow_external) for n in names]
    for n, f in zip(names, files, strict=True):
        if not f.is_file():
            raise FormatError(f"{what}: its data file {Path(n).name} does not exist")
    return files


def _read_nrrd_list(files: list[Path], enc: str, dt: np.dtype, nbytes: int, fields: dict[str, str],
                    what: str) -> np.ndarray:
    """The data of a multi-file NRRD: each file's bytes (after its byte skip), in order."""
    if enc in ("ascii", "text", "txt"):
        raise FormatError(f"{what}: multi-file NRRD data must be raw, gzip or bzip2, not {enc}")
    skip = _header_int(fields, ("byte skip", "byteskip"), what, default=0, lo=-1)
    if skip < 0:
        raise FormatError(f"{what}: 'byte skip: {skip}' is not supported with several data files")
    buf = bytearray()
    for f in files:
        with _open_encoded(f, enc, skip if enc == "raw" else 0, what) as fh:
            if enc != "raw" and skip:
                fh.read(skip)
            try:
                chunk = fh.read(min(nbytes - len(buf) + 1, max(f.stat().st_size, 1) * 2048))
            except (EOFError, OSError, zlib.error) as e:
                raise FormatError(f"{what}: the data file {f.name} is corrupt or truncated ({type(e).__name__})"
                                  ) from None
        buf += chunk
        if len(buf) > nbytes:
            raise FormatError(f"{what}: the data files hold more than the header's sizes say ({nbytes} bytes)")
    if len(buf) != nbytes:
        raise FormatError(f"{what}: truncated: the header promises {nbytes} bytes of data, "
                          f"the {len(files)} files hold {len(buf)}")
    return np.frombuffer(bytes(buf), dtype=dt)


# NRRD spaces as signs that take them to RAS+
_NRRD_SPACES = {"right-anterior-superior": (1, 1, 1), "ras": (1, 1, 1),
                "left-anterior-superior": (-1, 1, 1), "las": (-1, 1, 1),
                "left-posterior-superior": (-1, -1, 1), "lps": (-1, -1, 1),
                "right-anterior-superior-time": (1, 1, 1), "left-anterior-superior-time": (-1, 1, 1),
                "left-posterior-superior-time": (-1, -1, 1),
                "scanner-xyz": (1, 1, 1), "3d-right-handed": (1, 1, 1), "3d-right-handed-time": (1, 1, 1)}


def _vector(text: str, what: str) -> list[float]:
    try:
        v = [float(c) for c in text.strip("() ").split(",")]
    except ValueError:
        raise FormatError(f"{what}: NRRD vector {text!r} is not numbers") from None
    if len(v) != 3 or not all(np.isfinite(v)):
        raise FormatError(f"{what}: NRRD vector {text!r} must be three finite numbers")
    return v


def _nrrd_affine(fields: dict[str, str], extra: int | None, what: str) -> np.ndarray | None:
    """The voxel-to-RAS+ affine of a NRRD's ``space``, ``space directions`` and ``space origin``
    (None when the header has no space directions)."""
    if "space directions" not in fields:
        return None
    dirs = re.findall(r"\([^)]*\)|none", fields["space directions"])
    vecs = [_vector(d, what) for a, d in enumerate(dirs) if d != "none" and a != extra]
    if len(vecs) != 3:
        raise FormatError(f"{what}: NRRD space directions {fields['space directions']!r} do not give three "
                          "spatial axes")
    space = fields.get("space", "").lower()
    if space and space not in _NRRD_SPACES:
        raise FormatError(f"{what}: unknown NRRD space {fields['space']!r}; known: {', '.join(_NRRD_SPACES)}")
    sign = np.array(_NRRD_SPACES.get(space, (1, 1, 1)), dtype=np.float64)
    origin = _vector(fields["space origin"], what) if "space origin" in fields else [0.0, 0.0, 0.0]
    aff = np.eye(4)
    aff[:3, :3] = np.array(vecs).T * sign[:, None]
    aff[:3, 3] = np.array(origin) * sign
    return aff


def _nrrd_spacing(fields: dict[str, str], what: str) -> tuple[float, float, float]:
    if "spacings" in fields:
        vals = [v for v in fields["spacings"].split() if v.lower() != "nan"]
        try:
            sp = [abs(float(v)) for v in vals]
        except ValueError:
            raise FormatError(f"{what}: NRRD spacings {fields['spacings']!r} are not numbers") from None
        if len(sp) == 3:
            return check_spacing(sp)
    if "space directions" in fields:
        vecs = re.findall(r"\(([^)]*)\)", fields["space directions"])
        try:
            sp = [float(np.linalg.norm([float(c) for c in v.split(",")])) for v in vecs]
        except ValueError:
            raise FormatError(f"{what}: NRRD space directions are not numbers") from None
        if len(sp) == 3:
            return check_spacing(sp)
    return (1.0, 1.0, 1.0)


def cast_values(vals: np.ndarray, dt: np.dtype, what: str) -> np.ndarray:
    """Float values as ``dt``, refusing what ``dt`` cannot hold (NaN or fractions in an integer
    type, values out of its range) instead of wrapping or warning.

    Examples
    --------
    >>> import numpy as np
    >>> cast_values(np.array([0.0, 255.0]), np.dtype("u1"), "v").tolist()
    [0, 255]
    >>> cast_values(np.array([300.0]), np.dtype("u1"), "v")
    Traceback (most recent call last):
    ...
    gridweave.errors.FormatError: v: value 300 at index 0 does not fit uint8 (0 .. 255)
    """
    if dt.kind in "iu":
        info = np.iinfo(dt)
        bad = ~np.isfinite(vals) | (vals < info.min) | (vals > info.max) | (vals != np.round(vals))
        lo, hi = info.min, info.max
    else:
        big = float(np.finfo(dt).max)
        bad = np.isfinite(vals) & (np.abs(vals) > big)
        lo, hi = -big, big  # type: ignore[assignment]
    if bad.any():
        k = int(np.argmax(bad))
        raise FormatError(f"{what}: value {vals[k]:g} at index {k} does not fit {dt.name} ({lo:g} .. {hi:g})")
    return vals.astype(dt)


# ---------------------------------------------------------------- NIfTI-1

# NIfTI-1 (348-byte header) and NIfTI-2 (540 bytes): where each field sits, and its type
_NIFTI_LAYOUT = {
    1: {"dim": (40, "8h"), "datatype": (70, "h"), "pixdim": (76, "8f"), "vox_offset": (108, "f"),
        "scl": (112, "2f"), "qform_code": (252, "h"), "sform_code": (254, "h"), "quatern": (256, "6f"),
        "srow": (280, "12f"), "magic": 344},
    2: {"dim": (16, "8q"), "datatype": (12, "h"), "pixdim": (104, "8d"), "vox_offset": (168, "q"),
        "scl": (176, "2d"), "qform_code": (344, "i"), "sform_code": (348, "i"), "quatern": (352, "6d"),
        "srow": (400, "12d"), "magic": 4},
}


def _nifti_header(hdr: bytes, what: str) -> tuple[int, str]:
    """The NIfTI version (1 or 2) and byte order of a header's first bytes."""
    for bo in "<>":
        size = struct.unpack(bo + "i", hdr[:4])[0]
        if size in (348, 540):
            return (1 if size == 348 else 2), bo
    raise FormatError(f"{what}: not a NIfTI file (sizeof_hdr is neither 348 nor 540)")


def _nifti_affine(fields: dict[str, Any], pixdim: tuple[float, ...], dims: tuple[int, int, int]) -> tuple[
        np.ndarray, str]:
    """The voxel-to-RAS+ affine as nibabel chooses it: the sform if its code is set, else the
    qform, else the Analyze default (x flipped, centred); and which one it was."""
    if fields["sform_code"] > 0:
        aff = np.eye(4)
        aff[:3, :] = np.asarray(fields["srow"], dtype=np.float64).reshape(3, 4)
        return aff, "sform"
    zooms = np.array([p if p and np.isfinite(p) else 1.0 for p in pixdim[1:4]], dtype=np.float64)
    if fields["qform_code"] > 0:
        b, c, d, qx, qy, qz = (float(v) for v in fields["quatern"])
        a = np.sqrt(max(0.0, 1.0 - (b * b + c * c + d * d)))
        rot = np.array([[a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c)],
                        [2 * (b * c + a * d), a * a + c * c - b * b - d * d, 2 * (c * d - a * b)],
                        [2 * (b * d - a * c), 2 * (c * d + a * b), a * a + d * d - c * c - b * b]])
        qfac = -1.0 if pixdim[0] < 0 else 1.0
        aff = np.eye(4)
        aff[:3, :3] = rot * np.array([abs(zooms[0]), abs(zooms[1]), qfac * abs(zooms[2])])
        aff[:3, 3] = (qx, qy, qz)
        return aff, "qform"
    z = np.abs(zooms) * np.array([-1.0, 1.0, 1.0])
    aff = np.diag([*z, 1.0])
    aff[:3, 3] = -z * (np.asarray(dims, dtype=np.float64) - 1) / 2.0
    return aff, "none"


def _nifti_pair(path: Path, what: str) -> tuple[Path, Path]:
    """The header and image files of a NIfTI: one ``.nii``, or an ``.hdr``/``.img`` pair."""
    name = path.name.lower()
    for hdr_ext, img_ext in ((".hdr", ".img"), (".hdr.gz", ".img.gz")):
        stem = path.name[: -len(hdr_ext)] if name.endswith(hdr_ext) else \
            path.name[: -len(img_ext)] if name.endswith(img_ext) else None
        if stem is not None:
            hdr, img = path.with_name(stem + hdr_ext), path.with_name(stem + img_ext)
            for f in (hdr, img):
                if not f.exists():
                    raise FormatError(f"{what}: a two-file NIfTI needs {f.name} beside it")
            return hdr, img
    return path, path


def load_nifti(path: str | os.PathLike[str], volume_index: int | None = None,
               ) -> tuple[np.ndarray, tuple[float, float, float], dict[str, Any]]:
    """Read a NIfTI-1 or NIfTI-2 image (``.nii``, ``.nii.gz`` or an ``.hdr``/``.img`` pair, either
    byte order), 3-D or volume ``volume_index`` of a 4-D one, with its scaling and affine.

    ``scl_slope`` 0 or NaN means no scaling (as nibabel reads it). ``meta["affine"]`` is the
    voxel-to-RAS+ matrix nibabel would choose (sform, else qform, else the Analyze default),
    ``meta["affine_source"]`` says which.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib, struct
    >>> h = bytearray(352); struct.pack_into("<i", h, 0, 348)
    >>> struct.pack_into("<8h", h, 40, 3, 2, 2, 2, 1, 1, 1, 1); struct.pack_into("<2h", h, 70, 2, 8)
    >>> struct.pack_into("<8f", h, 76, 1, 1, 1, 3, 1, 1, 1, 1); struct.pack_into("<f", h, 108, 352)
    >>> h[344:348] = b"n+1\\0"
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "a.nii"; _ = p.write_bytes(bytes(h) + bytes(range(8)))
    >>> a, sp, meta = load_nifti(p)
    >>> a.shape, sp, meta["affine_source"]
    ((2, 2, 2), (1.0, 1.0, 3.0), 'none')
    """
    path = Path(path)
    what = str(path)
    hdr_path, img_path = _nifti_pair(path, what)

    def opener(p: Path) -> IO[bytes]:
        return gzip.open(p, "rb") if p.name.lower().endswith(".gz") else open(p, "rb")  # type: ignore[return-value]

    try:
        with opener(hdr_path) as f:
            head = f.read(540)
        version, bo = _nifti_header(head, what) if len(head) >= 4 else (0, "<")
        size = 348 if version == 1 else 540
        if len(head) < size:
            raise FormatError(f"{what}: truncated NIfTI header ({len(head)} of {size} bytes)")
        lay = _NIFTI_LAYOUT[version]
        magic = head[lay["magic"]:lay["magic"] + 3]
        if magic not in (b"n+1", b"ni1", b"n+2", b"ni2"):
            raise FormatError(f"{what}: not a NIfTI file (magic {magic!r}; Analyze 7.5 headers are not read)")
        pair = magic in (b"ni1", b"ni2")
        if pair and hdr_path == img_path:
            raise FormatError(f"{what}: the header says its voxels are in a separate .img file; open the .hdr")

        def field(name: str) -> Any:
            off, fmt = lay[name]
            v = struct.unpack_from(bo + fmt, head, off)
            return v if len(v) > 1 else v[0]

        dim = field("dim")
        datatype = field("datatype")
        pixdim = field("pixdim")
        vox = float(field("vox_offset"))
        if not (np.isfinite(vox) and 0 <= vox < MAX_VOXELS * 8):
            raise FormatError(f"{what}: the NIfTI vox_offset {vox:g} is not a byte offset")
        vox_offset = int(vox)
        slope, inter = (float(v) for v in field("scl"))
        forms = {k: field(k) for k in ("qform_code", "sform_code", "quatern", "srow")}
        ndim = int(dim[0])
        if not 3 <= ndim <= 7 or any(d != 1 for d in dim[5:ndim + 1]):
            raise FormatError(f"{what}: a volume needs 3 dimensions (or 4), the NIfTI has dim = {dim[:ndim + 1]}")
        nx, ny, nz = (int(d) for d in dim[1:4])
        nt = int(dim[4]) if ndim >= 4 else 1
        if min(nx, ny, nz, nt) < 1:
            raise FormatError(f"{what}: NIfTI sizes {nx} x {ny} x {nz} x {nt} must be positive")
        if datatype not in _NIFTI_TYPES:
            raise FormatError(f"{what}: unsupported NIfTI datatype {datatype}; "
                              "supported: (u)int8/16/32/64, float32, float64")
        dt = np.dtype(bo + _NIFTI_TYPES[datatype]) if _NIFTI_TYPES[datatype][1] != "1" \
            else np.dtype(_NIFTI_TYPES[datatype])
        _check_voxels([nx, ny, nz, nt], what)
        k = pick_volume(volume_index, nt, what)
        one = nx * ny * nz * dt.itemsize
        start = max(0, vox_offset) if pair else max(size, vox_offset)
        if not img_path.name.lower().endswith(".gz") and img_path.stat().st_size < start + (k + 1) * one:
            raise FormatError(f"{what}: truncated: volume {k} needs {one} bytes of data from byte {start + k * one}, "
                              f"the file has {max(0, img_path.stat().st_size - start - k * one)}")
        with opener(img_path) as f:
            if _read_upto(f, start + k * one) < start + k * one:  # past the header and extensions
                raise FormatError(f"{what}: truncated before the data of volume {k}")
            # in chunks: memory grows with the data present, not with the size the header declares
            buf = _read_exact(f, one, what, last=k == nt - 1)
    except (OSError, EOFError, zlib.error) as e:
        if isinstance(e, FileNotFoundError):
            raise
        raise FormatError(f"{what}: cannot read NIfTI data ({type(e).__name__})") from None
    arr = np.frombuffer(buf, dtype=dt).reshape(nz, ny, nx)
    if not dt.isnative:
        arr = arr.byteswap().view(dt.newbyteorder("="))
    scaled = np.isfinite(slope) and slope != 0.0 and (slope != 1.0 or (np.isfinite(inter) and inter != 0.0))
    if scaled:
        with np.errstate(over="ignore", invalid="ignore"):
            out = arr.astype(np.float32) * np.float32(slope) + np.float32(inter if np.isfinite(inter) else 0.0)
        if not np.isfinite(out[np.isfinite(arr)] if arr.dtype.kind == "f" else out).all():
            raise FormatError(f"{what}: the NIfTI scaling (scl_slope {slope:g}, scl_inter {inter:g}) "
                              "overflows float32")
        arr = out
    sp = tuple(abs(float(p)) if p and np.isfinite(p) else 1.0 for p in pixdim[1:4])
    affine, source = _nifti_affine(forms, pixdim, (nx, ny, nz))
    return arr, check_spacing(sp), {"format": f"nifti-{version}", "dtype": dtype_name(dt), "scl_slope": slope,
                                    "scl_inter": inter, "scaled": bool(scaled), "affine": affine,
                                    "affine_source": source, "volumes": nt}


def _read_upto(f: IO[bytes], nbytes: int) -> int:
    """Skip ``nbytes`` by reading in chunks; returns the bytes skipped."""
    got = 0
    while got < nbytes:
        part = f.read(min(_CHUNK, nbytes - got))
        if not part:
            break
        got += len(part)
    return got


# ---------------------------------------------------------------- raw and NumPy

_RAW_NAME = re.compile(r"(\d+)x(\d+)x(\d+)(?:_(u?int(?:8|16|32|64)|float32|float64))?")
_DTYPES = {"uint8": "u1", "int8": "i1", "uint16": "u2", "int16": "i2", "uint32": "u4", "int32": "i4",
           "uint64": "u8", "int64": "i8", "float32": "f4", "float64": "f8"}


def load_raw(path: str | os.PathLike[str], dims: tuple[int, int, int], dtype: str = "uint8",
             byte_order: str = "little", header_bytes: int = 0) -> np.ndarray:
    """Read headerless voxels (x fastest) of ``dims`` = (nx, ny, nz); the file size must match.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "v.raw"
    >>> _ = p.write_bytes(np.arange(24, dtype=">i2").tobytes())
    >>> load_raw(p, (4, 3, 2), "int16", "big")[1, 2, 3]
    np.int16(23)
    """
    path = Path(path)
    try:
        nx, ny, nz = dims
    except (TypeError, ValueError):
        raise UsageError(f"raw dims must be three integers nx, ny, nz, got {dims!r}") from None
    if not all(isinstance(d, (int, np.integer)) and not isinstance(d, bool) for d in (nx, ny, nz)):
        raise UsageError(f"raw dims must be three integers nx, ny, nz, got {dims!r}")
    if min(nx, ny, nz) < 1:
        raise UsageError(f"raw dims must be positive, got {nx} x {ny} x {nz}")
    if dtype not in _DTYPES:
        raise UsageError(f"unknown raw type {dtype!r}; known: {', '.join(_DTYPES)}")
    if byte_order not in ("little", "big"):
        raise UsageError(f"byte order must be 'little' or 'big', got {byte_order!r}")
    if isinstance(header_bytes, bool) or not isinstance(header_bytes, (int, np.integer)) or header_bytes < 0:
        raise UsageError(f"header_bytes must be an integer at least 0, got {header_bytes!r}")
    dt = np.dtype(("<" if byte_order == "little" else ">") + _DTYPES[dtype])
    n = nx * ny * nz
    if n > MAX_VOXELS:
        raise UsageError(f"{n} voxels is more than the limit of {MAX_VOXELS}")
    size = path.stat().st_size - header_bytes
    if size < 0:
        raise FormatError(f"{path}: header_bytes {header_bytes} is more than the file's {size + header_bytes} bytes")
    if size != n * dt.itemsize:
        raise FormatError(f"{path}: {size} bytes of data, but {nx} x {ny} x {nz} {dtype} needs {n * dt.itemsize}"
                          " (wrong dims, type or header size?)")
    arr = np.fromfile(path, dtype=dt, count=n, offset=header_bytes).reshape(nz, ny, nx)
    if not dt.isnative:
        arr = arr.byteswap().view(dt.newbyteorder("="))
    return arr


def _npy_header(f: IO[bytes], where: str) -> tuple[tuple[int, ...], np.dtype]:
    """Shape and dtype from an .npy header, checked (numbers only, no pickled objects)."""
    from numpy.lib import format as npf

    try:
        version = npf.read_magic(f)
        shape, _fortran, dtype = (npf.read_array_header_1_0(f) if version == (1, 0)
                                  else npf.read_array_header_2_0(f))
    except Exception as e:  # noqa: BLE001 - NumPy's header parser raises many kinds (tokenize, syntax, ...)
        raise FormatError(f"{where}: not a readable NumPy array header ({type(e).__name__})") from None
    if dtype.kind not in "biuf" or dtype.fields is not None or dtype.subdtype is not None:
        raise FormatError(f"{where}: holds {dtype.kind!r}-kind values ({dtype.str}), not numbers")
    return shape, dtype


def load_numpy(path: str | os.PathLike[str], key: str | None = None) -> np.ndarray:
    """An array of a ``.npy`` file or of one ``.npz`` member, its declared size checked against
    the data present before anything is allocated; numbers only (no pickled objects).

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "a.npy"; np.save(p, np.zeros((2, 3)))
    >>> load_numpy(p).shape
    (2, 3)
    """
    import zipfile

    path = Path(path)

    with open(path, "rb") as f:
        magic = f.read(6)
    if magic[:2] == b"PK":
        try:
            with zipfile.ZipFile(path) as z:
                names = {n[:-4] if n.endswith(".npy") else n: n for n in z.namelist()}
                keys = list(names)
                if key is None:
                    if len(keys) != 1:
                        raise UsageError(f"{path.name} holds {len(keys)} arrays ({', '.join(keys[:8])}); "
                                         "keep one array per file, or pick one with key=... in Python")
                    key = keys[0]
                if key not in names:
                    raise UsageError(f"{path.name} has no array {key!r}; it holds {', '.join(keys[:8])}")
                info = z.getinfo(names[key])
                with z.open(info) as m:
                    shape, dt = _npy_header(m, f"{path.name}[{key}]")
                    _check_voxels(list(shape), f"{path.name}[{key}]")
                    nbytes = int(np.prod(shape, dtype=object)) * dt.itemsize
                    if nbytes > info.file_size:
                        raise FormatError(f"{path.name}[{key}]: truncated: shape {shape} needs {nbytes} bytes, "
                                          f"the archive holds {info.file_size}")
                with np.load(path, allow_pickle=False) as obj:
                    return obj[key]
        except (zipfile.BadZipFile, ValueError, OSError, EOFError, zlib.error) as e:
            if isinstance(e, (FormatError, UsageError)):
                raise
            raise FormatError(f"{path.name}: not a readable NumPy archive ({type(e).__name__})") from None
    with open(path, "rb") as f:
        shape, dt = _npy_header(f, path.name)
        start = f.tell()
    _check_voxels(list(shape), path.name)
    nbytes = int(np.prod(shape, dtype=object)) * dt.itemsize
    have = path.stat().st_size - start
    if nbytes > have:
        raise FormatError(f"{path.name}: truncated: shape {shape} needs {nbytes} bytes of data, the file has {have}")
    try:
        return np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as e:
        raise FormatError(f"{path.name}: not a readable NumPy file ({type(e).__name__})") from None


def read_volume_file(path: str | os.PathLike[str], *, dims: tuple[int, int, int] | None = None,
                     dtype: str | None = None, byte_order: str = "little", header_bytes: int = 0,
                     key: str | None = None, volume_index: int | None = None, allow_external: bool = False,
                     ) -> tuple[np.ndarray, tuple[float, float, float], dict[str, Any]]:
    """Read a volume file by its name: the array (z, y, x), the spacing and the file's fields.

    ``.nrrd``/``.nhdr`` (NRRD), ``.nii``/``.nii.gz``/``.hdr``+``.img`` (NIfTI-1 and NIfTI-2;
    ``volume_index`` picks a volume of a 4-D NRRD or NIfTI), ``.npy``/``.npz`` (arrays in C
    order z, y, x; ``key`` picks an array of an ``.npz``), anything else raw with ``dims`` =
    (nx, ny, nz), ``dtype`` and ``byte_order`` (dims and type may also come from a name like
    ``x_41x41x41_uint8.raw``). ``meta["format"]`` names the format. ``allow_external`` lets a
    detached NRRD header name data files outside its folder.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "v_4x3x2_uint16.raw"
    >>> _ = p.write_bytes(np.arange(24, dtype="<u2").tobytes())
    >>> a, sp, meta = read_volume_file(p)
    >>> a.shape, meta["format"], meta["dtype"]
    ((2, 3, 4), 'raw', 'uint16')
    """
    p = Path(path)
    name = p.name.lower()
    # an .img is one half of a NIfTI pair when its .hdr is beside it, else raw voxels
    stem = p.name[:-7] if name.endswith(".img.gz") else p.name[:-4] if name.endswith(".img") else None
    pair = stem is not None and any(p.with_name(stem + e).exists() for e in (".hdr", ".hdr.gz"))
    nrrd, nifti = name.endswith((".nrrd", ".nhdr")), name.endswith((".nii", ".nii.gz", ".hdr", ".hdr.gz")) or pair
    numpy = name.endswith((".npy", ".npz"))
    # what only a raw file takes: a header that says otherwise must not be silently overruled
    raw_only = [k for k, given in (("dims", dims is not None), ("dtype", dtype is not None),
                                   ("header_bytes", header_bytes != 0), ("byte_order", byte_order != "little"))
                if given]
    if raw_only and (nrrd or nifti or numpy):
        raise UsageError(f"{p.name}: {', '.join(raw_only)}: for raw files only (this file's header gives "
                         "its sizes and type)")
    if volume_index not in (None, 0) and not (nrrd or nifti):
        raise UsageError(f"{p.name} holds one 3-D volume; it has no volume {volume_index}")
    if nrrd:
        return load_nrrd(p, volume_index, allow_external)
    if nifti:
        return load_nifti(p, volume_index)
    if numpy:
        arr = load_numpy(p, key)
        if arr.ndim != 3:
            raise FormatError(f"{p}: a volume array must be 3-D (z, y, x), got shape {arr.shape}")
        return arr, (1.0, 1.0, 1.0), {"format": "numpy", "dtype": dtype_name(arr.dtype)}
    if dims is None or dtype is None:
        m = _RAW_NAME.search(p.name)
        if dims is None and m:
            dims = (int(m.group(1)), int(m.group(2)), int(m.group(3)))
        if dtype is None and m and m.group(4):
            dtype = m.group(4)
    if dims is None:
        raise UsageError(f"{p}: a raw file needs dims=(nx, ny, nz) (and dtype, byte_order)")
    arr = load_raw(p, dims, dtype or "uint8", byte_order, header_bytes)
    return arr, (1.0, 1.0, 1.0), {"format": "raw", "dtype": dtype or "uint8"}
