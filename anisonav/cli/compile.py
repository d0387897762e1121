"""``anisonav compile``: the per-cell tensor field of a label raster as a GeoTIFF."""
from __future__ import annotations

import math

import click
import numpy as np

from . import options as opt
from .plan import compile_raster, load_inputs

BAND_NAMES = ("g11", "g12", "g22", "anisotropy")


def field_bands(field):
    """``[g11, g12, g22, anisotropy]`` per cell: the unit's tensor ``A`` in the (east, north)
    ground frame (NaN where impassable) and its anisotropy code (0 isotropic, 1 weak, 2 strong,
    255 impassable or nodata)."""
    index = np.asarray(field.unit_index)
    matrices = np.asarray(field.matrices, dtype=float)
    passable = np.asarray(field.passable)
    g = np.where(passable[:, None, None], matrices, np.nan)
    g11 = g[:, 0, 0][index]
    g12 = g[:, 0, 1][index]
    g22 = g[:, 1, 1][index]
    code = np.asarray(field.anisotropy, dtype=float)[index]
    return [g11, g12, g22, code]


@click.command("compile", short_help="The per-cell tensor field as a GeoTIFF.")
@opt.raster_arg
@opt.legend_opt
@click.option("--output", "-o", required=True, metavar="FIELD.tif", callback=opt._exists_dir_of,
              help="The GeoTIFF to write (atomically).")
def compile_cmd(raster, legend_path, output):
    """Compile RASTER against the legend into a GeoTIFF of the per-cell tensor field.

    \b
    Bands (float64, same grid and CRS as RASTER, NaN = nodata):
      1 g11, 2 g12, 3 g22  the unit's matrix A in the (east, north) ground frame
      4 anisotropy         0 isotropic, 1 weak, 2 strong, 255 impassable or nodata
    """
    legend, labels = load_inputs(raster, legend_path)
    field = compile_raster(labels, legend)
    from ..io.raster import write_geotiff

    opt.progress(f"writing {output}")
    write_geotiff(output, field_bands(field), list(BAND_NAMES), like=labels, dtype="float64",
                  nodata=math.nan)
    opt.info(f"wrote {output}: {labels.width}×{labels.height}, bands {', '.join(BAND_NAMES)}")
