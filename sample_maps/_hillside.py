"""The synthetic hillsides of the paper's Figs. 3–6 (strong anisotropy), shared by five maps.

A 100 × 100 patch (1 km × 1 km at 10 m) of a hillside whose maximum slope runs from south to
north: every meadow cell is a *strong* unit whose ``along`` direction is uphill, azimuth 0.

* ``hillside`` / ``hillside-gain`` (Figs. 3–4): one straight road, about 3.5 cells wide,
  climbing from the SW corner to the NE corner (azimuth 45), eigenvalues [5, -3].
* ``zigzag`` / ``zigzag-gain`` (Figs. 5–6): a road of four legs, NE–NW–NE–NW (azimuths 45 and
  315), climbing from the bottom edge to the top edge, built as the paper did: the legs simply
  meet at the turns, so the two road orientations touch there.
* ``zigzag-hairpins`` / ``zigzag-gain-hairpins``: the same road with a unit of its own at each
  turn (the hairpin, uphill azimuth 0, eigenvalues [5, 1]) and the legs kept apart by it, which
  removes the perpetual-gain loops of the paper's zig-zag (docs/model.md §1).

Pixel coordinates are ``(col, row)``, row growing southwards (``_common``).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from _common import band, check_queries, grid, segment_distance, write_labels, write_queries, write_text

SIZE = 100

# ---------------------------------------------------------------------------- straight road
ROAD_HALF_WIDTH = 1.5             # cells within 1.5 px of the centre line: ~3.5 cells across
ROAD_LINE = [(2, 97), (97, 2)]    # SW corner area → NE corner area, azimuth 45 exactly

# ---------------------------------------------------------------------------- zig-zag road
# Turn points of the zig-zag, bottom to top; consecutive legs alternate NE (azimuth 45) and
# NW (azimuth 315), each climbing 24 rows.
ZIGZAG = [(36, 98), (60, 74), (36, 50), (60, 26), (36, 2)]
HAIRPIN_RADIUS = 4.5              # road cells within this distance of an inner turn: hairpin

MEADOW, ROAD, ROAD_NE, ROAD_NW, HAIRPIN = 1, 2, 2, 3, 4


def straight_road_labels() -> np.ndarray:
    x, y = grid(SIZE, SIZE)
    labels = np.full((SIZE, SIZE), MEADOW, dtype=np.uint8)
    labels[band(x, y, ROAD_LINE, ROAD_HALF_WIDTH)] = ROAD
    return labels


def zigzag_labels(hairpins: bool) -> np.ndarray:
    """The zig-zag road: legs painted bottom to top; with ``hairpins``, the turns get unit 4."""
    x, y = grid(SIZE, SIZE)
    labels = np.full((SIZE, SIZE), MEADOW, dtype=np.uint8)
    legs = list(zip(ZIGZAG[:-1], ZIGZAG[1:]))
    for i, (p, q) in enumerate(legs):
        leg = segment_distance(x, y, p, q) <= ROAD_HALF_WIDTH
        # Paper layout: a later (higher) leg overwrites the cells it shares with the one below.
        labels[leg] = ROAD_NE if i % 2 == 0 else ROAD_NW
    if hairpins:
        road = labels != MEADOW
        for turn in ZIGZAG[1:-1]:
            labels[road & (np.hypot(x - turn[0], y - turn[1]) <= HAIRPIN_RADIUS)] = HAIRPIN
    return labels


# ---------------------------------------------------------------------------- queries
HILLSIDE_QUERIES = [
    dict(name="a", start=(40, 96), goal=(62, 4),
         note="ascent S to N, start SE of the road, goal NW of it: points to the road and climbs it"),
    dict(name="b", start=(62, 4), goal=(40, 96),
         note="descent, (a) reversed"),
    dict(name="c", start=(8, 64), goal=(92, 36),
         note="ascent W to E, start NW of the road, goal SE of it: points to the road and rides it"),
    dict(name="d", start=(92, 36), goal=(8, 64),
         note="descent, (c) reversed"),
    dict(name="e", start=(26, 46), goal=(36, 34),
         note="short ascent far from the road: the road is not used"),
    dict(name="f", start=(36, 34), goal=(26, 46),
         note="short descent, (e) reversed: symmetrical to (e) in Fig. 3, not in Fig. 4"),
    dict(name="demo", start=(10, 70), goal=(70, 10),
         note="the Makefile demo (--pixel --start 10,70 --goal 70,10): ascent along the road"),
]

ZIGZAG_QUERIES = [
    dict(name="a", start=(50, 95), goal=(50, 4),
         note="ascent bottom to top"),
    dict(name="b", start=(50, 4), goal=(50, 95),
         note="descent top to bottom, (a) reversed"),
]


# ---------------------------------------------------------------------------- legends
def _meadow_entry(eigenvalues) -> str:
    up, down = eigenvalues
    if down < 0:
        gloss = (f"  # {up} uphill, {down} downhill: a slight GAIN going straight downhill (the vehicle\n"
                 "  # recharges its batteries), paper Figs. 4 and 6; A = [[49/2, 51/2], [51/2, 49/2]].\n"
                 "  # Cost per metre: sqrt(50) = 7.07 climbing, -1 straight down, 4.95 across the slope.\n")
    else:
        gloss = (f"  # {up} uphill, {down} downhill, paper Figs. 3 and 5; A = [[53/2, 47/2], [47/2, 53/2]].\n"
                 "  # Cost per metre: sqrt(50) = 7.07 climbing, sqrt(3) = 1.73 descending, 5.15 across.\n")
    return f"""\
  # Rough meadow on a hillside whose maximum slope runs from south to north.  Strong
  # anisotropy: the cost of a move depends on its orientation, not only on its direction.
{gloss}  - value: {MEADOW}
    name: meadow
    colour: "#8fbf5a"
    anisotropy: strong
    eigenvalues: [{up}, {down}]
    azimuth: 0              # `along` = uphill = grid north
