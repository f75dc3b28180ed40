"""Benchmark: the hull model's right-hand side, the present sections against the reference (prctl before issue
28/30 "speed", kept in benchmarks/reference_wetted.py), in one process: equality at fixed poses and speed.

Run:  .venv/bin/python benchmarks/bench_hull_rhs.py [--ship s175] [--seconds 200] [--repeat 3] [--components 40]

* Equality: Q = [Q_z, Q_phi, Q_theta] and the sway force of both at 200 random poses (heave +-3 m, roll +-70 deg,
  pitch +-3 deg) in calm water, a regular head wave and seas of 3 and 40 components (head and oblique), with and
  without the Smith effect, numerically and through the MX path the simulator compiles; the largest deviation
  relative to max(|Q|, 1e-6 of its scale: m g, m g B, m g L_pp); and the stiffness (exact derivative) at the
  equilibrium.
* Speed: compiled RK4 batches (2 runs x ``--seconds`` s at h = 0.5 s, 1 thread) of the regular-wave function and
  of the sea function of ``--components`` components in head and oblique (120 deg) seas: best of ``--repeat``
  calls after the first (the compile, timed separately), in CPU time of the thread, interleaved: the reference compiled as before (-O2), the
  reference compiled with the present flags (prctl.simulation.integrators.FAST_FLAGS), the present; the ratios; the
  right-hand side's operation count (SX instructions of the expanded function).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("PRCTL_THREADS", "1")

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
import reference_wetted  # noqa: E402

from prctl.hull.ship import load_model  # noqa: E402
from prctl.model import wetted  # noqa: E402
from prctl.model.hull_model import HullModel  # noqa: E402
from prctl.model.third_order import Condition  # noqa: E402
from prctl.seas import spectra as seas  # noqa: E402
from prctl.simulation.hull_sea import hull_sea_max_roll  # noqa: E402
from prctl.simulation.sea_runs import SeaRun  # noqa: E402
from prctl.simulation.simulator import _RK4Batch, simulate_batch  # noqa: E402


class ReferenceHullModel(HullModel):
    """The hull model with the reference sections (everything else the same)."""

    def _Q(self, s, amplitude, k, phase, kx=None, ky=None):
        d = self.data
        return reference_wetted.wetted_forces(d.sections, xG=d.xG, KG=d.KG, mass=d.mass, rho=d.rho, g=d.g,
                                              zG=d.zG_eq - s[0], phi=s[1], theta=d.theta_eq + s[2],
                                              amplitude=amplitude, k=k, phase=phase, kx=kx, ky=ky)


def equality(d, n_poses=200, seed=0):
    rng = np.random.default_rng(seed)
    W = d.mass * d.g
    scale = np.array([W, W * 25.0, W * 175.0, W])
    worst = {}
    s = ca.MX.sym("s", 3)
    for pose, nc, oblique, wave in reference_wetted.random_wave_poses(d, rng, n_poses):
        for smith in (True, False):
            for mx in (False, True):
                out = []
                for mod in (reference_wetted, wetted):
                    kw = dict(xG=d.xG, KG=d.KG, mass=d.mass, rho=d.rho, g=d.g, **wave, smith=smith, lateral=True)
                    if mx:
                        Q = mod.wetted_forces(d.sections, zG=s[0], phi=s[1], theta=s[2], **kw)
                        out.append(np.array(ca.Function("Q", [s], [Q])(pose)).ravel())
                    else:
                        Q = mod.wetted_forces(d.sections, zG=pose[0], phi=pose[1], theta=pose[2], **kw)
                        out.append(np.array(ca.Function("Q", [], [Q])()["o0"]).ravel())
                dev = np.abs(out[1] - out[0]) / np.maximum(np.abs(out[0]), 1e-6 * scale)
                key = f"{nc} components{' oblique' if oblique else ''}{'' if smith else ', no Smith'}"
                worst[key] = max(worst.get(key, 0.0), float(dev.max()))
    return worst


def cpu_time(fn):
    """The CPU time [s] of this thread running ``fn`` (one thread: less disturbed than the wall time by other work
    sharing the machine's cores)."""
    t0 = time.thread_time()
    fn()
    return time.thread_time() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ship", default="s175")
    ap.add_argument("--seconds", type=float, default=200.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--components", type=int, default=40)
    ap.add_argument("--poses", type=int, default=200)
    a = ap.parse_args()
    new = load_model(a.ship, family="hull")
    old = ReferenceHullModel(new.data)
    d = new.data
    print(f"{a.ship}: {d.sections.n_sections} sections x {d.sections.n_vertices} vertices, "
          f"{new.n_radiation} radiation states")
    t0 = time.perf_counter()
    worst = equality(d, a.poses)
    print(f"equality at {a.poses} random poses, |present - reference| / max(|reference|, 1e-6 scale) "
          f"({time.perf_counter() - t0:.0f} s):")
    for k, v in worst.items():
        print(f"  {k:32s} {v:.1e}")
    C0, C1 = old.stiffness(), new.stiffness()
    print(f"  stiffness at the equilibrium: {np.abs(C1 - C0).max() / np.abs(C0).max():.1e} of its largest entry")
    T, n, J = a.seconds, a.components, seas.Jonswap(7.0, 10.6)
    conds = [Condition(omega=0.59, U=5.0, A_w=2.0 + i, phi0=np.radians(2)) for i in range(2)]
    cases = {
        "regular wave (1 component)": lambda m: simulate_batch(m, conds, t_final=T, h=0.5)[0].states,
        f"sea, {n} components, head": lambda m: hull_sea_max_roll(
            m, [SeaRun(sea=J.realise(n, seed=1 + r), U=6.0) for r in range(2)], duration=T, h=0.5),
        f"sea, {n} components, 120 deg": lambda m: hull_sea_max_roll(
            m, [SeaRun(sea=J.realise(n, seed=1 + r), U=6.0, chi=np.radians(120)) for r in range(2)],
            duration=T, h=0.5),
    }
    print(f"speed: compiled RK4 batches of 2 runs x {T:g} s at h = 0.5 s, 1 thread, best of {a.repeat} in CPU time:")
    variants = (("reference -O2", old, ("-O2",)), ("reference", ReferenceHullModel(new.data), _RK4Batch.flags),
                ("present", new, _RK4Batch.flags))
    per = {}
    for name, run in cases.items():
        first, res = {}, {}
        for label, m, flags in variants:
            keep, _RK4Batch.flags = _RK4Batch.flags, flags  # read when the batch is compiled (its first call)
            try:
                t0 = time.perf_counter()
                res[label] = np.asarray(run(m))
                first[label] = time.perf_counter() - t0
            finally:
                _RK4Batch.flags = keep
        times = {label: [] for label, _, _ in variants}
        for _ in range(a.repeat):  # interleaved: all see the same load of the machine
            for label, m, _ in variants:
                times[label].append(cpu_time(lambda m=m, run=run: run(m)))
        t = {k: min(v) for k, v in times.items()}
        same = np.nanmax(np.abs(res["present"] - res["reference -O2"]))
        print(f"  {name}: " + ", ".join(f"{k} {t[k]:.3f} s (first call {first[k]:.1f} s)" for k in t))
        print(f"    {t['reference -O2'] / t['present']:.1f}x faster than before ({t['reference'] / t['present']:.1f}x "
              f"from the sections, {t['reference -O2'] / t['reference']:.1f}x from the flags); largest state "
              f"difference {same:.1e}; simulated s per CPU s: " +
              ", ".join(f"{k} {2 * T / v:.0f}" for k, v in t.items()))
        per[name] = {k: v / (2 * T) for k, v in t.items()}
    head, obl = (per[k] for k in list(cases)[1:])
    print("  the issue's polar map (7 speeds x 13 headings x 20 realisations x 1 h; 2 headings along the hull, 11 "
          "oblique) from these costs, on one core: " + ", ".join(
              f"{k} {7 * 20 * 3600 * (2 * head[k] + 11 * obl[k]) / 60:.0f} min" for k in head))
    fs = {"reference": old.sea_function(n).expand(), "present": new.sea_function(n).expand()}
    print(f"  SX instructions of the sea function ({n} components, head): " +
          ", ".join(f"{k} {f.n_instructions()}" for k, f in fs.items()))


if __name__ == "__main__":
    main()
