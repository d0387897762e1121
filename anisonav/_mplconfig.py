"""A writable configuration folder for matplotlib, before it is imported.

matplotlib keeps its font cache in ``MPLCONFIGDIR`` (default ``~/.config/matplotlib``).  For a
user whose home is read-only (a service account, a locked-down CI runner) it falls back to a
temporary folder *and warns on stderr* on every run, which breaks anisonav's promise of a quiet
stderr.  When the folder cannot be written, anisonav points ``MPLCONFIGDIR`` at a private
temporary folder itself (removed at exit); the only cost is a font cache rebuilt per process.
"""
from __future__ import annotations

import atexit
import os
import shutil
import tempfile

__all__ = ["ensure_mpl_config"]


def _default_dir() -> str:
    base = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    return os.path.join(base, "matplotlib")


def _writable(directory: str) -> bool:
    probe = directory
    while not os.path.exists(probe):
        parent = os.path.dirname(probe)
        if parent == probe:
            return False
        probe = parent
    return os.path.isdir(probe) and os.access(probe, os.W_OK | os.X_OK)


def ensure_mpl_config() -> None:
    """Set ``MPLCONFIGDIR`` to a private temporary folder if the usual one is not writable."""
    if os.environ.get("MPLCONFIGDIR") or _writable(_default_dir()):
        return
    try:
        folder = tempfile.mkdtemp(prefix="anisonav-mpl-")
    except OSError:
        return  # no writable temporary folder either: let matplotlib say so
    os.environ["MPLCONFIGDIR"] = folder
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
