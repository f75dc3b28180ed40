"""Benchmark: the 22-case validation run (22 × 1000 s, RK4 h = 1 s) against plain NumPy, same process.

Run:  .venv/bin/python benchmarks/bench_validation.py [--repeat N]

Prints the best-of-N wall time of
  * prctl, JIT-compiled RK4 step, mapaccum over steps, map over cases (2 threads),
  * prctl, CasADi virtual machine (no C compiler),
  * NumPy RK4 vectorised over the 22 cases (Python loop over the 1000 steps),
  * NumPy RK4 case by case (Python loop over cases and steps; the "plain" implementation),
their ratios, and the distance from the arithmetic floor (operations of the RK4 step × steps × cases at
one operation per clock cycle).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from prctl.model.third_order import ShipModel  # noqa: E402
from prctl.simulation.integrators import rk4_step  # noqa: E402
from prctl.simulation.simulator import simulate_batch  # noqa: E402

from reference_model import ReferenceShip, table_coefficients  # noqa: E402


def best(fn, repeat):
    ts = []
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return min(ts), out


class VectorRef:
    """The NumPy reference model vectorised over cases (arrays of shape (ncases,))."""

    def __init__(self, model, exps):
        self.refs = [ReferenceShip(model.data, e.exp, model.condition(e.exp).omega_e) for e in exps]
        ks = [table_coefficients(model.data, e.exp) for e in exps]
        self.k = {n: np.array([k[n] for k in ks]) for n in ks[0]}
        self.we = np.array([r.we for r in self.refs])
        self.Aw = np.array([r.Aw for r in self.refs])
        self.Minv = np.stack([r.Minv for r in self.refs])

    def __call__(self, t, X):
        k, A = self.k, self.Aw
        z, ph, th, zd, phd, thd = X
        c, s = np.cos(self.we * t), np.sin(self.we * t)
        Z = (k["Z_z"] * z + k["Z_th"] * th + 0.5 * k["Z_zz"] * z * z + k["Z_zth"] * z * th
             + 0.5 * k["Z_phph"] * ph * ph + 0.5 * k["Z_thth"] * th * th
             + A * ((k["Z_wz_c"] * z + k["Z_wth_c"] * th) * c + (k["Z_wz_s"] * z + k["Z_wth_s"] * th) * s)
             + k["Z_ththth"] * th**3 / 6 + 0.5 * k["Z_phphz"] * ph * ph * z + 0.5 * k["Z_phphth"] * ph * ph * th
             + A * ph * ph * (k["Z_wphph_c"] * c + k["Z_wphph_s"] * s))
        K = (k["K_ph"] * ph + k["K_zph"] * z * ph + k["K_phth"] * ph * th
             + A * (k["K_wph_c"] * c + k["K_wph_s"] * s) * ph
             + k["K_phphph"] * ph**3 / 6 + 0.5 * k["K_zzph"] * z * z * ph + 0.5 * k["K_ththph"] * th * th * ph)
        M = (k["M_z"] * z + k["M_th"] * th + 0.5 * k["M_zz"] * z * z + k["M_zth"] * z * th
             + 0.5 * k["M_phph"] * ph * ph + 0.5 * k["M_thth"] * th * th
             + A * ((k["M_wz_c"] * z + k["M_wth_c"] * th) * c + (k["M_wz_s"] * z + k["M_wth_s"] * th) * s)
             + k["M_ththth"] * th**3 / 6 + 0.5 * k["M_phphz"] * ph * ph * z + 0.5 * k["M_phphth"] * ph * ph * th
             + A * ph * ph * (k["M_wphph_c"] * c + k["M_wphph_s"] * s))
        F = np.stack([
            A * k["F3"] * np.cos(self.we * t + k["alpha3"]) - k["B33"] * zd - k["B35"] * thd - Z,
            -k["B44"] * phd - k["B44q"] * np.abs(phd) * phd - K,
            A * k["F5"] * np.cos(self.we * t + k["alpha5"]) - k["B53"] * zd - k["B55"] * thd - M,
        ])
        acc = np.einsum("nij,jn->in", self.Minv, F)
        return np.concatenate([X[3:6], acc])


def rk4_numpy(f, x0, h, n):
    x = x0.copy()
    out = [x]
    t = 0.0
    for _ in range(n):
        k1 = f(t, x)
        k2 = f(t + h / 2, x + h / 2 * k1)
        k3 = f(t + h / 2, x + h / 2 * k2)
        k4 = f(t + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += h
        out.append(x)
    return np.array(out)


def cpu_mhz() -> float | None:
    try:
        for ln in Path("/proc/cpuinfo").read_text().splitlines():
            if ln.lower().startswith("cpu mhz"):
                return float(ln.split(":")[1])
    except OSError:
        pass
    return None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args(argv)
    model = ShipModel()
    exps = model.data.experiments
    conds = [model.condition(e.exp) for e in exps]
    N, h = 1000, 1.0

    simulate_batch(model, conds, compiled=True)  # build + JIT once (reported separately)
    simulate_batch(model, conds, compiled=False)
    t_jit, res = best(lambda: simulate_batch(model, conds, compiled=True), a.repeat)
    t_vm, _ = best(lambda: simulate_batch(model, conds, compiled=False), a.repeat)

    vref = VectorRef(model, exps)
    X0 = np.stack([c.initial_state()[:6] for c in conds], axis=1)
    t_vec, Xv = best(lambda: rk4_numpy(vref, X0, h, N), max(1, a.repeat // 2))
    refs = vref.refs
    t_loop, Xl = best(lambda: [rk4_numpy(r, c.initial_state()[:6], h, N) for r, c in zip(refs, conds, strict=True)], 1)

    # same numbers? (independent implementation, table rows vs interpolation exact at the rows)
    err = max(np.max(np.abs(r.states[:, :6] - Xl[i])) for i, r in enumerate(res))

    step = rk4_step(model.f, h)
    ops = step.n_instructions()
    total_ops = ops * N * len(conds)
    mhz = cpu_mhz()
    print(f"22 cases x {N} RK4 steps (h = {h} s), best of {a.repeat}")
    print(f"  prctl JIT (compiled C, 2 threads) : {1e3 * t_jit:9.2f} ms")
    print(f"  prctl CasADi VM                   : {1e3 * t_vm:9.2f} ms   ({t_vm / t_jit:5.1f}x the JIT time)")
    print(f"  NumPy vectorised over cases       : {1e3 * t_vec:9.2f} ms   ratio {t_vec / t_jit:7.1f}x")
    print(f"  NumPy case by case (plain)        : {1e3 * t_loop:9.2f} ms   ratio {t_loop / t_jit:7.1f}x")
    print(f"  max |prctl - NumPy| over all states: {err:.3g} (SI)")
    print(f"  RK4 step: {ops} CasADi instructions; {total_ops / 1e6:.1f} M in total")
    if mhz:
        floor = total_ops / (mhz * 1e6)
        print(f"  arithmetic floor at 1 op/cycle, {mhz:.0f} MHz, one core: {1e3 * floor:.2f} ms "
              f"-> prctl JIT is {t_jit / floor:.1f}x the floor ({2 * t_jit / floor:.1f}x per core-time on 2 threads)")


if __name__ == "__main__":
    main()
