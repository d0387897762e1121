"""Bad input found by a hostile audit (issue 12): out-of-range legend numbers, lossy and damaged
label rasters, NaN nodata, the C YAML parser's line numbers."""
from __future__ import annotations

import warnings

import numpy as np
import pytest
import rasterio
import yaml
from click.testing import CliRunner
from rasterio.transform import from_origin

from anisonav.cli.main import cli
from anisonav.errors import InputError, LegendError
from anisonav.io.raster import read_labels
from anisonav.model.legend import parse_legend

BASE = """\
units:
  - value: 1
    name: road
    anisotropy: strong
    eigenvalues: [5, -3]
    azimuth: 45
  - value: 2
    name: field
    anisotropy: weak
    eigenvalues: [4, 9]
    azimuth: 10
"""


def write_raster(path, labels, dtype=None, crs="EPSG:32632", **extra):
    labels = np.asarray(labels)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with rasterio.open(path, "w", driver="GTiff", height=labels.shape[0],
                           width=labels.shape[1], count=1, dtype=dtype or labels.dtype, crs=crs,
                           transform=from_origin(500000, 5000000, 10, 10), **extra) as dst:
            dst.write(labels.astype(dtype or labels.dtype), 1)
    return str(path)


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def problems(text):
    with pytest.raises(LegendError) as info:
        parse_legend(text, "l.yaml")
    return info.value.problems


# -- out-of-range numbers -----------------------------------------------------------------------

@pytest.mark.parametrize("old, new, line, fragment", [
    ("value: 1\n", "value: 99999999999999999999999\n", 2, "must fit in a 64-bit integer"),
    ("value: 1\n", "value: -9223372036854775809\n", 2, "must fit in a 64-bit integer"),
    ("eigenvalues: [5, -3]", "eigenvalues: [5.0e+13, -3]", 5, "eigenvalues out of range: 5e+13"),
    ("eigenvalues: [4, 9]", "costs: [1.0e+200, 3]", 10, "costs out of range"),
    ("eigenvalues: [4, 9]", "eigenvalues: [.inf, 9]", 10, "must be a finite number"),
    ("eigenvalues: [4, 9]", "eigenvalues: [.nan, 9]", 10, "must be a finite number"),
])
def test_out_of_range_numbers_are_legend_errors_at_their_line(old, new, line, fragment):
    found = problems(BASE.replace(old, new, 1))
    assert len(found) == 1 and found[0].startswith(f"l.yaml:{line}: "), found
    assert fragment in found[0], found


def test_bounds_themselves_are_accepted():
    legend = parse_legend(BASE.replace("value: 1\n", "value: 9223372036854775807\n")
                          .replace("eigenvalues: [4, 9]", "eigenvalues: [1.0e+12, 9]"))
    assert legend.units[0].value == 2**63 - 1 and legend.units[1].eigenvalues[0] == 1e12


def test_gain_out_of_range():
    text = "terrain:\n  dem: d.tif\n  gain_per_metre_of_descent: 1.0e+7\n" + BASE
    found = problems(text)
    assert len(found) == 1 and found[0].startswith("l.yaml:3: ") and "out of range" in found[0]


@pytest.mark.parametrize("command", ["plan", "check"])
def test_plan_and_check_agree_on_an_out_of_range_value(tmp_path, command):
    legend = tmp_path / "l.yaml"
    legend.write_text(BASE.replace("value: 2\n", "value: 99999999999999999999999\n"))
    raster = write_raster(tmp_path / "m.tif", np.ones((5, 5), np.uint8))
    extra = ["--pixel", "--start", "1,1", "--goal", "3,3"] if command == "plan" else []
    r = run(command, raster, "-l", legend, *extra)
    assert r.exit_code == 2, r.output
    assert "l.yaml:7: field: value 99999999999999999999999 is out of range" in r.stderr
    assert "Traceback" not in r.stderr and "OverflowError" not in r.stderr


# -- lossy and damaged rasters ------------------------------------------------------------------

def labels():
    a = np.ones((64, 64), np.uint8)
    a[:, 32:] = 2
    return a


@pytest.mark.parametrize("compress, name", [("jpeg", "JPEG")])
def test_lossy_compressed_geotiff_refused_with_a_hint(tmp_path, compress, name):
    path = write_raster(tmp_path / "m.tif", labels(), compress=compress)
    with pytest.raises(InputError) as info:
        read_labels(path)
    text = str(info.value)
    assert text.startswith(f"{path}: its cells are {name}-compressed, a lossy compression")
    assert "COMPRESS=DEFLATE" in text and "\n" not in text


class FakeSource:
    """What ``lossy_compression`` reads of a dataset: its driver and IMAGE_STRUCTURE tags
    (GDAL writes WebP for 3- or 4-band images only, so a label raster can't be made here)."""

    def __init__(self, driver, **tags):
        self.driver, self._tags = driver, tags

    def tags(self, ns=None):
        return self._tags if ns == "IMAGE_STRUCTURE" else {}


