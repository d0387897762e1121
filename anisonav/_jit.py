"""numba's ``njit`` for every kernel of anisonav: cached on disk when it can be, in memory when not.

``cache=True`` makes numba store compiled kernels beside the source (``__pycache__``) or in
``NUMBA_CACHE_DIR``, so a process does not compile them again.  A system-wide install, a
read-only home or an unwritable ``NUMBA_CACHE_DIR`` leaves numba no place to write: it then
refuses to decorate the function ("cannot cache function …: no locator available").  Here the
kernel is compiled in memory instead (each process compiles what it runs, a few seconds) and
:data:`CACHE_NOTE` says so, and the ``anisonav`` logger once (the command line shows it with
``-v``).

Every module of anisonav takes ``njit`` from here, never from numba directly
(``tests/test_jit.py`` checks it).
"""
from __future__ import annotations

import logging
import sys

import numba

from . import _startup

__all__ = ["njit", "CACHE_NOTE"]


def _load_numpy_support_without_blas() -> None:
    """Import numba's numpy support while ``scipy.linalg`` is hidden, so its BLAS probe fails fast.

    numba probes BLAS (for ``np.dot`` and ``np.linalg`` in compiled code) by importing
    ``scipy.linalg.cython_blas`` when it loads its numpy support, before the first kernel runs.
    A ``None`` entry in ``sys.modules`` makes that import fail at once; the entry is removed
    afterwards, so scipy imports normally later in the process.
    """
    name = "scipy.linalg.cython_blas"
    if name in sys.modules or "numba.np.arraymath" in sys.modules:
        return
    sys.modules[name] = None
    try:
        import numba.np.arraymath  # noqa: F401
    finally:
        del sys.modules[name]


if _startup.COMMAND_LINE:
    _load_numpy_support_without_blas()

#: Why kernels are compiled in memory, once one had to be (None while the cache works).
CACHE_NOTE: str | None = None


def njit(*args, **options):
    """``numba.njit`` with ``cache=True`` falling back to in-memory compilation.

    Takes what ``numba.njit`` takes, used the same ways (``@njit``, ``@njit(cache=True, ...)``).

    Examples
    --------
    >>> @njit(cache=True)
    ... def twice(x):
    ...     return 2 * x
    >>> twice(21)
    42
    """
    if args and callable(args[0]) and len(args) == 1 and not options:
        return _decorate(args[0], {})
    if args:
        raise TypeError("njit takes keyword options only (or a function)")
    return lambda func: _decorate(func, options)


def _decorate(func, options):
    global CACHE_NOTE
    if not options.get("cache"):
        return numba.njit(**options)(func)
    try:
        return numba.njit(**options)(func)
    except RuntimeError as err:
        if "cannot cache" not in str(err):
            raise
    if CACHE_NOTE is None:
        CACHE_NOTE = ("numba cannot write its cache (the package's folder and NUMBA_CACHE_DIR "
                      "are not writable): compiling the kernels in memory, in every process")
        # Kernels are imported when a command first needs them, after the command line has
        # set up logging: with -v this is the one note on stderr.
        logging.getLogger("anisonav").info("note: %s", CACHE_NOTE)
    return numba.njit(**{**options, "cache": False})(func)
