#!/usr/bin/env python3
"""Regenerate every bundled sample map, then validate it.

    python sample_maps/make_all.py             # regenerate all maps and validate them
    python sample_maps/make_all.py --verify    # also regenerate twice and compare sha256
    python sample_maps/make_all.py hillside    # only the maps named

Every ``sample_maps/<map>/make_map.py`` is run with this interpreter (it needs numpy, rasterio
and pyyaml).  Validation, for each map:

* ``legend.yaml`` parses, and loads with ``anisonav.model.legend.load_legend`` when anisonav is
  importable (from the repository checkout or an installed package);
* every value in ``<map>.tif`` has a unit in the legend, the raster is on its expected grid
  (the paper's maps: EPSG:32632 with 10 m north-up pixels; ``jacksboro``: the real DEM's 3″
  WGS84 grid, EPSG:4326), and nodata (255) does not occur;
* every query in ``queries.yaml`` lies inside the map on a passable unit.

Exit status 0 when all is well, 1 otherwise (with one line per problem on stderr).
"""
from __future__ import annotations

import argparse
import hashlib
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
#: Maps on a geographic grid (EPSG code); the others are EPSG:32632 with 10 m pixels.
GEOGRAPHIC_MAPS = {"jacksboro": 4326, "jacksboro-walk": 4326}


def maps() -> list[str]:
    return sorted(p.parent.name for p in HERE.glob("*/make_map.py"))


def generate(name: str) -> None:
    subprocess.run([sys.executable, str(HERE / name / "make_map.py")], check=True)


def digests(name: str) -> dict[str, str]:
    folder = HERE / name
    return {
        p.name: hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.iterdir())
        if p.suffix in (".tif", ".yaml")
    }


def _load_legend(path: Path):
    """anisonav's Legend when the package is importable, else None."""
    sys.path.insert(0, str(REPO))
    try:
        from anisonav.model.legend import load_legend
    except ImportError:
        return None
    finally:
        sys.path.pop(0)
    return load_legend(str(path))


def validate(name: str) -> list[str]:
    import numpy as np
    import rasterio
    import yaml

    problems = []
    folder = HERE / name
    legend_path, raster_path = folder / "legend.yaml", folder / f"{name}.tif"
    doc = yaml.safe_load(legend_path.read_text(encoding="utf-8"))
    if "classify" in doc:  # a DEM alone: its units come from the legend's rules
        return _validate_classified(name, folder, legend_path)
    units = {int(u["value"]): u for u in doc["units"]}
    try:
        legend = _load_legend(legend_path)
    except Exception as exc:  # anisonav's LegendError, with file:line messages
        problems.append(f"{legend_path}: anisonav rejects the legend: {exc}")
        legend = None
    if legend is not None and sorted(legend.values) != sorted(units):
        problems.append(f"{legend_path}: anisonav reads values {legend.values}, YAML has {sorted(units)}")

    with rasterio.open(raster_path) as ds:
        labels = ds.read(1)
        epsg = GEOGRAPHIC_MAPS.get(name, 32632)
        if ds.crs is None or ds.crs.to_epsg() != epsg:
            problems.append(f"{raster_path}: CRS is {ds.crs}, not EPSG:{epsg}")
        t = ds.transform
        if name not in GEOGRAPHIC_MAPS and (t.a, t.b, t.d, t.e) != (10.0, 0.0, 0.0, -10.0):
            problems.append(f"{raster_path}: pixels are not 10 m north-up: {t}")
        nodata = ds.nodata
    values = set(int(v) for v in np.unique(labels))
    if nodata is not None and int(nodata) in values:
        problems.append(f"{raster_path}: nodata {int(nodata)} occurs in the map")
    missing = sorted(values - set(units) - ({int(nodata)} if nodata is not None else set()))
    if missing:
        problems.append(f"{raster_path}: values {missing} have no unit in {legend_path.name}")
    unused = sorted(set(units) - values)
    if unused:
        problems.append(f"{raster_path}: legend units {unused} do not occur in the map")
    colours = [u.get("colour") for u in units.values()]
    if len(set(colours)) != len(colours):
        problems.append(f"{legend_path}: two units share a colour")

    queries = yaml.safe_load((folder / "queries.yaml").read_text(encoding="utf-8"))["queries"]
    rows, cols = labels.shape
    for q in queries:
        for key in ("start", "goal"):
            c, r = q[key]
            if not (0 <= c < cols and 0 <= r < rows):
                problems.append(f"{name} query {q['name']}: {key} {c},{r} outside {cols}x{rows}")
            elif units.get(int(labels[r, c]), {}).get("impassable"):
                problems.append(f"{name} query {q['name']}: {key} {c},{r} is impassable")
    return problems


def _validate_classified(name, folder, legend_path) -> list[str]:
    """A map whose legend classifies ``<name>-dem.tif``: the legend loads, the DEM classifies,
    and every unit occurs."""
    import numpy as np

    sys.path.insert(0, str(REPO))
    try:
        from anisonav.model.legend import load_legend
        from anisonav.terrain.classify import NODATA_LABEL, classify_raster
    except ImportError:
        return []
    finally:
        sys.path.pop(0)
    dem = folder / f"{name}-dem.tif"
    try:
        legend = load_legend(str(legend_path))
        raster, _ = classify_raster(legend, str(dem))
    except Exception as exc:  # noqa: BLE001 - reported
        return [f"{dem}: does not classify with {legend_path.name}: {exc}"]
    found = set(int(v) for v in np.unique(raster.labels)) - {NODATA_LABEL}
    unused = sorted(set(legend.values) - found)
    return [f"{dem}: legend units {unused} do not occur in the map"] if unused else []


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("maps", nargs="*", help="maps to regenerate (default: all)")
    parser.add_argument("--verify", action="store_true",
                        help="regenerate twice and check that the bytes are identical")
    args = parser.parse_args(argv)
    names = args.maps or maps()
    unknown = sorted(set(names) - set(maps()))
    if unknown:
        parser.error(f"unknown map(s): {', '.join(unknown)}; known: {', '.join(maps())}")

    problems = []
    for name in names:
        generate(name)
        first = digests(name)
        if args.verify:
            generate(name)
            second = digests(name)
            for fname in sorted(set(first) | set(second)):
                if first.get(fname) != second.get(fname):
                    problems.append(f"{name}/{fname}: two runs gave different bytes")
        found = validate(name)
        problems += found
        tif = f"{name}.tif" if f"{name}.tif" in first else f"{name}-dem.tif"
        print(f"{name:<22} {'ok' if not found else 'PROBLEMS'}  {tif} sha256 {first[tif][:16]}")
    for p in problems:
        print(p, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
