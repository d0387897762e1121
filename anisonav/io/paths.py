"""Output paths checked before any work: not an input, not another output, writable.

A command calls :func:`check_outputs` with its inputs and outputs (each named by the option that
gave it) before it reads a raster: an output that is the same file as an input (the raster, the
legend, the DEM, an auxiliary raster, a job or query file) or as another output, and an output
whose directory cannot be written, are refused as bad input (exit 2), naming both paths.

"The same file" is decided by identity, not by spelling: ``st_dev`` and ``st_ino`` of the file
(symbolic and hard links, ``./``, ``..`` and case-insensitive names included); a path that does
not exist yet is identified by its resolved directory's identity and its name.  Character and
block devices (``/dev/null``) may be given as several outputs: nothing is stored there to
destroy.

An output is every file it makes: a shapefile ``-o p.shp`` is also ``p.shx``, ``p.dbf``,
``p.prj`` and ``p.cpg`` (:func:`output_files`).  An input is every file it reads: a VRT
(``m.vrt``) also reads its sources, and theirs (:func:`input_files`).

Examples
--------
>>> import os, tempfile
>>> d = tempfile.mkdtemp()
>>> legend = os.path.join(d, "legend.yaml")
>>> _ = open(legend, "w").write("units: []")
>>> check_outputs({"--legend": legend}, {"-o": os.path.join(d, "..", os.path.basename(d),
...                                                        "legend.yaml")})
Traceback (most recent call last):
...
anisonav.errors.InputError: -o .../legend.yaml is the same file as --legend .../legend.yaml: refusing to overwrite an input
"""
from __future__ import annotations

import os
import stat

from ..errors import InputError

__all__ = ["STDOUT", "file_identity", "same_file", "check_outputs", "check_writable",
           "writable_directory", "output_files", "input_files", "vrt_sources"]

#: The path that means standard output, for the outputs that can stream.
STDOUT = "-"


def file_identity(path):
    """A hashable identity of the file ``path`` names, or None (not a local path).

    Existing files: ``('file', st_dev, st_ino)`` (links followed).  A path that does not exist
    yet: ``('new', st_dev, st_ino of its directory, name)``; in a directory that does not exist
    yet, ``('path', resolved path)``; None for a URL or GDAL virtual path.
    """
    name = os.fspath(path)
    if not name or name == STDOUT or "://" in name or name.startswith("/vsi"):
        return None
    try:
        st = os.stat(name)
        return ("file", st.st_dev, st.st_ino)
    except FileNotFoundError:
        pass
    except OSError:
        return None
    target = os.path.realpath(name)  # a dangling link names its target
    try:
        parent = os.stat(os.path.dirname(target) or ".")
    except OSError:  # its directory does not exist yet either (it will be made): the path
        return ("path", os.path.normcase(target))
    return ("new", parent.st_dev, parent.st_ino, os.path.normcase(os.path.basename(target)))


def same_file(a, b) -> bool:
    """Whether ``a`` and ``b`` name the same file (existing or to be created).

    Examples
    --------
    >>> import os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> same_file(os.path.join(d, "x.tif"), os.path.join(d, ".", "x.tif"))
    True
    >>> same_file(os.path.join(d, "x.tif"), os.path.join(d, "y.tif"))
    False
    """
    ia, ib = file_identity(a), file_identity(b)
    return ia is not None and ia == ib


def _is_device(path) -> bool:
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return False
    return stat.S_ISCHR(mode) or stat.S_ISBLK(mode)


def output_files(label: str, path) -> list:
    """``[(label, path)]`` of every file an output makes: the path, and for a shapefile
    (``.shp``) the side files GDAL writes beside it.

    Examples
    --------
    >>> [p for _, p in output_files("-o", "out/p.shp")]
    ['out/p.shp', 'out/p.shx', 'out/p.dbf', 'out/p.prj', 'out/p.cpg']
    >>> output_files("-o", "p.geojson")
    [('-o', 'p.geojson')]
    """
    name = os.fspath(path)
    items = [(label, name)]
    stem, ext = os.path.splitext(name)
    if ext.lower() == ".shp":
        from .vector import SHAPEFILE_SIDECARS

        items += [(f"{label} {name}'s side file", stem + side) for side in SHAPEFILE_SIDECARS]
    return items


def _looks_like_vrt(path: str) -> bool:
    if path.lower().endswith(".vrt"):
        return True
    try:
        with open(path, "rb") as fh:
            return fh.read(64).lstrip().startswith(b"<VRTDataset")
    except OSError:
        return False


