"""One measurement of a bench script in a subprocess of its own (``script --job ...``): peaks of
memory stay separable and no run warms the next one's caches."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_job(script: str, args: list, label: str) -> dict:
    """The JSON the job prints last (``{"error": ...}`` if it fails), with its progress on
    stderr."""
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    t0 = time.perf_counter()
    print(f"  {label} ...", end="", file=sys.stderr, flush=True)
    proc = subprocess.run([sys.executable, script, "--job", *args], capture_output=True,
                          text=True, env=env)
    if proc.returncode != 0:
        sys.stderr.write(proc.stderr[-3000:])
        return {"error": (proc.stderr.strip().splitlines() or ["?"])[-1]}
    print(f" {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return json.loads(proc.stdout.strip().splitlines()[-1])
