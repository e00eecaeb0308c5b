"""Speed of the Python package against the command line (BENCHMARKS.md,
"Python"): simulate of S1 for 10^6 steps, regions of a 1000 x 1000 grid, and
a 10^4-point study on 2 Dask worker processes against one process.

    python python/bench/bench.py PATH/TO/dtfel [REPEATS]

Each figure is the best of REPEATS runs (default 3) of wall-clock time, the\ntwo sides of a comparison alternated; the load average is printed before and after.
"""

import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

import dtfel

REPO = pathlib.Path(__file__).resolve().parents[2]
BIN = sys.argv[1] if len(sys.argv) > 1 else "dtfel"
REPEATS = int(sys.argv[2]) if len(sys.argv) > 2 else 3


def pair(f, g):
    """Best of REPEATS runs of each of f and g, alternated so that both see
    the same load (the machine is shared)."""
    fs, gs = [], []
    for _ in range(REPEATS):
        fs.append(best1(f))
        gs.append(best1(g))
    return min(fs), min(gs)


def load():
    return "/".join(f"{x:.1f}" for x in os.getloadavg())


def best1(f):
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def cli(*args):
    subprocess.run([BIN, *map(str, args)], check=True, capture_output=True)


def main():
    tmp = pathlib.Path(tempfile.mkdtemp())
    s1 = (REPO / "scenarios" / "s1.toml").read_text()
    steps = 10**6
    long = s1.replace("steps = 1000", f"steps = {steps}")
    assert long != s1
    (tmp / "long.toml").write_text(long)
    thin = long + "\n[output]\nevery = 1000000\n"
    (tmp / "thin.toml").write_text(thin)

    print(f"dtfel {dtfel.__file__}; cores {os.cpu_count()}; load (1/5/15 min) {load()}")
    # 1. simulate: the full trace (Python: numpy arrays; CLI: trace.csv written)
    # and a thinned trace (one row in 10^6: the simulation alone).
    py_full, cli_full = pair(
        lambda: dtfel.simulate(long),
        lambda: cli("simulate", tmp / "long.toml", "--out", tmp / "o1", "--force", "--json"),
    )
    py_thin, cli_thin = pair(
        lambda: dtfel.simulate(thin),
        lambda: cli("simulate", tmp / "thin.toml", "--out", tmp / "o2", "--force", "--json"),
    )
    ns = lambda t: t / steps * 1e9
    print(f"simulate S1 10^6 steps, full trace:  python {py_full:.3f} s ({ns(py_full):.1f} ns/step), "
          f"CLI {cli_full:.3f} s ({ns(cli_full):.1f} ns/step): ratio {py_full / cli_full:.2f}")
    print(f"simulate S1 10^6 steps, every 10^6:  python {py_thin:.3f} s ({ns(py_thin):.1f} ns/step), "
          f"CLI {cli_thin:.3f} s ({ns(cli_thin):.1f} ns/step): ratio {py_thin / cli_thin:.2f}")

    # 2. regions, 1000 x 1000 (the CLI also writes regions.csv and the figure).
    kp = np.linspace(-1.5, 1.5, 1000)
    kd = np.linspace(-2.5, 2.5, 1000)
    py_reg, cli_reg = pair(
        lambda: dtfel.regions(kp, kd),
        lambda: cli("gains", "--kp", "-1.5:1.5:1000", "--kd", "-2.5:2.5:1000", "--out", tmp / "g", "--force", "--json"),
    )
    print(f"regions 1000 x 1000: python {py_reg:.3f} s, CLI {cli_reg:.3f} s (files included): ratio {py_reg / cli_reg:.2f}")

    # 3. A 10^4-point random study: one process against 2 Dask worker processes.
    try:
        import distributed

        from dtfel import dask as dtfel_dask
    except ImportError:
        print("study on Dask: distributed is not installed")
        return
    vary = {"controller.gamma": "U(0.01,1)", "plant.theta[0]": "U(0.05,0.3)"}
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as c:
        dtfel_dask.study(s1, vary, samples=100, seed=1, client=c)  # warm the workers
        # Alternated, so that both see the same load.
        ones, twos = [], []
        for _ in range(REPEATS):
            ones.append(best1(lambda: dtfel.study(s1, vary, samples=10**4, seed=1)))
            twos.append(best1(lambda: dtfel_dask.study(s1, vary, samples=10**4, seed=1, client=c, shards=4)))
        one, two = min(ones), min(twos)
    print(f"study 10^4 points: one process (all cores) {one:.3f} s, 2 Dask workers x 1 thread {two:.3f} s: ratio {two / one:.2f}")
    print(f"load at the end (1/5/15 min) {load()}")


if __name__ == "__main__":  # Dask's worker processes import this module
    main()
