"""``anisonav compare`` and ``anisonav.testing.assert_overlay_matches``.

The images are built here with numpy and written by imageio (Pillow): an independent encoder,
so the comparison is of decoded pixels, whatever wrote them.
"""
from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pytest
from click.testing import CliRunner

from anisonav.cli.main import cli
from anisonav.testing import assert_overlay_matches


def picture(shape=(40, 60)):
    """A map-like RGB picture: colour blocks and a diagonal line."""
    img = np.full(shape + (3,), 230, dtype=np.uint8)
    img[5:20, 10:40] = (143, 188, 90)
    img[25:35, 30:55] = (48, 112, 192)
    for i in range(min(shape)):
        img[i, i] = (214, 39, 40)
    return img


def write(path, img):
    iio.imwrite(path, img, extension=".png")
    return str(path)


def compare(*args):
    return CliRunner().invoke(cli, ["compare", *map(str, args)], catch_exceptions=False)


def test_identical_images_exit_0(tmp_path):
    golden = write(tmp_path / "g.png", picture())
    new = write(tmp_path / "n.png", picture())
    r = compare(golden, new)
    assert r.exit_code == 0, r.output
    assert r.stdout.strip() == "identical: 60×40 pixels, largest channel difference 0"


def test_rgb_and_rgba_of_the_same_picture_are_equal(tmp_path):
    rgba = np.dstack([picture(), np.full((40, 60), 255, dtype=np.uint8)])
    r = compare(write(tmp_path / "g.png", picture()), write(tmp_path / "n.png", rgba))
    assert r.exit_code == 0, r.output


def test_shifted_by_one_pixel_differs_and_says_where(tmp_path):
    img = picture()
    shifted = np.full_like(img, 230)
    shifted[:, 1:] = img[:, :-1]                     # one pixel to the right
    golden, new = write(tmp_path / "g.png", img), write(tmp_path / "n.png", shifted)
    diff_path = tmp_path / "diff.png"
    r = compare(golden, new, "--diff", diff_path)
    assert r.exit_code == 1
    line = r.stdout.strip()
    assert "\n" not in line
    # the expected count and box, from numpy
    mask = (img.astype(int) != shifted.astype(int)).any(axis=2)
    ys, xs = np.nonzero(mask)
    largest = int(np.abs(img.astype(int) - shifted.astype(int)).max())
    assert line.startswith(f"differ: {mask.sum():,} of 2,400 pixels (60×40) differ by more than 0")
    assert f"largest channel difference {largest} at x=" in line
    assert f"x {xs.min()}–{xs.max()}, y {ys.min()}–{ys.max()}" in line
    # the diff image: golden | new | the golden faded with the differing pixels in magenta
    diff = iio.imread(diff_path)
    assert diff.shape == (40, 3 * 60 + 2 * 12, 3)
    assert np.array_equal(diff[:, :60], img) and np.array_equal(diff[:, 72:132], shifted)
    third = diff[:, 144:204]
    assert np.array_equal((third == (255, 0, 255)).all(axis=2), mask)


@pytest.mark.parametrize("tolerance, code", [(6, 1), (7, 0), (8, 0)])
def test_tolerance_edge(tmp_path, tolerance, code):
    img = picture()
    near = img.copy()
    near[10, 20, 1] += 7                             # one channel of one pixel, by exactly 7
    near[30, 40] -= 3
    r = compare(write(tmp_path / "g.png", img), write(tmp_path / "n.png", near),
                "--tolerance", tolerance)
    assert r.exit_code == code, r.output
    if code == 0:
        assert r.stdout.strip() == (f"equal within tolerance {tolerance}: 60×40 pixels, largest "
                                    "channel difference 7 at x=20 y=10")
    else:
        assert "differ: 1 of 2,400 pixels" in r.stdout and "difference 7 at x=20 y=10" in r.stdout


