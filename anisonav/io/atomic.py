"""Output files that never destroy anything: atomic replacement where it is safe, write-through
where it is not, and no temporary file left behind by a failure or a signal.

What an output path is decides how it is written:

* a **new path**, or an existing **regular file**: the bytes go to a temporary name in the same
  directory, renamed over the destination once every output of the command is written.  A
  reader never sees a half-written file; a failure leaves the destination untouched.
* a **symbolic link**: it is followed.  The link stays a link and its target gets the bytes, by
  the rule of what the target is (a dangling link creates its target).
* a **character or block device, a FIFO or a socket** (``/dev/null``, ``/dev/stdout``, a named
  pipe): written *through* — opened for writing and given the bytes, never replaced by a
  regular file.  The bytes are first assembled in a temporary file of the system's temporary
  directory, so a writer that seeks (GDAL) works, and are streamed after the files are renamed.

Every temporary file is recorded in a registry while it exists; :func:`remove_temporaries`
(called by the signal handlers of :mod:`anisonav.interrupts`, and at exit) deletes them.

A failed write (a full disk: ``ENOSPC``, a quota, an I/O error) raises :class:`OutputError`, one
line naming the output; the outputs renamed before it, and every other file, stay whole.
"""
from __future__ import annotations

import atexit
import contextlib
import errno
import os
import shutil
import stat
import tempfile
import threading
from pathlib import Path

from ..errors import AnisonavError, InputError

__all__ = [
    "OutputError", "atomic_output", "atomic_outputs", "write_bytes_atomic", "write_text_atomic",
    "output_kind", "remove_temporaries", "live_temporaries", "write_all", "stdout_output",
]

#: Sidecar files GDAL may create next to a raster it writes (PAM, overviews, masks).
_SIDECARS = (".aux.xml", ".ovr", ".msk")

_LIVE: set[str] = set()
_LIVE_LOCK = threading.Lock()


class OutputError(AnisonavError):
    """An output could not be written (disk full, quota, I/O error): exit 1, one line."""

    exit_code = 1


# -- the registry of live temporary files ----------------------------------------------------

def _register(path: str) -> None:
    with _LIVE_LOCK:
        _LIVE.add(path)


def _forget(path: str) -> None:
    with _LIVE_LOCK:
        _LIVE.discard(path)


def live_temporaries() -> list[str]:
    """The temporary files that exist right now (for tests and diagnostics)."""
    with _LIVE_LOCK:
        return sorted(_LIVE)


def remove_temporaries() -> None:
    """Delete every live temporary file and its GDAL sidecars.

    Safe to call from a signal handler: it only unlinks (no allocation-heavy work, no locks held
    by the interrupted code are needed — the registry's lock is not taken when it is held).
    """
    acquired = _LIVE_LOCK.acquire(blocking=False)
    try:
        for name in list(_LIVE):
            for leftover in (name, *(name + ext for ext in _SIDECARS)):
                with contextlib.suppress(OSError):
                    os.unlink(leftover)
            _LIVE.discard(name)
    finally:
        if acquired:
            _LIVE_LOCK.release()


atexit.register(remove_temporaries)


# -- what an output path is ------------------------------------------------------------------

def output_kind(path) -> tuple[str, str]:
    """``(kind, target)``: how ``path`` is written and where the bytes really go.

    ``kind`` is ``'file'`` (a new path or a regular file: atomic replacement) or ``'stream'``
    (a device, FIFO or socket: written through); ``target`` is ``path`` with symbolic links
    followed (a dangling link's target, which will be created).

    Raises
    ------
    InputError
        ``path`` is a directory, or its directory does not exist.

    Examples
    --------
    >>> import tempfile, os
    >>> d = tempfile.mkdtemp()
    >>> output_kind(os.path.join(d, "new.txt"))[0]
    'file'
    """
    given = os.fspath(path)
    target = os.path.realpath(given) if os.path.islink(given) else given
    try:
        st = os.stat(target)
    except FileNotFoundError:
        directory = os.path.dirname(os.path.abspath(target))
        if not os.path.isdir(directory):
            where = f" (the target of the link {given})" if target != given else ""
            raise InputError(f"cannot write {target}{where}: directory {directory} does not "
                             "exist") from None
        return "file", target
    except OSError as err:
        raise InputError(f"cannot write {given}: {err.strerror or err}") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"cannot write {given}: it is a directory")
    if stat.S_ISREG(st.st_mode):
        return "file", target
    return "stream", target


# -- one output ------------------------------------------------------------------------------

