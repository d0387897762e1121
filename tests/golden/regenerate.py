#!/usr/bin/env python
"""Regenerate (or check) the golden outputs of every sample query, and the README gallery.

For every query of every sample map (``sample_maps/<map>/queries.yaml``) this runs, through
click's ``CliRunner``, exactly the command a user would type::

    anisonav plan sample_maps/<map>/<map>.tif --legend sample_maps/<map>/legend.yaml \\
        --pixel --start C,R --goal C,R -o <query>.geojson --png <query>.png

and stores under ``tests/golden/<map>/``:

* ``<query>.png``: the overlay, byte for byte as the command wrote it;
* ``<query>.geojson``: the GeoJSON, when the command succeeds (exit 0);
* ``<query>.loop.json``: when it refuses (exit 4, a negative-cost loop; the PNG then shows the
  loop): the exit code, the ``Error:`` message, and the loop (cost at full precision, units,
  cells as ``[col, row]``) as the Python API reports it;

then ``tests/golden/manifest.json`` (every case, its command, exit code and the sha256 of its
files, plus the versions of the libraries that compute and encode) and the gallery composites
under ``docs/gallery/``, built from the golden PNGs with numpy only.

Usage::

    python tests/golden/regenerate.py                 # regenerate everything (make golden)
    python tests/golden/regenerate.py hillside zigzag # only these maps (and the gallery)
    python tests/golden/regenerate.py --check         # compare, write nothing; exit 1 on a change
    python tests/golden/regenerate.py --check --diff /tmp/golden-diff   # + old|new|diff images

``tests/test_golden.py`` imports this file and uses the same functions to render and compare.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from anisonav.testing import GEOJSON_REL, geojson_differences
from anisonav.testing import side_by_side as _side_by_side

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = ROOT / "tests" / "golden"
SAMPLES = ROOT / "sample_maps"
GALLERY = ROOT / "docs" / "gallery"
MANIFEST = GOLDEN / "manifest.json"

#: Relative tolerance of every float of the GeoJSON and of the loop cost: the one that
#: ``anisonav.testing.assert_geojson_matches`` offers users (floats differ in their last digits
#: between CPUs; pixels, integers and strings are compared exactly).
REL_TOL = GEOJSON_REL
#: White gap between the panels of a composite, in pixels.
GAP = 12


# -- the cases ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class Case:
    """One sample query: a map (folder of ``sample_maps``) and a named start/goal pair."""

    map: str
    query: str
    start: tuple  # (col, row), as --pixel takes it
    goal: tuple

    @property
    def id(self) -> str:
        return f"{self.map}/{self.query}"

    @property
    def raster(self) -> str:
        return f"sample_maps/{self.map}/{self.map}.tif"

    @property
    def legend(self) -> str:
        return f"sample_maps/{self.map}/legend.yaml"

    def argv(self, geojson: str, png: str, root: Path = ROOT) -> list:
        return ["plan", str(root / self.raster), "--legend", str(root / self.legend), "--pixel",
                "--start", "%d,%d" % self.start, "--goal", "%d,%d" % self.goal,
                "-o", geojson, "--png", png]

    @property
    def command(self) -> str:
        """The command line, as a user runs it from the repository root."""
        return (f"anisonav plan {self.raster} --legend {self.legend} --pixel "
                f"--start {self.start[0]},{self.start[1]} --goal {self.goal[0]},{self.goal[1]} "
                f"-o {self.query}.geojson --png {self.query}.png")

    def golden(self, suffix: str) -> Path:
        return GOLDEN / self.map / f"{self.query}{suffix}"


#: Complete sample maps that ``anisonav plan`` cannot plan yet, with the reason. They get no
#: golden; ``tests/test_golden.py`` checks that they still fail and asks to remove them from here
#: (then ``make golden``) as soon as the command plans them.
def sample_maps() -> list:
    """Folders of ``sample_maps`` that are complete: raster, legend, queries and README.

    (A map being added counts once its README is written, the last step of adding one.)
    """
    return [d.name for d in sorted(SAMPLES.iterdir())
            if d.is_dir() and all((d / f).is_file() for f in
                                  (f"{d.name}.tif", "legend.yaml", "queries.yaml", "README.md"))]


def sample_cases(maps=None) -> list:
    """Every query of the (given, else all complete) sample maps, in folder then file order."""
    import yaml

    cases = []
    for name in maps or sample_maps():
        doc = yaml.safe_load((SAMPLES / name / "queries.yaml").read_text(encoding="utf-8"))
        for q in doc["queries"]:
            cases.append(Case(name, str(q["name"]), tuple(int(v) for v in q["start"]),
                              tuple(int(v) for v in q["goal"])))
    return cases


def manifest_cases(manifest=None) -> list:
    """The cases the committed goldens cover (from ``manifest.json``)."""
    manifest = manifest if manifest is not None else read_manifest()
    return [Case(c["map"], c["query"], tuple(c["start"]), tuple(c["goal"]))
            for c in manifest.get("cases", [])]


def read_manifest() -> dict:
    return json.loads(MANIFEST.read_text(encoding="utf-8")) if MANIFEST.is_file() else {}


# -- running a case ----------------------------------------------------------------------------

@dataclass
class Outcome:
    """What ``anisonav plan`` produced for a case."""

    exit_code: int
    png: bytes | None
    geojson: str | None = None      # exit 0
    message: str | None = None      # stderr (the Error: line) when it fails
    loop: dict | None = None        # exit 4: {"cost", "units", "cells": [[col, row], ...]}


def run_case(case: Case) -> Outcome:
    """Run the case's command through click's CliRunner, in a temporary directory."""
    from click.testing import CliRunner

    from anisonav.cli.main import cli

    with tempfile.TemporaryDirectory(prefix="anisonav-golden-") as tmp:
        geojson, png = Path(tmp) / "out.geojson", Path(tmp) / "out.png"
        result = CliRunner().invoke(cli, case.argv(str(geojson), str(png)), catch_exceptions=False)
        out = Outcome(exit_code=result.exit_code,
                      png=png.read_bytes() if png.is_file() else None,
                      geojson=geojson.read_text(encoding="utf-8") if geojson.is_file() else None,
                      message=result.stderr.strip() or None)
    if out.exit_code == 4:
        out.loop = loop_of(case)
    elif out.exit_code != 0:
        raise RuntimeError(f"{case.id}: `{case.command}` exited {out.exit_code}: {out.message}")
    return out


def render_from_golden(case: Case) -> bytes:
    """The case's overlay drawn from its *golden* path (or loop), not from a new search.

    As ``anisonav plan`` draws it (``app.overlay_png`` of an ``Outcome``, the same field,
    name and size), but with the path read back from the golden GeoJSON (lon/lat projected to
    the raster's CRS) or the loop from the golden ``.loop.json``: a check of the renderer alone,
    which must give the golden pixels whatever the versions of numpy, numba, matplotlib or
    Pillow, even where they move a tie-broken path.
    """
    from types import SimpleNamespace

    import anisonav
    from anisonav import app
    from anisonav.io.coords import lonlat_to_map
    from anisonav.io.raster import read_labels
    from anisonav.query import Query
    from anisonav.search.results import NegativeLoop
    from anisonav.terrain.load import field_of_raster

    raster = read_labels(str(ROOT / case.raster))
    legend = anisonav.load_legend(str(ROOT / case.legend))
    field = field_of_raster(raster, legend)
    start = SimpleNamespace(cell=(case.start[1], case.start[0]))
    goal = SimpleNamespace(cell=(case.goal[1], case.goal[0]))
    outcome = dict(query=Query(str(ROOT / case.raster), str(ROOT / case.legend)), legend=legend,
                   raster=raster, field=field, start=start, goals=[goal])
    if case.golden(".loop.json").is_file():
        loop = json.loads(case.golden(".loop.json").read_text(encoding="utf-8"))["loop"]
        cells = np.array([(r, c) for c, r in loop["cells"]], dtype=np.int64)
        xy = field.cell_xy(cells[:, 0], cells[:, 1])
        return app.overlay_png(app.Outcome(**outcome, loop=NegativeLoop(
            cells=cells, xy=xy, units=list(loop["units"]), cost=float(loop["cost"]))))
    doc = json.loads(case.golden(".geojson").read_text(encoding="utf-8"))
    paths = []
    for feature in doc["features"]:
        lonlat = np.asarray(feature["geometry"]["coordinates"], dtype=float)
        if raster.crs is not None:
            xy = np.stack(lonlat_to_map(raster.crs, lonlat[:, 0], lonlat[:, 1]), axis=1)
        else:
            xy = lonlat
        switchbacks = tuple(
            SimpleNamespace(first_vertex=sb["vertices"][0], last_vertex=sb["vertices"][1])
            for sb in feature["properties"].get("switchbacks", ()))
        paths.append(SimpleNamespace(xy=xy, cells=np.zeros((0, 2)), switchbacks=switchbacks,
                                     cost=feature["properties"]["cost"]))
    return app.overlay_png(app.Outcome(**outcome, result=SimpleNamespace(paths=paths)))


def loop_of(case: Case) -> dict:
    """The negative loop the API reports for the case (the CLI's search, at full precision)."""
    import anisonav
    from anisonav.io.raster import read_labels

    raster = read_labels(str(ROOT / case.raster))
    legend = anisonav.load_legend(str(ROOT / case.legend))
    field = anisonav.compile_field(raster.labels, legend, transform=raster.transform,
                                   crs=raster.crs, nodata=raster.nodata, source=raster.path)
    try:
        anisonav.Planner(field).plan((case.start[1], case.start[0]), [(case.goal[1], case.goal[0])])
    except anisonav.NegativeLoopError as err:
        return {"cost": float(err.cost), "units": list(err.units),
                "cells": [[int(c), int(r)] for r, c in err.cells]}
    raise RuntimeError(f"{case.id}: the CLI exited 4 but the API found no negative loop")


def loop_document(case: Case, out: Outcome) -> str:
    doc = {"command": case.command, "exit_code": out.exit_code, "message": out.message,
           "loop": out.loop}
    return dump_json(doc)


def dump_json(value, indent: str = "") -> str:
    """JSON with one key per line, lists of scalars (and of pairs) kept on one line."""
    inner = indent + " "
    if isinstance(value, dict) and value:
        items = [f"{inner}{json.dumps(k, ensure_ascii=False)}: {dump_json(v, inner).lstrip()}"
                 for k, v in value.items()]
        return indent + "{\n" + ",\n".join(items) + "\n" + indent + "}" + ("\n" if not indent else "")
    if isinstance(value, list) and any(isinstance(v, dict) for v in value):
        return indent + "[\n" + ",\n".join(dump_json(v, inner).rstrip("\n") for v in value) \
            + "\n" + indent + "]"
    return indent + json.dumps(value, ensure_ascii=False, separators=(", ", ": "))


# -- comparing ---------------------------------------------------------------------------------

def decode_png(data: bytes) -> np.ndarray:
    import imageio.v3 as iio

    return np.asarray(iio.imread(data, extension=".png"))


def compare_png(old: bytes, new: bytes) -> list:
    """Differences between two PNGs: [] if identical; pixels first, then bytes."""
    problems = []
    a, b = decode_png(old), decode_png(new)
    if a.shape != b.shape:
        problems.append(f"image size {a.shape} → {b.shape}")
    else:
        diff = np.any(a != b, axis=-1) if a.ndim == 3 else a != b
        if diff.any():
            rows, cols = np.nonzero(diff)
            problems.append(f"{int(diff.sum())} pixels differ (of {diff.size}), in x "
                            f"{cols.min()}–{cols.max()}, y {rows.min()}–{rows.max()}")
    if old != new:
        what = "bytes differ" if problems else \
            "bytes differ although the pixels are identical (the PNG encoding changed: zlib)"
        problems.append(f"{what}: {len(old)} → {len(new)} bytes")
    return problems


def compare_json(old, new, path="$", rel=REL_TOL) -> list:
    """Differences between two JSON values; floats to ``rel`` relative, the rest exactly
    (:func:`anisonav.testing.geojson_differences`)."""
    return geojson_differences(old, new, rel=rel, path=path)


def compare_case(case: Case, out: Outcome) -> dict:
    """{"png": [...], "geojson": [...], "loop": [...], "exit": [...]}: what differs from the golden."""
    report = {"exit": [], "png": [], "geojson": [], "loop": []}
    loop_file, geojson_file, png_file = (case.golden(s) for s in (".loop.json", ".geojson", ".png"))
    expected_exit = 4 if loop_file.is_file() else 0
    if out.exit_code != expected_exit:
        report["exit"].append(f"exit code {expected_exit} → {out.exit_code} ({out.message})")
    if not png_file.is_file():
        report["png"].append(f"no golden {png_file.relative_to(ROOT)}")
    elif out.png is None:
        report["png"].append("the command wrote no PNG")
    else:
        report["png"] = compare_png(png_file.read_bytes(), out.png)
    if expected_exit == 0:
        if not geojson_file.is_file():
            report["geojson"].append(f"no golden {geojson_file.relative_to(ROOT)}")
        elif out.geojson is None:
            report["geojson"].append("the command wrote no GeoJSON")
        else:
            report["geojson"] = compare_json(json.loads(geojson_file.read_text(encoding="utf-8")),
                                             json.loads(out.geojson))
    else:
        old = json.loads(loop_file.read_text(encoding="utf-8"))
        if out.message != old["message"]:
            report["loop"].append(f"message {old['message']!r} → {out.message!r}")
        report["loop"] += compare_json(old["loop"], out.loop, "loop")
    return report


def diff_image(old: bytes, new: bytes) -> np.ndarray:
    """old | new | differing pixels in magenta over a faded old image."""
    a, b = decode_png(old)[..., :3], decode_png(new)[..., :3]
    if a.shape == b.shape:
        faded = (255 - (255 - a.astype(np.int32)) // 4).astype(np.uint8)
        faded[np.any(a != b, axis=-1)] = (255, 0, 255)
        return side_by_side([a, b, faded])
    return side_by_side([a, b])


# -- composites (the gallery) ------------------------------------------------------------------

def side_by_side(images) -> np.ndarray:
    """The gallery's panels in a row, ``GAP`` pixels apart (:func:`anisonav.testing.side_by_side`)."""
    return _side_by_side(images, GAP)


def zoom(image: np.ndarray, box, factor: int) -> np.ndarray:
    """Crop ``box`` = (x0, y0, x1, y1) pixels (clipped to the image) and enlarge by ``factor``."""
    x0, y0, x1, y1 = box
    h, w = image.shape[:2]
    x0, x1 = max(0, x0), min(w, x1)
    y0, y1 = max(0, y0), min(h, y1)
    crop = image[y0:y1, x0:x1, :3]
    return np.repeat(np.repeat(crop, factor, axis=0), factor, axis=1)


def map_part(image, shape):
    """The map of an overlay (below its title strip) and its pixels per cell (north-up samples,
    enlarged by a whole factor)."""
    from anisonav.render.overlay import title_strip_height

    top = title_strip_height()
    scale = (image.shape[0] - top) // shape[0]
    return image[top:top + scale * shape[0], :scale * shape[1]], scale


def _cell_box(image, shape, cols, rows, margin):
    """Pixel box of the cells cols × rows (inclusive ranges) of a raster of ``shape``, + margin,
    in the map part of the overlay."""
    scale = image.shape[0] // shape[0]
    return ((min(cols) - margin) * scale, (min(rows) - margin) * scale,
            (max(cols) + 1 + margin) * scale, (max(rows) + 1 + margin) * scale), scale


def _raster_shape(name):
    from anisonav.io.raster import read_labels

    return read_labels(str(SAMPLES / name / f"{name}.tif")).shape


def gallery(golden=GOLDEN) -> dict:
    """{file name: RGB array} of the README gallery, built from the golden PNGs only."""
    def png(map_name, query):
        return decode_png((golden / map_name / f"{query}.png").read_bytes())[..., :3]

    def geo(map_name, query):
        doc = json.loads((golden / map_name / f"{query}.geojson").read_text(encoding="utf-8"))
        return doc["features"][0]["properties"]

    images = {
        # Figs. 3(b) and 4(b): the descent without and with a gain in the meadows.
        "hillside-b.png": side_by_side([png("hillside", "b"), png("hillside-gain", "b")]),
        # Fig. 2: both simulations.
        "countryside.png": side_by_side([png("countryside", "S1-G1"), png("countryside", "S2-G2")]),
        # Figs. 5(b) and 6(b), well posed.
        "zigzag-hairpins-b.png": side_by_side([png("zigzag-hairpins", "b"),
                                               png("zigzag-gain-hairpins", "b")]),
        # Real terrain (issue 7): down the fault line, then down off the plateau into the valley.
        "jacksboro.png": side_by_side([png("jacksboro", "along-the-fault"),
                                       png("jacksboro", "plateau-valley")]),
    }
    # Figs. 3(e), 3(f), 4(f): a 2× zoom on the box around both short paths.
    cells = [geo("hillside", q)[k] for q in ("e", "f") for k in ("start_cell", "goal_cell")]
    panels = []
    for map_name, query in (("hillside", "e"), ("hillside", "f"), ("hillside-gain", "f")):
        image, _ = map_part(png(map_name, query), _raster_shape(map_name))
        box, _ = _cell_box(image, _raster_shape(map_name), [c for c, _ in cells],
                           [r for _, r in cells], margin=4)
        panels.append(zoom(image, box, 2))
    images["hillside-ef.png"] = side_by_side(panels)
    # Real terrain under r.walk: down Pine Mountain's face (a switchback), and back up (none),
    # a 2× zoom on the box around both.
    walk = [geo("jacksboro-walk", "pine-mountain-descent")[k] for k in ("start_cell", "goal_cell")]
    panels = []
    for query in ("pine-mountain-descent", "pine-mountain-climb"):
        image, _ = map_part(png("jacksboro-walk", query), _raster_shape("jacksboro-walk"))
        box, _ = _cell_box(image, _raster_shape("jacksboro-walk"), [c for c, _ in walk],
                           [r for _, r in walk], margin=6)
        panels.append(zoom(image, box, 2))
    images["jacksboro-walk.png"] = side_by_side(panels)
    # Fig. 5 as built: the loop overlay, and a zoom on the loop to the same height.
    full = png("zigzag", "a")
    loop = json.loads((golden / "zigzag" / "a.loop.json").read_text(encoding="utf-8"))["loop"]
    cols = [c for c, _ in loop["cells"]]
    rows = [r for _, r in loop["cells"]]
    shape = _raster_shape("zigzag")
    image, scale = map_part(full, shape)  # the map, ``scale`` pixels per cell
    factor = 8                            # the zoom enlarges 8×, to the map's height:
    side = image.shape[0] // factor       # it shows rows/8 cells
    cx = (min(cols) + max(cols) + 1) * scale // 2
    cy = (min(rows) + max(rows) + 1) * scale // 2
    x0 = min(max(0, cx - side // 2), image.shape[1] - side)
    y0 = min(max(0, cy - side // 2), image.shape[0] - side)
    images["zigzag-loop.png"] = side_by_side(
        [full, zoom(image, (x0, y0, x0 + side, y0 + side), factor)])
    return images


def encode_png(rgb: np.ndarray) -> bytes:
    """PNG bytes of an RGB array, with anisonav's own writer (fixed settings, no chunks but
    IHDR, IDAT, IEND): the same bytes for the same zlib."""
    from anisonav.render.png import encode_png as encode

    return encode(np.ascontiguousarray(rgb, dtype=np.uint8))


# -- the manifest --------------------------------------------------------------------------------

def environment() -> dict:
    """Versions of what computes, encodes and projects.

    The overlay's pixels depend on anisonav alone (it draws them itself, with its own font),
    its bytes on zlib too; the GeoJSON's last digits may follow numpy, rasterio and PROJ.
    """
    import zlib

    import rasterio

    import anisonav

    return {
        "python": ".".join(map(str, sys.version_info[:3])),
        "anisonav": anisonav.__version__,
        "numpy": np.__version__,
        "zlib": zlib.ZLIB_RUNTIME_VERSION,
        "rasterio": rasterio.__version__,
        "gdal": getattr(rasterio, "__gdal_version__", "?"),
        "proj": getattr(rasterio, "__proj_version__", "?"),
    }


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def manifest_entry(case: Case) -> dict:
    files = {}
    for suffix in (".png", ".geojson", ".loop.json"):
        path = case.golden(suffix)
        if path.is_file():
            files[path.name] = sha256(path)
    return {"map": case.map, "query": case.query, "start": list(case.start),
            "goal": list(case.goal), "command": case.command,
            "exit_code": 4 if case.golden(".loop.json").is_file() else 0, "files": files}


# -- main ----------------------------------------------------------------------------------------

def _write(path: Path, data: bytes) -> bool:
    """Write if the content changed; True when it did."""
    if path.is_file() and path.read_bytes() == data:
        return False
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    tmp.replace(path)
    return True


def regenerate(maps=None, log=print) -> list:
    """Write the goldens of ``maps`` (all if None), the manifest and the gallery; changed files."""
    cases = sample_cases(maps)
    changed = []
    for case in cases:
        out = run_case(case)
        files = {".png": out.png}
        if out.exit_code == 0:
            files[".geojson"] = out.geojson.encode("utf-8")
            stale = [".loop.json"]
        else:
            files[".loop.json"] = loop_document(case, out).encode("utf-8")
            stale = [".geojson"]
        for suffix, data in files.items():
            if _write(case.golden(suffix), data):
                changed.append(case.golden(suffix))
        for suffix in stale:
            if case.golden(suffix).is_file():
                case.golden(suffix).unlink()
                changed.append(case.golden(suffix))
        log(f"{case.id:32s} exit {out.exit_code}  {case.command}")
    # Goldens of queries (or maps) that no longer exist.
    keep = {case.golden(s) for case in sample_cases() for s in (".png", ".geojson", ".loop.json")}
    regenerated = {case.map for case in cases}
    for path in sorted(GOLDEN.glob("*/*")):
        if path.parent.name in regenerated or maps is None:
            if path.suffix in (".png", ".geojson", ".json") and path not in keep:
                path.unlink()
                changed.append(path)
                log(f"removed stale {path.relative_to(ROOT)}")
    everything = sample_cases()
    manifest = {
        "about": "Golden outputs of `anisonav plan` on every sample query; regenerate with "
                 "`make golden` (tests/golden/README.md).",
        "environment": environment(),
        "cases": [manifest_entry(case) for case in everything if case.golden(".png").is_file()],
    }
    if _write(MANIFEST, dump_json(manifest).encode("utf-8")):
        changed.append(MANIFEST)
    for name, rgb in gallery().items():
        if _write(GALLERY / name, encode_png(rgb)):
            changed.append(GALLERY / name)
    return changed


def check(maps=None, diff_dir=None, log=print) -> int:
    """Compare fresh outputs with the goldens; the number of cases (and gallery images) that differ."""
    failures = 0
    covered = {c.id for c in manifest_cases()}
    for case in sample_cases(maps):
        if case.id not in covered:
            log(f"{case.id:32s} NO GOLDEN (run make golden)")
            failures += 1
            continue
        out = run_case(case)
        report = compare_case(case, out)
        problems = [f"{k}: {p}" for k, ps in report.items() for p in ps]
        log(f"{case.id:32s} " + ("ok" if not problems else "DIFFERS\n    " + "\n    ".join(problems[:8])))
        if problems:
            failures += 1
            if diff_dir is not None and report["png"] and out.png and case.golden(".png").is_file():
                target = Path(diff_dir) / case.map / f"{case.query}.diff.png"
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(encode_png(diff_image(case.golden(".png").read_bytes(), out.png)))
                log(f"    old | new | diff: {target}")
    if maps is None:
        for name, rgb in gallery().items():
            path = GALLERY / name
            same = path.is_file() and np.array_equal(decode_png(path.read_bytes()), rgb)
            log(f"{'docs/gallery/' + name:32s} " + ("ok" if same else "DIFFERS from the goldens"))
            failures += not same
    return failures


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("maps", nargs="*", help="sample maps to process (default: all)")
    parser.add_argument("--check", action="store_true",
                        help="compare with the goldens, write nothing; exit 1 if anything differs")
    parser.add_argument("--diff", metavar="DIR",
                        help="with --check: write old | new | diff images of changed overlays")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.maps) - set(sample_maps()))
    if unknown:
        parser.error(f"not a complete sample map: {', '.join(unknown)} (have {', '.join(sample_maps())})")
    maps = args.maps or None
    if args.check:
        failures = check(maps, args.diff)
        print(f"{failures} difference(s)" if failures else "all goldens up to date")
        return 1 if failures else 0
    changed = regenerate(maps)
    for path in changed:
        print(f"changed {path.relative_to(ROOT)}")
    print(f"{len(changed)} file(s) changed; review with `git diff --stat tests/golden docs/gallery`")
    return 0


if __name__ == "__main__":
    sys.exit(main())