def test_size_mismatch_is_bad_input_naming_both_sizes(tmp_path):
    golden = write(tmp_path / "g.png", picture((40, 60)))
    new = write(tmp_path / "n.png", picture((41, 60)))
    r = compare(golden, new)
    assert r.exit_code == 2
    assert r.stderr.strip() == (f"Error: the images differ in size: {golden} is 60×40, {new} is "
                                "60×41 pixels (width×height)")


@pytest.mark.parametrize("content", [None, b"", b"not a png at all"])
def test_unreadable_input_is_bad_input(tmp_path, content):
    golden = write(tmp_path / "g.png", picture())
    new = tmp_path / "n.png"
    if content is not None:
        new.write_bytes(content)
    r = compare(golden, new, "--diff", tmp_path / "d.png")
    assert r.exit_code == 2
    assert r.stderr.startswith(f"Error: {new}: ") and r.stderr.count("\n") == 1
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "d.png").exists()


def test_real_overlays_shifted_by_one_pixel(tmp_path):
    """An anisonav overlay against itself moved by one pixel (its own PNG writer)."""
    from anisonav.model.legend import parse_legend
    from anisonav.render import encode_png, overlay_image

    legend = parse_legend("units:\n  - {value: 1, name: meadow, anisotropy: isotropic, eigenvalue: 1}\n"
                          "  - {value: 2, name: road, anisotropy: isotropic, eigenvalue: 1}\n")
    a = np.ones((30, 30), dtype=np.uint8)
    a[10:12] = 2
    img = overlay_image(a, legend, [np.array([[2, 2], [27, 27]])], [(2, 2)], [(27, 27)],
                        max_size=300)
    moved = np.full_like(img, 255)
    moved[1:] = img[:-1]
    (tmp_path / "g.png").write_bytes(encode_png(img))
    (tmp_path / "n.png").write_bytes(encode_png(moved))
    (tmp_path / "same.png").write_bytes(encode_png(img))
    assert compare(tmp_path / "g.png", tmp_path / "same.png").exit_code == 0
    r = compare(tmp_path / "g.png", tmp_path / "n.png")
    assert r.exit_code == 1 and "largest channel difference 255" in r.stdout


# -- the pytest helper ---------------------------------------------------------------------------

def test_assert_overlay_matches_passes_and_fails_with_a_diff(tmp_path):
    golden = write(tmp_path / "g.png", picture())
    assert_overlay_matches(golden, write(tmp_path / "same.png", picture()))
    other = picture()
    other[3, 4] = (0, 0, 0)
    new = write(tmp_path / "n.png", other)
    with pytest.raises(AssertionError) as info:
        assert_overlay_matches(golden, new)
    message = str(info.value)
    assert "differ: 1 of 2,400 pixels" in message and "at x=4 y=3" in message
    assert (tmp_path / "n.png.diff.png").is_file()
    assert_overlay_matches(golden, new, tolerance=230)
    # arrays and PNG bytes are accepted as the new image
    assert_overlay_matches(golden, picture())
    assert_overlay_matches(golden, (tmp_path / "same.png").read_bytes())


def test_assert_overlay_matches_size_and_missing_golden(tmp_path):
    golden = write(tmp_path / "g.png", picture())
    with pytest.raises(AssertionError, match="differ in size"):
        assert_overlay_matches(golden, picture((10, 10)))
    with pytest.raises(AssertionError, match="no golden image"):
        assert_overlay_matches(tmp_path / "missing.png", picture())


def test_assert_overlay_matches_updates_goldens_on_purpose(tmp_path, monkeypatch):
    golden = tmp_path / "g.png"
    new = write(tmp_path / "n.png", picture())
    monkeypatch.setenv("ANISONAV_UPDATE_GOLDEN", "1")
    assert_overlay_matches(golden, new)
    assert golden.read_bytes() == (tmp_path / "n.png").read_bytes()
    monkeypatch.delenv("ANISONAV_UPDATE_GOLDEN")
    assert_overlay_matches(golden, new)