class _Pending:
    """One output being written: its temporary file, and how it is committed."""

    def __init__(self, path, suffix: str | None):
        self.path = os.fspath(path)
        self.kind, self.target = output_kind(self.path)
        if suffix is None:
            suffix = Path(self.target).suffix if self.kind == "file" else Path(self.path).suffix
        if self.kind == "file":
            directory = os.path.dirname(os.path.abspath(self.target))
            prefix = f".{os.path.basename(self.target)}."
        else:  # never create files in /dev: assemble the bytes in the temporary directory
            directory, prefix = None, ".anisonav-stream."
        fd, name = tempfile.mkstemp(prefix=prefix, suffix=f".tmp{suffix}", dir=directory)
        _register(name)
        os.close(fd)
        os.unlink(name)  # let the writer create it (GDAL refuses to overwrite some files)
        self.tmp = Path(name)

    def commit(self) -> None:
        if not self.tmp.exists():
            raise RuntimeError(f"nothing was written to {self.path}")
        if self.kind == "file":
            # Honour the umask like an ordinary open() would (mkstemp creates 0600 files).
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(self.tmp, 0o666 & ~umask)
            os.replace(self.tmp, self.target)
            _forget(str(self.tmp))
        else:
            with open(self.tmp, "rb") as src, open(self.target, "wb") as dst:
                shutil.copyfileobj(src, dst, 1 << 20)
        self.discard()

    def discard(self) -> None:
        for leftover in (self.tmp, *(self.tmp.with_name(self.tmp.name + ext)
                                     for ext in _SIDECARS)):
            with contextlib.suppress(OSError):
                leftover.unlink()
        _forget(str(self.tmp))


def _as_output_error(err: BaseException, pending) -> OutputError | None:
    """An :class:`OutputError` for a failed write (disk full, I/O error), else None."""
    code = getattr(err, "errno", None)
    text = str(err)
    if code is None and "No space left on device" in text:  # GDAL's errors carry no errno
        code = errno.ENOSPC
    if code not in (errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EFBIG, errno.EROFS,
                    errno.EACCES, errno.EPERM):
        return None
    name = pending.path if pending is not None else "an output"
    reason = os.strerror(code)
    return OutputError(f"cannot write {name}: {reason}; the existing outputs are left as they were")


class OutputSet:
    """Several outputs written all or none; see :func:`atomic_outputs`."""

    def __init__(self):
        self._pending: list[_Pending] = []
        self._current: _Pending | None = None

    def path(self, path, suffix: str | None = None) -> Path:
        """A temporary path to write ``path``'s bytes to (it does not exist yet).

        ``suffix`` defaults to the destination's, so that writers choosing a format from the
        extension (GDAL, matplotlib) choose the same one.
        """
        pending = _Pending(path, suffix)
        self._pending.append(pending)
        self._current = pending
        return pending.tmp

    def _commit(self) -> None:
        from ..interrupts import signals_held

        # Files first, under held signals (an interrupt cannot fall between two renames);
        # streams last, as they cannot be taken back (and a FIFO may wait for its reader, which
        # an interrupt must be able to stop).
        for pending in self._pending:
            if not pending.tmp.exists():
                raise RuntimeError(f"nothing was written to {pending.path}")
        with signals_held():
            for pending in self._pending:
                if pending.kind == "file":
                    self._current = pending
                    pending.commit()
        for pending in self._pending:
            if pending.kind == "stream":
                self._current = pending
                pending.commit()

    def _discard(self) -> None:
        for pending in self._pending:
            pending.discard()


@contextlib.contextmanager
def atomic_outputs():
    """Write several outputs all or none.

    Yields an object whose ``path(dest)`` gives a temporary path for each destination.  When the
    block ends without an error, every file is renamed over its destination (and every device
    or FIFO given its bytes); on an error (or a signal), every temporary file is removed and the
    destinations are untouched.

    Raises
    ------
    OutputError
        A write failed for want of space or another I/O reason (exit 1).

    Examples
    --------
    >>> import tempfile, os
    >>> d = tempfile.mkdtemp()
    >>> with atomic_outputs() as out:
    ...     _ = out.path(os.path.join(d, "a.txt")).write_text("A")
    ...     _ = out.path(os.path.join(d, "b.txt")).write_text("B")
    >>> sorted(os.listdir(d))
    ['a.txt', 'b.txt']
    """
    outputs = OutputSet()
    try:
        yield outputs
        outputs._commit()
    except BaseException as err:
        outputs._discard()
        converted = _as_output_error(err, outputs._current) if isinstance(err, Exception) \
            else None
        if converted is not None:
            raise converted from None
        raise


