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
    "write_stdout", "gdal_stderr",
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


#: What GDAL, libtiff and SQLite say for want of space (their errors carry no errno).
_NO_SPACE_TEXTS = ("no space left on device", "disk is full", "database or disk is full",
                   "disk quota exceeded")
_WRITE_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EFBIG, errno.EROFS,
                 errno.EACCES, errno.EPERM)


def _chain(err: BaseException):
    seen = set()
    while err is not None and id(err) not in seen and len(seen) < 16:
        seen.add(id(err))
        yield err
        err = err.__cause__ or err.__context__


def _no_space_left(path, margin: int = 64 << 10) -> bool:
    """Whether the file system that ``path`` is (to be) written on has less than ``margin``
    bytes left (0: none at all) for this user (root may use the reserved blocks)."""
    try:
        st = os.statvfs(os.path.dirname(os.path.abspath(os.fspath(path))) or ".")
    except (OSError, ValueError, TypeError):
        return False
    blocks = st.f_bfree if hasattr(os, "geteuid") and os.geteuid() == 0 else st.f_bavail
    return blocks * st.f_frsize <= margin if margin else blocks == 0


def _gdal_error(err: BaseException) -> bool:
    module = type(err).__module__ or ""
    return module.startswith(("rasterio", "pyogrio", "fiona", "osgeo"))


def _write_errno(err: BaseException, pending) -> int | None:
    """The errno of a failed write: the exception's (or its causes'), what GDAL's message
    says, or ENOSPC when GDAL failed on a file system with no space left."""
    for link in _chain(err):  # GDAL's exceptions carry its own error numbers, not errno's
        code = getattr(link, "errno", None) if not _gdal_error(link) else None
        if code in _WRITE_ERRNOS:
            return code
    text = " ".join(str(link) for link in _chain(err)).lower()
    if any(words in text for words in _NO_SPACE_TEXTS):
        return errno.ENOSPC
    if pending is not None and _gdal_error(err) and ("write" in text or "failed" in text) and \
            _no_space_left(getattr(pending, "tmp", None) or pending.path):
        return errno.ENOSPC
    return None


def _written_note(written) -> str:
    if not written:
        return "no output was written (the existing files are left as they were)"
    return f"written before it: {', '.join(written)}; no other output was written"


def _as_output_error(err: BaseException, pending, written=()) -> OutputError | None:
    """An :class:`OutputError` for a failed write (disk full, I/O error), else None;
    ``written``: the outputs already in place (renamed or streamed) when it failed."""
    code = _write_errno(err, pending)
    if code is None:
        return None
    name = pending.path if pending is not None else "an output"
    if name == "-":
        name = "standard output"
    return OutputError(f"cannot write {name}: {os.strerror(code)}; {_written_note(written)}")


class OutputSet:
    """Several outputs written all or none; see :func:`atomic_outputs`."""

    def __init__(self):
        self._pending: list[_Pending] = []
        self._current: _Pending | None = None
        self.written: list[str] = []  # the outputs in place, in the order they were committed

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
            # Some GDAL writers (the shapefile's) do not report a full disk and leave empty
            # or cut files: a file system left without a single free block fails the write.
            if pending.kind == "file" and _no_space_left(pending.tmp, margin=0):
                self._current = pending
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), pending.path)
        with signals_held():
            for pending in self._pending:
                if pending.kind == "file":
                    self._current = pending
                    pending.commit()
                    self.written.append(pending.path)
        for pending in self._pending:
            if pending.kind == "stream":
                self._current = pending
                pending.commit()
                self.written.append(pending.path)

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
        converted = _as_output_error(err, outputs._current, outputs.written) \
            if isinstance(err, Exception) else None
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
        with open(tmp, "rb") as src:
            for block in iter(lambda: src.read(1 << 20), b""):
                write_stdout(block, flush=False)
        sys.stdout.flush()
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


def write_stdout(data, flush: bool = True, written=()) -> None:
    """Write ``data`` (bytes or str, UTF-8) to standard output, all of it.

    A pipe's reader that goes away (``| head``) raises :class:`BrokenPipeError` (the command
    line exits 1); a full device (``> /dev/full``) raises :class:`OutputError` naming standard
    output (and ``written``, the outputs already in place).  ``sys.stdout.write`` alone may lose the end of a large write without a word: the
    buffered writer can report a short write that the text layer drops; here every byte is
    written or an error raised.
    """
    import sys

    if isinstance(data, str):
        data = data.encode("utf-8")
    out = sys.stdout
    buffer = getattr(out, "buffer", None)
    try:
        out.flush()
        if buffer is None:  # a text-only stream (a test's StringIO)
            out.write(data.decode("utf-8"))
        else:
            view = memoryview(data)
            while view:
                n = buffer.write(view)
                view = view[len(view) if n is None else n:]
        if flush:
            out.flush()
    except BrokenPipeError:
        raise
    except OSError as err:
        converted = _as_output_error(err, types_namespace(path="-", tmp=None), written)
        if converted is not None:
            raise converted from None
        raise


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
                with gdal_stderr():
                    write_geotiff(tmp, arrays, names, like=like, dtype=dtype,
                                  nodata=nodata[0] if nodata else math.nan, atomic=False)
            elif kind == "vector":
                with gdal_stderr():
                    _write_vector(files, path, tmp, payload)
            else:
                tmp.write_bytes(payload)


@contextlib.contextmanager
def gdal_stderr():
    """Hold what C libraries write straight to the process's stderr (libtiff's
    ``_tiffWriteProc: No space left on device.`` lines, below GDAL's error handler) while a
    GDAL writer runs: replayed if the block succeeds, dropped if it fails (the failure is one
    :class:`OutputError` line).  A writer that "succeeds" while libtiff said that the disk is
    full (GDAL does not always pass it on) has failed: ``OSError(ENOSPC)``.  Does nothing where
    stderr is not a file descriptor (tests' CliRunner) or in a thread other than the main
    one."""
    import sys

    try:
        fd = sys.__stderr__.fileno() if sys.__stderr__ is not None else -1
    except (AttributeError, OSError, ValueError):
        fd = -1
    if fd < 0 or threading.current_thread() is not threading.main_thread():
        yield
        return
    try:
        sys.__stderr__.flush()
        hold = tempfile.TemporaryFile()
    except OSError:
        yield
        return
    saved = os.dup(fd)
    os.dup2(hold.fileno(), fd)
    held = b""
    try:
        yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)
        try:
            hold.seek(0)
            held = hold.read(1 << 20)
        except OSError:
            pass
        hold.close()
    text = held.decode("utf-8", "replace").lower()
    if any(words in text for words in _NO_SPACE_TEXTS):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    if held:
        with contextlib.suppress(OSError):
            os.write(fd, held)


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