@pytest.mark.parametrize("driver, tags, expected", [
    ("GTiff", {"COMPRESSION": "WEBP", "COMPRESSION_REVERSIBILITY": "LOSSY"}, "WebP"),
    ("GTiff", {"COMPRESSION": "WEBP", "COMPRESSION_REVERSIBILITY": "LOSSLESS"}, None),
    ("GTiff", {"COMPRESSION": "LERC", "MAX_Z_ERROR": "0.5"}, "LERC"),
    ("GTiff", {"COMPRESSION": "LERC", "MAX_Z_ERROR": "0"}, None),
    ("JP2OpenJPEG", {"COMPRESSION_REVERSIBILITY": "LOSSLESS (possibly)"}, None),
    ("JP2OpenJPEG", {}, "JPEG 2000"),
    ("GTiff", {"COMPRESSION": "DEFLATE"}, None),
    ("PNG", {}, None),
])
def test_lossy_codecs_told_apart(driver, tags, expected):
    from anisonav.io.raster import lossy_compression

    assert lossy_compression(FakeSource(driver, **tags)) == expected


def test_jpeg_image_refused(tmp_path):
    import imageio.v3 as iio

    iio.imwrite(tmp_path / "m.jpg", labels() * 100)
    with pytest.raises(InputError, match="JPEG-compressed, a lossy compression"):
        read_labels(tmp_path / "m.jpg")


@pytest.mark.parametrize("compress", ["deflate", "lzw", "packbits", None])
def test_lossless_compression_accepted(tmp_path, compress):
    extra = {"compress": compress} if compress else {}
    raster = read_labels(write_raster(tmp_path / "m.tif", labels(), **extra))
    assert np.array_equal(raster.labels, labels())


def test_damaged_tiff_says_what_is_wrong(tmp_path):
    path = write_raster(tmp_path / "m.tif", np.arange(64 * 64).reshape(64, 64) % 7,
                        dtype="uint8", compress="lzw")
    data = bytearray(open(path, "rb").read())
    middle = len(data) // 2
    data[middle:middle + 200] = b"\xff" * 200  # garbage in the compressed strips
    open(path, "wb").write(bytes(data))
    with pytest.raises(InputError) as info:
        read_labels(path)
    text = str(info.value)
    assert "previous exception" not in text.lower()
    assert text.startswith(f"{path}: damaged or truncated: its cells cannot be decoded ("), text


def test_truncated_header_names_the_reason(tmp_path):
    path = tmp_path / "m.tif"
    path.write_bytes(b"II*\x00" + b"\x00" * 40)
    with pytest.raises(InputError) as info:
        read_labels(path)
    assert str(info.value).startswith(f"{path}: not a raster GDAL can read (")
    assert "previous exception" not in str(info.value).lower()


# -- NaN nodata ---------------------------------------------------------------------------------

def test_nan_cells_are_reported_as_nan(tmp_path):
    a = np.ones((6, 6), np.float32)
    a[1:3, 1:3] = np.nan
    path = write_raster(tmp_path / "m.tif", a)
    raster = read_labels(path)
    assert raster.nodata_description == "NaN" and raster.nodata_mask.sum() == 4
    legend = tmp_path / "l.yaml"
    legend.write_text(BASE)
    r = run("check", path, "-l", legend)
    assert "  nodata (NaN): 4 cells → impassable" in r.stdout, r.stdout
    b = np.ones((6, 6), np.float32)
    b[0, 0] = -9999
    b[5, 5] = np.nan
    both = read_labels(write_raster(tmp_path / "b.tif", b, nodata=-9999))
    assert both.nodata_description == "-9999 and NaN" and both.nodata_mask.sum() == 2


# -- the C YAML parser --------------------------------------------------------------------------

@pytest.mark.skipif(not getattr(yaml, "__with_libyaml__", False), reason="PyYAML without libyaml")
def test_c_parser_is_used_and_keeps_line_numbers(monkeypatch):
    from anisonav.model.legend import yamlnodes

    used = []
    real = yaml.compose
    monkeypatch.setattr(yaml, "compose", lambda text, Loader: used.append(Loader) or
                        real(text, Loader=Loader))
    with pytest.raises(LegendError) as info:
        parse_legend("\n\n" + BASE.replace("azimuth: 10", "azimuth: 10\n    colour: nope"), "l.yaml")
    assert used == [yamlnodes._FAST_LOADER] and yamlnodes._FAST_LOADER is yaml.CSafeLoader
    assert info.value.problems[0].startswith("l.yaml:14: field: colour")


def test_syntax_errors_keep_the_pure_python_parsers_message():
    with pytest.raises(LegendError) as info:
        parse_legend("units:\n\t- value: 1\n", "l.yaml")
    assert info.value.problems == [
        "l.yaml:2: legend: invalid YAML: found character '\\t' that cannot start any token; "
        "indent with spaces, not tabs"]
