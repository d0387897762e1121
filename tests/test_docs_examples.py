"""Docs that cannot go stale (issue 29, item 7): every ``console`` block of the README and
docs/ is a transcript, run here and compared with what it shows.

A transcript's lines that start with ``$ `` are commands (a line ending in ``\\`` continues on
the next); the lines after a command, up to the next one, are its output (stdout and stderr,
as a terminal shows them).  Commands run with bash in a temporary directory where
``sample_maps`` is the repository's, with this interpreter's ``anisonav`` first on PATH.
Outputs are compared line by line: the text exactly, every number to the precision it is
printed with (half a unit of its last digit), and a command's running time (``(astar, 0.21
s)``) not at all.  Blocks that show no output are run too (they must not fail unless a
later ``echo $?`` says so).  Other code blocks (``sh``, ``python``) are examples, not
transcripts.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
_BLOCK = re.compile(r"^```console\n(.*?)^```", re.S | re.M)
_NUMBER = re.compile(r"[-−]?\d[\d,]*(?:\.\d+)?(?:e[-+]?\d+)?")
_TIME = re.compile(r"(\((?:[\w-]+), )[\d.]+ s\)")


def transcripts():
    out = []
    for path in DOCS:
        text = path.read_text(encoding="utf-8")
        for match in _BLOCK.finditer(text):
            line = text[:match.start()].count("\n") + 1
            out.append(pytest.param(match.group(1), id=f"{path.relative_to(ROOT)}:{line}"))
    return out


def parse(block: str) -> list:
    """``[(command, [expected output lines])]`` of a transcript."""
    steps, command, pending = [], None, ""
    for line in block.splitlines():
        if pending:
            pending += "\n" + line
            if not line.endswith("\\"):
                command, pending = pending, ""
                steps.append((command, []))
            continue
        if line.startswith("$ "):
            if line.endswith("\\"):
                pending = line[2:]
            else:
                steps.append((line[2:], []))
        elif steps:
            steps[-1][1].append(line)
    return steps


def run_transcript(steps, cwd) -> list:
    """The outputs of the commands, run in order in one bash session."""
    marker = "@@anisonav-doc-step@@"
    # the marker must not reset $? (a transcript's `echo $?` shows the command's status)
    script = "\n".join(f"{command}\n__status=$?\necho {marker}\n(exit $__status)"
                       for command, _ in steps)
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
               COLUMNS="100")
    done = subprocess.run(["bash", "-c", script], cwd=cwd, capture_output=False,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                          timeout=900)
    parts = done.stdout.split(marker + "\n")
    return [part.splitlines() for part in parts[:len(steps)]]


def _number(text: str) -> float:
    return float(text.replace("−", "-").replace(",", ""))


def same_line(expected: str, actual: str) -> bool:
    """``actual`` says what ``expected`` says, numbers to their printed precision."""
    expected, actual = _TIME.sub(r"\1T s)", expected), _TIME.sub(r"\1T s)", actual)
    if _NUMBER.sub("#", expected) != _NUMBER.sub("#", actual):
        return False
    for want, got in zip(_NUMBER.findall(expected), _NUMBER.findall(actual)):
        digits = len(want.split(".")[1].split("e")[0]) if "." in want else 0
        scale = 10.0 ** int(want.lower().split("e")[1]) if "e" in want.lower() else 1.0
        if abs(_number(want) - _number(got)) > 0.5 * 10.0 ** -digits * scale * (1 + 1e-9):
            return False
    return True


def test_same_line_compares_numbers_to_their_precision():
    assert same_line("cost 5332.64, length 1149.75 m", "cost 5332.64, length 1149.75 m")
    assert same_line("anisonav: 1 path (astar, 0.21 s): cost 1,234", "anisonav: 1 path "
                     "(astar, 12.5 s): cost 1,234")
    assert not same_line("cost 5351.95, length 1197 m", "cost 5332.64, length 1149.75 m")
    assert not same_line("cost 5332.64", "cost 5332.66")
    assert not same_line("exit 4", "exit 3")


@pytest.mark.parametrize("block", transcripts())
def test_console_transcript(block, tmp_path):
    (tmp_path / "sample_maps").symlink_to(ROOT / "sample_maps")
    steps = parse(block)
    assert steps, "a console block without a $ command"
    outputs = run_transcript(steps, tmp_path)
    for (command, expected), actual in zip(steps, outputs):
        assert len(actual) == len(expected) and all(
            same_line(e, a) for e, a in zip(expected, actual)), (
            f"$ {command}\nthe docs show:\n  " + "\n  ".join(expected)
            + "\nthe command prints:\n  " + "\n  ".join(actual))
