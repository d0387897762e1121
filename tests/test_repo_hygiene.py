"""The repository stands alone, and nothing of it compiles at run time: no numba anywhere."""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def tracked_files():
    try:
        out = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True,
                             check=True).stdout.split()
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return [REPO / name for name in out if (REPO / name).is_file()]


def text_of(path):
    try:
        return path.read_text(encoding="utf-8")
    except (UnicodeDecodeError, OSError):
        return None  # binary (rasters, images)


def test_no_reference_to_files_outside_the_repository():
    pattern = re.compile(r"DESIGN\.md|DESIGN §|\.\./shared|/work/shared|shared/seeds")
    offenders = []
    for path in tracked_files():
        text = text_of(path)
        if text is None or path == Path(__file__):
            continue
        for number, line in enumerate(text.splitlines(), start=1):
            if pattern.search(line):
                offenders.append(f"{path.relative_to(REPO)}:{number}: {line.strip()[:80]}")
    assert offenders == []


def test_relative_links_in_the_docs_resolve():
    broken = []
    for path in tracked_files():
        # The user documentation (bench/ links the results its scripts write).
        if path.suffix != ".md" or path.relative_to(REPO).parts[0] == "bench":
            continue
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text_of(path) or ""):
            if "://" in target or target.startswith("mailto:"):
                continue
            if not (path.parent / target).exists():
                broken.append(f"{path.relative_to(REPO)} → {target}")
    assert broken == []


def test_nothing_compiles_at_run_time():
    """The engine is compiled ahead of time (anisonav._engine): no module, test or bench imports
    numba, and the package does not depend on it."""
    from importlib.metadata import requires

    uses = re.compile(r"^\s*(from numba\b|import numba\b)|\bnumba\.n?jit\(", re.M)
    offenders = [str(p.relative_to(REPO)) for p in tracked_files()
                 if p.suffix == ".py" and uses.search(text_of(p) or "")]
    assert offenders == []
    assert [d for d in requires("anisonav") if re.match(r"(numba|llvmlite)\b", d)] == []

def test_no_fork_of_a_process_that_may_have_used_gdal():
    """A forked child of a process that has used GDAL (or holds threads) may crash in GDAL
    (issue 25: a segmentation fault in ``rasterio.open``): never ``os.fork``, a ``preexec_fn``
    (Python code run in the fork) or multiprocessing's 'fork' start method; another process is
    a fresh interpreter (``subprocess`` without ``preexec_fn``, multiprocessing 'spawn')."""
    pattern = re.compile(r"\bos\.fork\(|\bpreexec_fn\s*=|get_context\(\s*['\"]fork['\"]"
                         r"|set_start_method\(\s*['\"]fork['\"]|\bos\.forkpty\(")
    offenders = []
    for path in tracked_files():
        if path.suffix != ".py" or path == Path(__file__):
            continue
        for number, line in enumerate((text_of(path) or "").splitlines(), start=1):
            if pattern.search(line):
                offenders.append(f"{path.relative_to(REPO)}:{number}: {line.strip()[:80]}")
    assert offenders == []
    # multiprocessing's default start method is 'fork' on Linux before Python 3.14: every
    # Process/Pool/Queue comes from an explicit 'spawn' (or 'forkserver') context.
    bare = re.compile(r"\bmultiprocessing\.(Process|Pool|Queue|Pipe)\(|\bmp\.(Process|Pool|Queue|"
                      r"Pipe)\(|ProcessPoolExecutor\((?![^)]*mp_context)")
    offenders = [f"{p.relative_to(REPO)}:{n}" for p in tracked_files() if p.suffix == ".py"
                 for n, line in enumerate((text_of(p) or "").splitlines(), start=1)
                 if bare.search(line) and p != Path(__file__)]
    assert offenders == []