def vrt_sources(path, _seen=None) -> list:
    """The local files a GDAL VRT reads (``SourceFilename`` elements, relative ones from the
    VRT's directory), recursively through VRTs that read VRTs; ``[]`` for another file or a
    VRT that does not parse (it fails when read, with its own message)."""
    import xml.etree.ElementTree as ET

    name = os.fspath(path)
    seen = set() if _seen is None else _seen
    key = os.path.realpath(name)
    if key in seen or not os.path.isfile(name) or not _looks_like_vrt(name):
        return []
    seen.add(key)
    try:
        if os.path.getsize(name) > (64 << 20):
            return []
        root = ET.parse(name).getroot()
    except (OSError, ET.ParseError):
        return []
    if root.tag != "VRTDataset":
        return []
    base = os.path.dirname(name)
    found = []
    for element in root.iter("SourceFilename"):
        text = (element.text or "").strip()
        if not text or "://" in text or text.startswith("/vsi"):
            continue
        relative = element.get("relativeToVRT", "0").strip() in ("1", "true", "yes")
        source = os.path.join(base, text) if relative and not os.path.isabs(text) else text
        if source not in found:
            found.append(source)
        found += [s for s in vrt_sources(source, seen) if s not in found]
    return found


def input_files(label: str, path) -> list:
    """``[(label, path)]`` of every file an input reads: the path, a VRT's sources, and a
    shapefile's side files (``.shx``, ``.dbf``, …)."""
    name = os.fspath(path)
    items = [(label, name)] + [(f"a source of {label} {name}", source)
                               for source in vrt_sources(name)]
    stem, ext = os.path.splitext(name)
    if ext.lower() == ".shp":
        from .vector import SHAPEFILE_SIDECARS

        items += [(f"a side file of {label} {name}", stem + side) for side in SHAPEFILE_SIDECARS]
    return items


def _named(items):
    """``[(label, path)]`` of a mapping or pairs; None and empty paths dropped, lists expanded."""
    pairs = items.items() if hasattr(items, "items") else items
    out = []
    for label, value in pairs:
        values = value if isinstance(value, (list, tuple)) else [value]
        out += [(label, os.fspath(v)) for v in values if v not in (None, "")]
    return out


def check_outputs(inputs, outputs, *, writable: bool = True) -> None:
    """Refuse outputs that would destroy an input or each other, or that cannot be written.

    Parameters
    ----------
    inputs, outputs : mapping or sequence of (label, path)
        The label is how the user gave the path (``--legend``, ``-o``, ``job 3 geojson``); a
        value may be a list of paths.  ``-`` (standard output) and None are skipped.
    writable : bool
        Also check that each output's directory (or device) can be written.

    Raises
    ------
    InputError
        The first problem found, naming both paths (exit 2).
    """
    ins = [(label, path, file_identity(path)) for given, name in _named(inputs)
           for label, path in input_files(given, name)]
    seen = []
    for label, path in [item for given, name in _named(outputs)
                        for item in output_files(given, name)]:
        if path == STDOUT:
            continue
        ident = file_identity(path)
        if ident is not None and not _is_device(path):
            for in_label, in_path, in_ident in ins:
                if in_ident == ident:
                    raise InputError(f"{label} {path} is the same file as {in_label} {in_path}: "
                                     "refusing to overwrite an input")
            for out_label, out_path, out_ident in seen:
                if out_ident == ident:
                    raise InputError(f"{label} {path} and {out_label} {out_path} are the same "
                                     "file: give each output its own path")
            seen.append((label, path, ident))
        if writable:
            check_writable(path, label)


def writable_directory(directory) -> str | None:
    """Why files cannot be created in ``directory`` (or in the directories that would be made
    for it: its nearest existing ancestor is checked), or None if they can."""
    directory = os.path.abspath(os.fspath(directory) or ".")
    probe = directory
    while not os.path.exists(probe):
        parent = os.path.dirname(probe)
        if parent == probe:
            break
        probe = parent
    if not os.path.isdir(probe):
        return f"{probe} is not a directory"
    if not os.access(probe, os.W_OK | os.X_OK):
        return f"no permission to create files in {probe}" if probe == directory else \
            f"cannot create {directory}: no permission to create files in {probe}"
    return None


def check_writable(path, label: str = "output", *, create_dirs: bool = False) -> None:
    """Refuse (exit 2) an output that cannot be written: its directory is missing (unless
    ``create_dirs``) or not writable, it is a directory, or a device or FIFO not writable.

    Examples
    --------
    >>> check_writable("/nonexistent-dir/x.geojson", "-o")
    Traceback (most recent call last):
    ...
    anisonav.errors.InputError: -o /nonexistent-dir/x.geojson: directory /nonexistent-dir does not exist
    """
    name = os.fspath(path)
    if name == STDOUT:
        return
    target = os.path.realpath(name) if os.path.islink(name) else name
    if os.path.isdir(target):
        raise InputError(f"{label} {name}: is a directory")
    if os.path.exists(target) and not os.path.isfile(target):  # a device, FIFO or socket
        if not os.access(target, os.W_OK):
            raise InputError(f"{label} {name}: no permission to write it")
        return
    directory = os.path.dirname(os.path.abspath(target))
    if not create_dirs and not os.path.isdir(directory):
        raise InputError(f"{label} {name}: directory {directory} does not exist")
    why = writable_directory(directory)
    if why is not None:
        raise InputError(f"{label} {name}: {why}")
