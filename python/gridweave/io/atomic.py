"""Writing files safely: to a temporary name beside the target, renamed when complete, so a
failed run never leaves a half-written file. A new file gets the mode the umask allows (as
``open`` would give it), a replaced file keeps its mode. The path ``-`` means standard output
(for writing) and standard input (for reading)."""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import stat
import sys
import tempfile
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO

STDIO = "-"
_UMASK_LOCK = threading.Lock()


def _umask() -> int:
    with _UMASK_LOCK:  # reading the umask means setting it; keep that to one thread
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def _mode_for(target: Path) -> int:
    try:
        return target.stat().st_mode & 0o7777  # a replaced file keeps its mode
    except OSError:
        return 0o666 & ~_umask()


@contextlib.contextmanager
def _copied_to(write: Callable[[Path], None]) -> Iterator[Path]:
    """Yield a temporary path; once the block succeeds, ``write(tmp)`` delivers it."""
    with tempfile.TemporaryDirectory(prefix="gridweave-") as d:
        tmp_path = Path(d) / "out"
        yield tmp_path
        write(tmp_path)


def _stream(tmp: Path, out: IO[bytes]) -> None:
    with open(tmp, "rb") as fh:
        shutil.copyfileobj(fh, out)
    out.flush()


def _into(target: Path) -> Callable[[Path], None]:
    """A writer that copies a finished file into ``target`` opened for writing (a device or a
    pipe, which a rename would replace by a regular file)."""
    def write(tmp: Path) -> None:
        with open(target, "wb") as out:
            _stream(tmp, out)
    return write


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path; on success it is renamed to ``path``, on error removed.

    ``-`` writes to standard output, and a ``path`` that is a device or a pipe (``/dev/null``,
    ``/dev/stdout``) is written into: the temporary file is copied there once complete. A
    symbolic link is written through (its target is replaced, the link kept). Errors name
    ``path``, never the temporary name.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_path(d / "a.txt") as tmp:
    ...     _ = tmp.write_text("hi")
    >>> (d / "a.txt").read_text(), (d / "a.txt").stat().st_mode & 0o777 == 0o666 & ~_umask()
    ('hi', True)
    >>> with atomic_path(d) as tmp:  # doctest: +ELLIPSIS
    ...     pass
    Traceback (most recent call last):
    ...
    IsADirectoryError: [Errno 21] Is a directory: '...'
    """
    if str(path) == STDIO:
        with _copied_to(lambda tmp: _stream(tmp, sys.stdout.buffer)) as tmp_path:
            yield tmp_path
        return
    target = Path(path)
    real = Path(os.path.realpath(target))  # write through a symbolic link, as open() would
    try:
        st: os.stat_result | None = real.stat()
    except FileNotFoundError:
        st = None
    except OSError as e:
        raise OSError(e.errno, e.strerror, str(target)) from None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(target))
    if st is not None and not stat.S_ISREG(st.st_mode):
        with _copied_to(_into(real)) as tmp_path:
            yield tmp_path
        return
    parent = real.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except FileExistsError:  # a file where the folder should be
        raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), str(target.parent)) from None
    except OSError as e:
        raise OSError(e.errno, e.strerror, str(target.parent)) from None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{real.name}.", suffix=real.suffix, dir=parent)
    except OSError as e:  # the folder cannot be written: say so of the file asked for
        raise OSError(e.errno, e.strerror, str(target)) from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.chmod(tmp_path, _mode_for(real))
        try:
            os.replace(tmp_path, real)
        except OSError as e:
            raise OSError(e.errno, e.strerror, str(target)) from None
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


@contextlib.contextmanager
def input_path(path: str | os.PathLike[str], sniff: dict[bytes, str] | None = None) -> Iterator[Path]:
    """The path to read: ``path`` itself, or for ``-`` a temporary copy of standard input; with
    ``sniff`` (first bytes -> file suffix, longest first) the copy gets the suffix of the format
    its first bytes show, for readers that go by the name.

    Examples
    --------
    >>> with input_path("setup.cfg") as p:
    ...     str(p)
    'setup.cfg'
    """
    if str(path) != STDIO:
        yield Path(path)
        return
    with tempfile.TemporaryDirectory(prefix="gridweave-") as d:
        tmp_path = Path(d) / "stdin"
        from gridweave.io.bounded import MAX_TEXT_BYTES

        with open(tmp_path, "wb") as fh:
            # bounded, like any input file: an endless stream is refused, not copied to disk
            left = MAX_TEXT_BYTES + 1
            while left > 0:
                part = sys.stdin.buffer.read(min(left, 1 << 20))
                if not part:
                    break
                fh.write(part)
                left -= len(part)
        if left <= 0:
            from gridweave.errors import FormatError

            raise FormatError(f"standard input: more than the limit of {MAX_TEXT_BYTES} bytes")
        if sniff:
            with open(tmp_path, "rb") as fh:
                head = fh.read(64)
            suffix = next((ext for magic, ext in sorted(sniff.items(), key=lambda kv: -len(kv[0]))
                           if head.startswith(magic) or head.lstrip().startswith(magic)), None)
            if suffix:
                tmp_path = tmp_path.rename(tmp_path.with_name("stdin" + suffix))
        yield tmp_path