"""


def _road_entry(value, name, azimuth, colour, what) -> str:
    return f"""\
  # {what}
  # Strong: eigenvalue 5 along the road uphill, -3 downhill (a gain, "freewheeling"), paper §4.2.
  # Cost per metre: sqrt(5) = 2.24 up the road, -sqrt(3) = -1.73 down it, 1 across it.
  - value: {value}
    name: {name}
    colour: "{colour}"
    anisotropy: strong
    eigenvalues: [5, -3]
    azimuth: {azimuth:<3d}          # `along` = the road's uphill direction, degrees clockwise from north
"""


def _hairpin_entry() -> str:
    return f"""\
  # Hairpin bend at a turn of the zig-zag, where a NE leg meets a NW leg.  Not in the paper:
  # a unit of its own so that the two road orientations never touch (see README.md).  Strong
  # with uphill azimuth 0 like the hillside, and no gain in any direction (eigenvalues > 0):
  # cost per metre sqrt(5) = 2.24 climbing, 1 descending, sqrt(3) = 1.73 across the slope.
  - value: {HAIRPIN}
    name: hairpin
    colour: "#d9a441"
    anisotropy: strong
    eigenvalues: [5, 1]
    azimuth: 0              # uphill, like the meadow
"""


def legend_text(title: str, meadow, zigzag: bool, hairpins: bool) -> str:
    head = f"""\
# {title}
# Legend in the format of docs/legend.md.  Generated by make_map.py; edit the generator.
# Eigenvalues are the paper's D: [along, opposite] for strong units; the cost per metre of a
# move in direction u is sign(c + <b,u>)·sqrt|c + <b,u>| (docs/model.md §1), so a strong unit
# [l1, l2] costs sqrt(l1) per metre along `azimuth` and sign(l2)·sqrt|l2| the opposite way.
units:
"""
    body = _meadow_entry(meadow)
    if not zigzag:
        body += _road_entry(ROAD, "road", 45, "#6e6e6e",
                            "Straight road climbing the hillside from SW to NE (azimuth 45).")
    else:
        body += _road_entry(ROAD_NE, "road-ne", 45, "#6e6e6e",
                            "Legs 1 and 3 of the zig-zag road, climbing towards NE (azimuth 45).")
        body += _road_entry(ROAD_NW, "road-nw", 315, "#3b3b8f",
                            "Legs 2 and 4 of the zig-zag road, climbing towards NW (azimuth 315).")
        if hairpins:
            body += _hairpin_entry()
    tail = "nodata: impassable      # 255, not used inside the map\n"
    return head + body + tail


# ---------------------------------------------------------------------------- one map
def make(mapdir, name: str, title: str, meadow, zigzag: bool = False, hairpins: bool = False):
    """Write ``<mapdir>/<name>.tif``, ``legend.yaml`` and ``queries.yaml``."""
    if zigzag:
        labels = zigzag_labels(hairpins)
        queries = ZIGZAG_QUERIES
        passable = {MEADOW, ROAD_NE, ROAD_NW} | ({HAIRPIN} if hairpins else set())
    else:
        labels = straight_road_labels()
        queries = HILLSIDE_QUERIES
        passable = {MEADOW, ROAD}
    check_queries(labels, queries, passable)
    write_labels(mapdir / f"{name}.tif", labels)
    write_text(mapdir / "legend.yaml", legend_text(title, meadow, zigzag, hairpins))
    write_queries(mapdir / "queries.yaml", title, queries)
    return labels


#: The hillside family of sample maps: title and geometry of each (the folder's name).
VARIANTS = {
    "hillside": ("hillside: a straight road climbing a hillside (paper Fig. 3)",
        dict(meadow=(50, 3), zigzag=False, hairpins=False)),
    "hillside-gain": ("hillside-gain: a straight road climbing a hillside, gain downhill "
                      "(paper Fig. 4)",
        dict(meadow=(50, -1), zigzag=False, hairpins=False)),
    "zigzag": ("zigzag: a zig-zag road climbing a hillside, as in the paper (Fig. 5)",
        dict(meadow=(50, 3), zigzag=True, hairpins=False)),
    "zigzag-gain": ("zigzag-gain: a zig-zag road climbing a hillside, gain downhill, as in the "
                    "paper (Fig. 6)",
        dict(meadow=(50, -1), zigzag=True, hairpins=False)),
    "zigzag-hairpins": ("zigzag-hairpins: the zig-zag of Fig. 5 with hairpin bends, well posed",
        dict(meadow=(50, 3), zigzag=True, hairpins=True)),
    "zigzag-gain-hairpins": ("zigzag-gain-hairpins: the zig-zag of Fig. 6 with hairpin bends, "
                             "well posed",
        dict(meadow=(50, -1), zigzag=True, hairpins=True)),
}


def main(mapdir) -> None:
    """Generate the variant named by its folder, ``sample_maps/<name>/``."""
    name = Path(mapdir).name
    title, geometry = VARIANTS[name]
    make(mapdir, name, title, **geometry)
