"""Atomic output files: write to a temporary name in the same directory, then rename.

A reader (or a CI job comparing outputs) never sees a half-written file, and a failure never
leaves a partial file behind: the temporary file is removed and the destination is untouched.
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

__all__ = ["atomic_output", "write_bytes_atomic", "write_text_atomic", "write_all"]


@contextlib.contextmanager
def atomic_output(path, suffix: str | None = None):
    """Yield a temporary path next to ``path``; on success it is renamed over ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        The final destination. Its directory must exist.
    suffix : str, optional
        Suffix of the temporary name; by default ``path``'s own suffix, so that writers which
        pick a format from the extension (GDAL, matplotlib) choose the same one.

    Yields
    ------
    pathlib.Path
        Where to write. It does not exist yet (the name is reserved, then released), so the
        writer may create it in any way it likes.

    Examples
    --------
    >>> import tempfile, os
    >>> d = tempfile.mkdtemp()
    >>> with atomic_output(os.path.join(d, "out.txt")) as tmp:
    ...     _ = tmp.write_text("hello")
    >>> open(os.path.join(d, "out.txt")).read()
    'hello'
    """
    final = Path(os.fspath(path))
    directory = final.parent if str(final.parent) else Path(".")
    if not directory.is_dir():
        from ..errors import InputError

        raise InputError(f"cannot write {final}: directory {directory} does not exist")
    if suffix is None:
        suffix = final.suffix
    fd, tmp_name = tempfile.mkstemp(prefix=f".{final.name}.", suffix=f".tmp{suffix}", dir=directory)
    os.close(fd)
    tmp = Path(tmp_name)
    tmp.unlink()  # let the writer create it (GDAL refuses to overwrite some existing files)
    try:
        yield tmp
        if not tmp.exists():
            raise RuntimeError(f"nothing was written to {final}")
        # Honour the umask like an ordinary open() would (mkstemp creates 0600 files).
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, final)
    except BaseException:
        for leftover in (tmp, *_sidecars(tmp)):
            with contextlib.suppress(OSError):
                leftover.unlink()
        raise
    else:
        for leftover in _sidecars(tmp):  # e.g. GDAL's .aux.xml next to the temporary name
            with contextlib.suppress(OSError):
                leftover.unlink()


def _sidecars(tmp: Path):
    return [tmp.with_name(tmp.name + ext) for ext in (".aux.xml", ".ovr", ".msk")]


def write_bytes_atomic(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_output(path) as tmp:
        tmp.write_bytes(data)


def write_text_atomic(path, text: str, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (no newline translation)."""
    with atomic_output(path) as tmp:
        with open(tmp, "w", encoding=encoding, newline="") as fh:
            fh.write(text)


def write_all(outputs, like) -> None:
    """All outputs or none: each goes to a temporary name; all are renamed once all are written.

    ``outputs``: ``(kind, path, payload)`` with kind ``'bytes'`` (payload: bytes) or
    ``'geotiff'`` (payload: ``(arrays, band names, dtype)``, on ``like``'s grid, NaN nodata).
    """
    import math

    from .raster import write_geotiff

    with contextlib.ExitStack() as stack:
        for kind, path, payload in outputs:
            tmp = stack.enter_context(atomic_output(path))
            if kind == "geotiff":
                arrays, names, dtype = payload
                write_geotiff(tmp, arrays, names, like=like, dtype=dtype, nodata=math.nan,
                              atomic=False)
            else:
                tmp.write_bytes(payload)
