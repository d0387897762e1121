"""``anisonav compare``: two images' pixels, for golden-image checks in CI."""
from __future__ import annotations

import click

from . import options as opt


@click.command("compare", short_help="Compare two images' pixels (golden checks in CI).")
@click.argument("golden", metavar="GOLDEN.png")
@click.argument("new", metavar="NEW.png")
@click.option("--tolerance", "-t", default=0, show_default=True, type=click.IntRange(0, 65535),
              metavar="T", help="Largest channel difference still counted as equal.")
@click.option("--diff", "diff_path", metavar="DIFF.png", callback=opt._exists_dir_of,
              help="Write golden | new | differences (magenta over the faded golden).")
def compare(golden, new, tolerance, diff_path):
    """Compare the decoded pixels of GOLDEN.png and NEW.png.

    Prints one line (how many pixels differ by more than the tolerance, the largest channel
    difference and where); exits 0 when equal within the tolerance, 1 when not, 2 on bad
    input (an unreadable file, images of different sizes).

    \b
    Example:
      anisonav plan map.tif -l legend.yaml --pixel -s 5,90 -g 80,4 --png new.png
      anisonav compare tests/golden/path.png new.png --diff diff.png
    """
    from ..io.atomic import write_bytes_atomic
    from ..render.compare import compare_images, diff_image
    from ..render.png import encode_png

    if diff_path:  # before reading: the diff is never one of the images compared
        from ..io.paths import check_outputs

        check_outputs([("GOLDEN", golden), ("NEW", new)], [("--diff", diff_path)],
                      writable=False)
    result = compare_images(golden, new, tolerance)
    if diff_path:
        write_bytes_atomic(diff_path, encode_png(diff_image(golden, new, result)))
    click.echo(result.describe())
    if not result.equal:
        raise click.exceptions.Exit(1)
