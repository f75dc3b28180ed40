"""Benchmark: the persistent compile cache. `prctl mpc` run twice in fresh processes with an empty cache
folder (the first compiles, the second loads), and once with --no-compile, same machine, same command.

Run:  .venv/bin/python benchmarks/bench_cache.py [--actuator tank] [--t-final 200]

Reports the wall time of each run and the time from process start to the first control step (read from
the progress lines' timestamps: the loop's first line is printed after its first sample). A cold run
starts interpreted and builds the NLP in a background process; the benchmark waits for that build before
the warm run.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run(cmd, env):
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, env=env, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    first = None
    for line in p.stderr:
        if first is None and line.startswith("[mpc] 1/"):
            first = time.perf_counter() - t0
    p.wait()
    return time.perf_counter() - t0, first, p.returncode


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--actuator", default="tank")
    ap.add_argument("--t-final", default="800")
    a = ap.parse_args(argv)
    prctl = str(Path(sys.executable).with_name("prctl"))
    with tempfile.TemporaryDirectory() as d:
        env = {**os.environ, "PRCTL_CACHE_DIR": str(Path(d) / "cache")}
        base = [prctl, "mpc", "--exp", "1172", "--actuator", a.actuator, "--t-final", a.t_final]
        rows = []
        cache = Path(d) / "cache"
        cold_env = {**env, "PRCTL_CACHE_DIR": str(Path(d) / "cache2")}
        for label, extra, e in (("cold cache (compiles)", [], env), ("warm cache", [], env),
                                ("--no-compile", ["--no-compile"], env),
                                ("--no-compile, cold", ["--no-compile"], cold_env)):
            wall, first, rc = run(base + extra + ["--out", str(Path(d) / f"run{len(rows)}")], e)
            rows.append((label, wall, first, rc))
            t0 = time.perf_counter()  # let a background NLP build of the cold run finish before the next run
            while any(cache.glob("*.building")) and time.perf_counter() - t0 < 300:
                time.sleep(0.5)
    print(f"prctl mpc --exp 1172 --actuator {a.actuator} --t-final {a.t_final}")
    for label, wall, first, rc in rows:
        f = "n/a" if first is None else f"{first:6.2f} s"
        print(f"  {label:22s}: total {wall:6.2f} s, first control step after {f} (exit {rc})")
    print(f"  warm / cold total: {rows[1][1] / rows[0][1]:.2f}; warm / --no-compile total: {rows[1][1] / rows[2][1]:.2f};"
          f" cold / cold --no-compile total: {rows[0][1] / rows[3][1]:.2f}")


if __name__ == "__main__":
    main()
