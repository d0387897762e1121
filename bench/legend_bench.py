"""How long `anisonav check` takes on a 10,000-unit legend (issue 12: 138 s, now a few seconds).

Side by side in one run: composing the YAML with libyaml's parser (what anisonav uses) and with
PyYAML's pure-Python one; the per-unit loop margins by LP duality (``model.margins``) and by the
enumeration of ``model.loops.max_margin_potential``, unit by unit (on a 500-unit sample, scaled);
and the whole command, in a subprocess, from start to exit.

    .venv/bin/python bench/legend_bench.py [UNITS]
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml


def legend_text(units: int) -> str:
    lines = ["units:"]
    for i in range(1, units + 1):
        kind = ("weak", "strong", "isotropic")[i % 3]
        lines += [f"  - value: {i}", f"    name: unit-{i}", f"    anisotropy: {kind}",
                  '    colour: "#7f7f7f"']
        if kind == "isotropic":
            lines.append(f"    eigenvalue: {1 + i % 11}")
        else:
            other = -(1 + i % 3) if kind == "strong" else 2 + i % 5
            lines += [f"    eigenvalues: [{5 + i % 7}, {other}]", f"    azimuth: {i % 360}"]
    return "\n".join(lines) + "\n"


def timed(func, *args):
    t = time.perf_counter()
    out = func(*args)
    return time.perf_counter() - t, out


def main(units: int = 10000) -> None:
    from anisonav.cli.check import stencil_directions
    from anisonav.model.legend import parse_legend
    from anisonav.model.loops import max_margin_potential
    from anisonav.model.margins import unit_margins
    from anisonav.model.tensors import cost_per_length

    text = legend_text(units)
    t_c, _ = timed(yaml.compose, text, yaml.CSafeLoader if yaml.__with_libyaml__ else
                   yaml.SafeLoader)
    t_py, _ = timed(yaml.compose, text, yaml.SafeLoader)
    t_parse, legend = timed(parse_legend, text, "bench.yaml")
    d = stencil_directions(32)
    costs = np.array([cost_per_length(u.anisotropy, u.matrix, d) for u in legend.units])
    t_dual, fast = timed(unit_margins, d, costs)
    sample = costs[:500]
    t_enum, slow = timed(lambda: np.array([max_margin_potential(d, g)[1] for g in sample]))
    assert np.allclose(fast[:500], slow, atol=1e-9)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "legend.yaml"
        path.write_text(text)
        anisonav = Path(sys.executable).parent / "anisonav"
        t0 = time.perf_counter()
        r = subprocess.run([str(anisonav), "check", "--legend", str(path)], capture_output=True,
                           env={**os.environ})
        t_check = time.perf_counter() - t0
    assert r.returncode == 0, r.stderr
    print(f"| {units} units | seconds |")
    print("|---|---|")
    print(f"| YAML compose, libyaml (used) | {t_c:.2f} |")
    print(f"| YAML compose, pure Python | {t_py:.2f} |")
    print(f"| parse_legend (compose + validation) | {t_parse:.2f} |")
    print(f"| loop margins, LP duality (used) | {t_dual:.2f} |")
    print(f"| loop margins, enumeration per unit (500 units × {units / 500:g}) | "
          f"{t_enum * units / 500:.1f} |")
    print(f"| `anisonav check --legend` (process, wall) | {t_check:.2f} |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10000)
