"""``plan --overlay-tif``: the overlay as an RGBA GeoTIFF on the label raster's grid and CRS.

Checked with rasterio, and with GDAL's own ``gdalinfo`` where it is installed (skipped
cleanly otherwise): CRS, transform against the label raster's, colour interpretation.
"""
from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest
import rasterio
from affine import Affine
from click.testing import CliRunner
from test_cli import LEGEND, map_labels, write_raster

from anisonav.cli.main import cli

GDALINFO = shutil.which("gdalinfo")


@pytest.fixture()
def rotated(tmp_path):
    legend = tmp_path / "legend.yaml"
    legend.write_text(LEGEND)
    t = Affine.translation(500000.0, 5000000.0) * Affine.rotation(20.0) * Affine.scale(10.0, -10.0)
    raster = write_raster(tmp_path / "map.tif", map_labels(), nodata=255, transform=t)
    return {"dir": tmp_path, "legend": str(legend), "raster": raster, "transform": t}


def plan(files, *extra):
    args = ["plan", files["raster"], "--legend", files["legend"], "--pixel", "--start", "2,2",
            "--goal", "48,38", "-o", files["dir"] / "p.geojson", *extra]
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


@pytest.mark.parametrize("size, k", [(1600, 32), (64, 1), (120, 2)])
def test_overlay_tif_on_the_label_rasters_grid(rotated, size, k):
    out = rotated["dir"] / "overlay.tif"
    r = plan(rotated, "--overlay-tif", out, "--png-size", size)
    assert r.exit_code == 0, r.stderr
    with rasterio.open(rotated["raster"]) as src, rasterio.open(out) as dst:
        assert dst.crs == src.crs
        assert (dst.width, dst.height) == (src.width * k, src.height * k)
        # the same footprint: k × k overlay pixels per cell, the raster's rotation kept
        assert dst.transform.almost_equals(src.transform * Affine.scale(1 / k), precision=1e-9)
        for col, row in ((0, 0), (src.width, 0), (0, src.height), (src.width, src.height)):
            assert np.allclose(dst.transform * (col * k, row * k), src.transform * (col, row))
        assert dst.count == 4 and dst.dtypes == ("uint8",) * 4
        assert [c.name for c in dst.colorinterp] == ["red", "green", "blue", "alpha"]
        rgba = dst.read()
        labels = src.read(1)
    # nodata cells are transparent, every other cell opaque (sampled at cell centres)
    alpha = rgba[3, k // 2::k, k // 2::k]
    assert np.array_equal(alpha == 0, labels == 255)
    # the road's colour (#7f7f7f) at a road cell far from the path
    assert rgba[:3, 38 * k + k // 2, 2 * k + k // 2].tolist() == [127, 127, 127]


def test_overlay_tif_is_deterministic_and_written_with_the_png(rotated):
    a, b = rotated["dir"] / "a.tif", rotated["dir"] / "b.tif"
    assert plan(rotated, "--overlay-tif", a, "--png", rotated["dir"] / "o.png").exit_code == 0
    assert plan(rotated, "--overlay-tif", b).exit_code == 0
    assert a.read_bytes() == b.read_bytes()


def test_overlay_tif_of_a_negative_loop(tmp_path):
    from test_cli import ZIGZAG

    legend = tmp_path / "legend.yaml"
    legend.write_text(ZIGZAG)
    labels = np.full((30, 30), 2, np.uint8)
    labels[:, 15:] = 1
    files = {"dir": tmp_path, "legend": str(legend),
             "raster": write_raster(tmp_path / "z.tif", labels)}
    args = ["plan", files["raster"], "--legend", files["legend"], "--pixel", "--start", "2,2",
            "--goal", "28,28", "--edge-cost", "origin", "--overlay-tif", tmp_path / "loop.tif"]
    r = CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)
    assert r.exit_code == 4
    with rasterio.open(tmp_path / "loop.tif") as dst:
        rgba = dst.read()
    magenta = (rgba[0] == 255) & (rgba[1] == 0) & (rgba[2] == 255)
    assert magenta.any()  # the loop is drawn


@pytest.mark.skipif(GDALINFO is None, reason="gdalinfo (GDAL's command line tools) not installed")
def test_gdalinfo_reads_crs_transform_and_colour_interpretation(rotated):
    out = rotated["dir"] / "overlay.tif"
    assert plan(rotated, "--overlay-tif", out, "--png-size", "100").exit_code == 0
    info = json.loads(subprocess.run([GDALINFO, "-json", str(out)], capture_output=True,
                                     check=True, text=True).stdout)
    assert [b["colorInterpretation"] for b in info["bands"]] == ["Red", "Green", "Blue", "Alpha"]
    assert "32632" in json.dumps(info["coordinateSystem"]) or \
        'ID["EPSG",32632]' in info["coordinateSystem"]["wkt"]
    t = rotated["transform"] * Affine.scale(1 / 2)
    assert np.allclose(info["geoTransform"], [t.c, t.a, t.b, t.f, t.d, t.e], rtol=0, atol=1e-6)
    assert info["size"] == [100, 80]