@contextlib.contextmanager
def atomic_output(path, suffix: str | None = None):
    """Yield a temporary path for ``path``; on success it is renamed over ``path`` (or streamed
    into it, for a device or FIFO).

    Parameters
    ----------
    path : str or os.PathLike
        The final destination. Its directory must exist.
    suffix : str, optional
        Suffix of the temporary name; by default ``path``'s own suffix.

    Yields
    ------
    pathlib.Path
        Where to write. It does not exist yet, so the writer may create it in any way it likes.

    Examples
    --------
    >>> import tempfile, os
    >>> d = tempfile.mkdtemp()
    >>> with atomic_output(os.path.join(d, "out.txt")) as tmp:
    ...     _ = tmp.write_text("hello")
    >>> open(os.path.join(d, "out.txt")).read()
    'hello'
    """
    with atomic_outputs() as outputs:
        yield outputs.path(path, suffix)


@contextlib.contextmanager
def stdout_output(suffix: str = ""):
    """Yield a temporary path whose bytes go to standard output when the block succeeds (for
    writers that need a file, such as GDAL's); the file is removed either way."""
    import sys

    fd, name = tempfile.mkstemp(prefix=".anisonav-stdout.", suffix=f".tmp{suffix}")
    _register(name)
    os.close(fd)
    os.unlink(name)
    tmp = Path(name)
    pending = types_namespace(path="-", tmp=tmp)
    try:
        yield tmp
        if not tmp.exists():
            raise RuntimeError("nothing was written to standard output")
        out = sys.stdout.buffer
        with open(tmp, "rb") as src:
            shutil.copyfileobj(src, out, 1 << 20)
        out.flush()
    except Exception as err:
        converted = _as_output_error(err, pending)
        if converted is not None:
            raise converted from None
        raise
    finally:
        for leftover in (tmp, *(tmp.with_name(tmp.name + ext) for ext in _SIDECARS)):
            with contextlib.suppress(OSError):
                leftover.unlink()
        _forget(name)


def types_namespace(**values):
    from types import SimpleNamespace

    return SimpleNamespace(**values)


def write_bytes_atomic(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (through, for a device or FIFO)."""
    with atomic_output(path) as tmp:
        tmp.write_bytes(data)


def write_text_atomic(path, text: str, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (no newline translation)."""
    with atomic_output(path) as tmp:
        with open(tmp, "w", encoding=encoding, newline="") as fh:
            fh.write(text)


def write_all(outputs, like) -> None:
    """All outputs or none: each goes to a temporary name; all are renamed once all are written
    (devices and FIFOs are given their bytes last).

    ``outputs``: ``(kind, path, payload)`` with kind ``'bytes'`` (payload: bytes),
    ``'geotiff'`` (payload: ``(arrays, band names, dtype)``, on ``like``'s grid, NaN nodata, or
    ``(arrays, band names, dtype, nodata)``) or ``'vector'`` (payload: ``(GeoJSON features,
    CRS WKT, OGR driver)``, see :func:`anisonav.io.vector.write_paths`; a shapefile's sidecar
    files are outputs too).
    """
    import math

    from .raster import write_geotiff

    with atomic_outputs() as files:
        for kind, path, payload in outputs:
            tmp = files.path(path)
            if kind == "geotiff":
                arrays, names, dtype, *nodata = payload  # nodata: NaN unless given (integers)
                write_geotiff(tmp, arrays, names, like=like, dtype=dtype,
                              nodata=nodata[0] if nodata else math.nan, atomic=False)
            elif kind == "vector":
                _write_vector(files, path, tmp, payload)
            else:
                tmp.write_bytes(payload)


def _write_vector(files, path, tmp, payload) -> None:
    """A vector output (:func:`anisonav.io.vector.write_paths`) at ``tmp``; the files GDAL
    writes beside it (a shapefile's ``.shx``, ``.dbf``, …) become outputs of their own."""
    import warnings

    from .vector import SHAPEFILE_SIDECARS, write_paths

    features, crs_wkt, driver = payload
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # shapefiles' 10-character names
        write_paths(tmp, features, crs_wkt, driver)
    if driver != "ESRI Shapefile":
        return
    stem = os.path.splitext(os.fspath(path))[0]
    for ext in SHAPEFILE_SIDECARS:
        written = tmp.with_suffix(ext)
        if written.exists():
            os.replace(written, files.path(stem + ext, suffix=ext))
