"""The hull model's small-amplitude roll and heave response in oblique seas at zero speed against the BEM's linear
3-DOF (heave-roll-pitch) response and the 5-DOF one (sway and yaw included), for the S175.

Run:  .venv/bin/python reports/headings_rao.py [--out reports/polar_s175]

Time domain: one regular wave of A = 0.05 m (a one-component sea, so every heading runs the same function), RK4
h = 0.2 s for 600 s from rest, the response amplitude projected on the wave frequency over the last 300 s.
Frequency domain: prctl.hull.timedomain.bem_linear_response (the BEM headings table's A(omega), B(omega),
Froude-Krylov + diffraction excitation, the hull model's restoring, the viscous linear roll damping at U = 0).
Writes headings_rao.csv (header row first) and headings_rao.json (the settings)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from prctl._runtime.formats import write_csv
from prctl.hull.ship import HullShip, load_model
from prctl.hull.timedomain import bem_linear_response
from prctl.seas import spectra as seas
from prctl.simulation.hull_sea import hull_sea_batch
from prctl.simulation.sea_runs import SeaRun


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="reports/polar_s175")
    a = ap.parse_args()
    hs = HullShip("s175")
    hm = load_model("s175", family="hull")
    A, h, T, keep = 0.05, 0.2, 600.0, 300.0
    cases = [(w, c) for c in (90.0, 120.0, 150.0) for w in (0.25, 0.5, 0.7)]
    runs = [SeaRun(sea=seas.regular(A, w), U=0.0, chi=np.radians(c), phi0=0.0) for w, c in cases]
    traj, X0, _, _, n = hull_sea_batch(hm, runs, duration=T, h=h, extrapolate=False, capsize_deg=60.0, compiled=True)
    t = np.arange(1, n + 1) * h
    sel = t > T - keep
    rows = []
    for i, (w, c) in enumerate(cases):
        x = traj[:, i * n:(i + 1) * n]

        def amp(y, w=w):
            return float(np.hypot(2 * np.mean(y[sel] * np.cos(w * t[sel])), 2 * np.mean(y[sel] * np.sin(w * t[sel]))))

        j = int(np.flatnonzero(np.isclose(np.degrees(hs.bem_headings()["headings"]), c))[0])
        z3, r3, _ = bem_linear_response(hs, hm, [w], (1, 2, 3))[0, j]
        r5 = bem_linear_response(hs, hm, [w], (0, 1, 2, 3, 4))[0, j, 2]
        rows.append({"heading_deg": c, "omega_rad_s": w, "roll_td_deg_per_m": np.degrees(amp(x[1])) / A,
                     "roll_bem3_deg_per_m": np.degrees(abs(r3)), "roll_bem5_deg_per_m": np.degrees(abs(r5)),
                     "roll_td_over_bem3": amp(x[1]) / A / abs(r3), "heave_td_m_per_m": amp(x[0]) / A,
                     "heave_bem3_m_per_m": abs(z3), "heave_td_over_bem3": amp(x[0]) / A / abs(z3)})
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "headings_rao.csv", rows, list(rows[0]))
    (out / "headings_rao.json").write_text(json.dumps({"ship": "s175", "A_m": A, "h_s": h, "t_final_s": T,
                                                       "window_s": keep, "U_m_s": 0.0, "notes": list(hm.notes)},
                                                      indent=2))
    for r in rows:
        print({k: round(v, 4) for k, v in r.items()})


if __name__ == "__main__":
    main()
