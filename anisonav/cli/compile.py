"""``anisonav compile``: the per-cell tensor field of a label raster as a GeoTIFF."""
from __future__ import annotations

import math

import click

from . import options as opt


@click.command("compile", short_help="The per-cell tensor field as a GeoTIFF.")
@opt.raster_arg
@opt.optional_legend_opt
@opt.terrain_options("cost_surface", "friction_per_cell")
@click.option("--output", "-o", required=True, metavar="FIELD.tif", callback=opt._exists_dir_of,
              help="The GeoTIFF to write (atomically); '-' writes it to standard output.")
@click.option("--labels", "labels_output", metavar="LABELS.tif", callback=opt._exists_dir_of,
              help="Also write the label raster the field was compiled from (uint16, one unit "
                   "value per cell, 65535 nodata): with a legend that classifies, the units "
                   "its rules derived from the DEM or land cover.")
@opt.dem_opt
@opt.aux_raster_opt
def compile_cmd(raster, legend_path, cost_surface, friction_per_cell, output, labels_output, dem,
                aux_rasters):
    """Compile RASTER against the legend into a GeoTIFF of the per-cell tensor field.

    \b
    Bands (float64, same grid and CRS as RASTER, NaN = nodata):
      1 g11, 2 g12, 3 g22  the unit's matrix A in the (east, north) ground frame
      4 anisotropy         0 isotropic, 1 weak, 2 strong, 255 impassable or nodata
    With a terrain legend (per-cell orientations or eigenvalues, mixed units):
      g11, g12, g22 the weak part, s11, s12, s22 the strong part, anisotropy (3: mixed)
    With --cost-surface (RASTER holds costs per metre c, no legend): the field the search
    uses, W = c²·I: g11 = g22 = c², g12 = 0, s11, s12, s22 NaN, anisotropy 0.
    """
    from .. import app
    from ..io.raster import write_geotiff
    from ..query import Query, TerrainInputs

    opt.check_legend_or_surface(legend_path, cost_surface)
    query = Query(raster, legend_path,
                  terrain=TerrainInputs(dem, aux_rasters, cost_surface=cost_surface,
                                        friction_per_cell=friction_per_cell))
    labels, names, bands = app.tensor_field(query, opt.notify,
                                            output=None if output == "-" else output,
                                            labels_output=labels_output)
    if labels_output:  # checked before anything is written
        import numpy as np

        from ..terrain.classify import NODATA_LABEL

        values = np.asarray(labels.labels)
        if labels.nodata is not None and labels.nodata != NODATA_LABEL:
            values = np.where(values == labels.nodata, NODATA_LABEL, values)
        if values.size and (values.min() < 0 or values.max() > NODATA_LABEL):
            raise click.UsageError("--labels: label values outside 0..65535 cannot be written "
                                   "as uint16")
    opt.progress(f"writing {output}")
    if output == "-":  # a GeoTIFF on stdout (`-o - > field.tif`, `| aws s3 cp - s3://…`)
        from ..io.atomic import stdout_output

        with stdout_output(".tif") as tmp:
            write_geotiff(tmp, bands, names, like=labels, dtype="float64", nodata=math.nan,
                          atomic=False)
    else:
        write_geotiff(output, bands, names, like=labels, dtype="float64", nodata=math.nan)
    opt.info(f"wrote {output}: {labels.width}×{labels.height}, bands {', '.join(names)}")
    if labels_output:
        opt.progress(f"writing {labels_output}")
        write_geotiff(labels_output, [values.astype(np.uint16)], ["unit"], like=labels,
                      dtype="uint16", nodata=NODATA_LABEL)
        opt.info(f"wrote {labels_output}: the label raster, {labels.width}×{labels.height}")
