"""Which part of the hull model the tank error points to (issue 29, "Where the error is", point 3): the parametric
excitation along each model's upright heave-pitch orbit, crossed between the models, and a dynamic check.

Models (no parameter from Table 8): the hull model of container-2007-fitted (exact wetted-hull forces, Cummins
radiation, own BEM excitation, Table 11 damping less the BEM's B44 at omega_0), the 3rd-order "hybrid" (the paper's
model with this hull's Tables 12-15, the paper's Tables 9-11 and 16: ``prctl.hull.ship.paper_hybrid_model``) and the
paper's 3rd-order model (container-2007).

1. For every tank test: each model's periodic heave-pitch orbit with roll held upright (RK4 from rest, 32 steps per
   encounter period, 30 periods; the last one), heave and pitch amplitude and phase relative to the wave at G.
2. Along each orbit the roll stiffness k(t) = dK/dphi at phi = 0 (``prctl.analysis.excitation``): its mean k0 and
   first harmonic k1, h = |k1|/k0, for the exact stiffness (the hull model's forces) and the 3rd-order (Taylor)
   stiffness of the same hull, each on its own orbit and CROSSED (on the other's orbit); the wave-only parts
   (z = theta = 0) and the Taylor phasors of the wave, heave and pitch terms.
3. Dynamic check: the roll equation alone, heave and pitch prescribed on an orbit (its Fourier series over the
   encounter phase), through the 22 tank tests (Table 7's initial roll, 1000 s, RK4 16 steps per encounter period):
   the hull model's roll equation (its exact restoring, Cummins roll radiation, viscous damping; ``f`` of the hull
   model itself with the heave-pitch states set on the orbit) on its own orbit and on the hybrid's; the hybrid's
   3rd-order roll equation (its ``f``) on its own orbit and on the hull model's; and the exact restoring with the
   paper's roll inertia and damping (Tables 9-11) on the hybrid's orbit.

Phase references: the hull model's encounter phase is the wave's at G; the hybrid's hull-wave terms were moved to
Table 16's reference x0 (``table16_phase_reference``), so its phase is psi_G - k x0; the paper's model is taken in
the same reference (the paper does not state its own; x0 is the fitted hull's estimate of it).

Writes excitation.csv (header first: one row per test, restoring, orbit and roll path), excitation.json
(provenance and the summary). Run from the repository root: ``.venv/bin/python reports/tank_fitted_hull/excitation.py``
(15.5 min on the loaded 2-core machine; the first run compiles the hull model's right-hand side, 80 s); ``... tables``
prints the tables of excitation.md, ``... sensitivity`` the exact stiffness on the hybrid's orbit moved by +-20 deg.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

from prctl._runtime.formats import write_csv
from prctl.analysis.excitation import exact_roll_stiffness, harmonics, taylor_roll_stiffness, upright_orbit
from prctl.analysis.tank_judge import scores
from prctl.hull.ship import HullShip, load_model, paper_hybrid_model, table16_phase_reference
from prctl.model.tables import load_ship_data
from prctl.model.third_order import Condition
from prctl.simulation.integrators import jit_function

OUT = Path(__file__).parent
SHIP = "container-2007-fitted"
PER_PERIOD, PERIODS = 32, 30  # the orbit
DYN_PER_PERIOD, T_FINAL, WINDOW, RESONANCE_DEG = 12, 1000.0, 200.0, 5.0  # the dynamic check
#: the tests the self-checks run on (the hull model's roll equation on its own orbit, against its full run in tank.csv)
SELF_CHECK = (1172, 1177, 1180, 1185, 1187, 1191)
#: (restoring, orbit, roll path) of the dynamic check; the self-check cases run on SELF_CHECK only
DYN_CASES = (("exact", "hybrid", "hull"), ("exact", "hybrid", "paper"), ("exact-mean", "hybrid", "hull"),
             ("taylor", "hull", "paper"), ("taylor", "hybrid", "paper"), ("exact", "hull", "hull"),
             ("exact-mean", "hull", "hull"))
SELF_CASES = (("exact", "hull", "hull"), ("exact-mean", "hull", "hull"))


class Orbit:
    """A periodic orbit sampled uniformly over the encounter phase, as a Fourier series in the phase at G."""

    def __init__(self, o: dict, shift: float):
        self.raw = o
        self.shift = shift  # psi_G = psi_own + shift
        X = o["states"]
        n = X.shape[0]
        self.psi0 = float(o["psi"][0] + shift)  # psi_G of the first sample
        self.C = np.fft.rfft(X, axis=0) / n
        self.n = n

    def at(self, psi_G: float) -> np.ndarray:
        """The orbit's full state (every column; the phase column meaningless) at the phase psi_G."""
        m = np.arange(self.C.shape[0])
        e = np.exp(1j * m * (psi_G - self.psi0))
        w = np.full(m.size, 2.0)
        w[0] = 1.0
        if self.n % 2 == 0:
            w[-1] = 1.0
        return (w[:, None] * self.C * e[:, None]).real.sum(axis=0)

    def harmonic(self, col: int) -> complex:
        """c1 of the column with x ~ mean + Re[c1 e^{i psi_G}]."""
        return complex(harmonics(self.raw["states"][:, col], self.raw["psi"])["first"] * np.exp(-1j * self.shift))


def roll_only(rhs, r0, we: float) -> tuple[np.ndarray, np.ndarray]:
    """RK4 of the roll states r (phi first) with ``rhs(t, r)``, DYN_PER_PERIOD steps per encounter period, to
    T_FINAL; returns (time, phi)."""
    h = 2 * np.pi / we / DYN_PER_PERIOD
    n = int(np.ceil(T_FINAL / h))
    r = np.array(r0, dtype=float)
    t = 0.0
    phi = np.empty(n + 1)
    phi[0] = r[0]
    for i in range(n):
        k1 = rhs(t, r)
        k2 = rhs(t + h / 2, r + h / 2 * k1)
        k3 = rhs(t + h / 2, r + h / 2 * k2)
        k4 = rhs(t + h, r + h * k3)
        r = r + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += h
        phi[i + 1] = r[0]
        if not np.isfinite(r[0]) or abs(r[0]) > np.radians(60):
            phi[i + 1:] = np.nan
            break
    return h * np.arange(n + 1), phi


def summarise(t, phi) -> dict:
    ok = np.isfinite(phi)
    a = np.abs(phi[ok])
    settled = np.abs(phi[ok & (t >= t[-1] - WINDOW)])
    return {"peak_deg": float(np.degrees(a.max())), "settled_deg": float(np.degrees(settled.max())) if settled.size
            else float("nan"), "capsized": bool(not ok.all())}


def heave_pitch_inputs(hull, hs, hyb, x0: float, exps) -> list[dict]:
    """What drives each model's heave and pitch at each distinct (omega, U) of the tests: the linear wave
    excitation per metre of amplitude at G (the hull model: the BEM's Froude-Krylov + diffraction, of which its
    sections' pressure is the nonlinear form; the hybrid and the paper: Table 16 moved from x0 to G) and the
    radiation at the encounter frequency (the hull model: its BEM at zero speed with the Salvesen-Tuck-Faltinsen
    speed terms its time-domain radiation applies; the 3rd-order models: Tables 10-11)."""
    b = hs.bem()
    om_b = b["omega"]

    def at(arr, w):
        return complex(np.interp(w, om_b, arr.real) + 1j * np.interp(w, om_b, arr.imag))

    out, seen = [], set()
    for e in exps:
        if (e.omega, e.U) in seen:
            continue
        seen.add((e.omega, e.U))
        cond = Condition.from_experiment(e)
        we, U, k = cond.omega_e, e.U, e.omega**2 / hull.data.g
        F = {n: at(b["F_FK"][:, i] + b["F_D"][:, i], e.omega) for n, i in (("F3", 0), ("F5", 2))}
        c = hyb.coefficients.as_dict(e.omega, U, extrapolate=True)
        T16 = {n: complex(c[n + "_re"] + 1j * c[n + "_im"]) * np.exp(-1j * k * x0) for n in ("F3", "F5")}
        A = {n: float(np.interp(we, om_b, b["A"][:, j, i])) for n, (i, j) in
             (("A33", (0, 0)), ("A35", (0, 2)), ("A53", (2, 0)), ("A55", (2, 2)))}
        B = {n: float(np.interp(we, om_b, b["B"][:, j, i])) for n, (i, j) in
             (("B33", (0, 0)), ("B35", (0, 2)), ("B53", (2, 0)), ("B55", (2, 2)))}
        stf = {"A33": A["A33"], "B33": B["B33"], "A35": A["A35"] - U * B["B33"] / we**2,
               "A53": A["A53"] + U * B["B33"] / we**2, "B35": B["B35"] + U * A["A33"], "B53": B["B53"] - U * A["A33"],
               "A55": A["A55"] + U**2 * A["A33"] / we**2, "B55": B["B55"] + U**2 * B["B33"] / we**2}
        row = {"omega_rad_s": e.omega, "U_m_s": U, "omega_e_rad_s": we}
        for n in ("F3", "F5"):
            row |= {f"{n}_hull_abs": abs(F[n]), f"{n}_hull_phase_deg": float(np.degrees(np.angle(F[n]))),
                    f"{n}_table16_abs": abs(T16[n]), f"{n}_table16_phase_deg": float(np.degrees(np.angle(T16[n])))}
        for n in stf:
            row |= {f"{n}_hull_stf": stf[n], f"{n}_paper": float(c[n])}
        out.append(row)
    return out


def tables() -> str:
    """The markdown tables of excitation.md from excitation.csv and .json (and the full runs in tank.csv and
    hybrid_3rd_order.csv beside them)."""
    import csv

    rows = list(csv.DictReader((OUT / "excitation.csv").open()))
    meta = json.loads((OUT / "excitation.json").read_text())
    full_hull = {int(r["exp"]): float(r["hull_max_roll_deg"]) for r in csv.DictReader((OUT / "tank.csv").open())}
    full_hyb = {int(r["exp"]): float(r["fitted_max_roll_deg"])
                for r in csv.DictReader((OUT / "hybrid_3rd_order.csv").open())}
    by = {}
    for r in rows:
        by.setdefault(int(r["exp"]), {})[(r["restoring"], r["orbit"], r["roll_path"])] = r
    exps = [int(t["exp"]) for t in meta["tests"]]
    res = [x for x, t in zip(exps, meta["tests"], strict=True) if t["resonant_tank"]]

    def g(x, key, col, fmt=".3f"):
        r = by[x].get(key)
        if r is None or r[col] in ("", "nan"):
            return "–"
        return format(float(r[col]), fmt)

    def orbit_row(x, name):
        key = {"hull": ("exact", "hull", "hull"), "hybrid": ("taylor", "hybrid", "paper"),
               "paper": ("taylor-paper", "paper", "")}[name]
        if key not in by[x]:
            key = next(k for k in by[x] if k[1] == name)
        r = by[x][key]
        return (f"{float(r['heave_amp_m']):.3f} ∠ {float(r['heave_phase_deg']):.0f}°",
                f"{float(r['pitch_amp_deg']):.2f}° ∠ {float(r['pitch_phase_deg']):.0f}°")

    out = ["### 1. The upright heave-pitch orbits (first harmonic; phase against the wave elevation at G; z down)", "",
           "| exp | A_w [m] | U [m/s] | ω [rad/s] | tuning (hull) | heave: hull / hybrid / paper [m] | "
           "pitch: hull / hybrid / paper |", "|---|---|---|---|---|---|---|"]
    for x in res:
        t = next(t for t in meta["tests"] if t["exp"] == x)
        o = {n: orbit_row(x, n) for n in ("hull", "hybrid", "paper")}
        out.append(f"| {x} | {t['A_w_m']:g} | {t['U_m_s']:g} | {t['omega_rad_s']:g} | {t['tuning_hull']:.3f} | "
                   f"{o['hull'][0]} / {o['hybrid'][0]} / {o['paper'][0]} | {o['hull'][1]} / {o['hybrid'][1]} / "
                   f"{o['paper'][1]} |")
    cases = [("exact", "hull", "hull"), ("taylor", "hybrid", "paper"), ("exact", "hybrid", "hull"),
             ("taylor", "hull", "paper"), ("taylor-paper", "paper", ""), ("exact", "none", ""), ("taylor", "none", "")]
    out += ["", r"### 2. The roll stiffness along the orbits: h = \|k1\|/k0 (k0/K_φ in brackets)", "",
            "| exp | exact on hull | Taylor on hybrid | exact on hybrid (crossed) | Taylor on hull (crossed) | "
            "paper's Taylor on paper | exact, wave alone | Taylor, wave alone |", "|---|---|---|---|---|---|---|---|"]
    K = meta["hull_coefficients"]["K_ph"]
    mean = {c: [] for c in cases}
    for x in res:
        cells = []
        for c in cases:
            r = by[x].get(c) or next(v for k, v in by[x].items() if k[:2] == c[:2])
            mean[c].append(float(r["h_ratio"]))
            cells.append(f"{float(r['h_ratio']):.3f} ({float(r['k0_N_m_rad']) / K:.3f})")
        out.append(f"| {x} | " + " | ".join(cells) + " |")
    out.append("| mean | " + " | ".join(f"{np.mean(mean[c]):.3f}" for c in cases) + " |")
    dyn = [("exact", "hull", "hull"), ("exact-mean", "hull", "hull"), ("exact", "hybrid", "hull"),
           ("exact-mean", "hybrid", "hull"), ("exact", "hybrid", "paper"), ("taylor", "hull", "paper"),
           ("taylor", "hybrid", "paper")]
    out += ["", r"### 3. The roll equation alone on prescribed orbits: max \|φ\| over 1000 s [deg] (R: resonant; in "
            "brackets the tuning in the wave, ω_e / sqrt(k0 / I(ω_0)), k0 the mean stiffness along the orbit, I the "
            "roll path's inertia at ω_0)", "",
            "| exp | tank | full hull model | full hybrid | " + " | ".join("/".join(c) for c in dyn) + " |",
            "|---|---|---|---|" + "---|" * len(dyn)]
    for x, t in zip(exps, meta["tests"], strict=True):
        cells = []
        for c in dyn:
            r = by[x].get(c)
            if r is None or r["dyn_peak_deg"] in ("", "nan"):
                cells.append("–")
            else:
                inertia = meta["roll_paths"][c[2]]["inertia_at_omega_0_kg_m2"]
                tun = float(r["omega_e_rad_s"]) / np.sqrt(float(r["k0_N_m_rad"]) / inertia)
                cells.append(f"{float(r['dyn_peak_deg']):.1f}{' R' if r['dyn_resonant'] == 'true' else ''} "
                             f"({tun:.3f})")
        out.append(f"| {x} | {t['tank_max_roll_deg']:.1f}{' R' if t['resonant_tank'] else ''} | {full_hull[x]:.1f} | "
                   f"{full_hyb[x]:.1f} | " + " | ".join(cells) + " |")
    out += ["", r"| roll equation alone: restoring / orbit / roll path | tests | mean \|error\| [%] | TP | FP | TN "
            "| FN |",
            "|---|---|---|---|---|---|---|"]
    for k, v in meta["dynamic_scores"].items():
        out.append(f"| {k} | {len(v['tests'])} | {v['mean_abs_error_pct']:.1f} | {v['true_positives']} | "
                   f"{v['false_positives']} | {v['true_negatives']} | {v['false_negatives']} |")
    hp = meta.get("heave_pitch_inputs", [])
    if hp:
        out += ["", "### 4. What drives heave and pitch (per metre of wave amplitude, at G; radiation at ω_e)", "",
                "| ω [rad/s] | U [m/s] | F5 hull (BEM FK + diffraction) | F5 Table 16 | F3 hull | F3 Table 16 | "
                "B55 hull (STF) / paper | A35 hull / paper | B35 hull / paper | B53 hull / paper |",
                "|---|---|---|---|---|---|---|---|---|---|"]
        for r in sorted(hp, key=lambda r: (r["omega_rad_s"], r["U_m_s"])):
            if r["U_m_s"] != 5.4806:
                continue
            cells = [f"{r['omega_rad_s']:g}", f"{r['U_m_s']:g}"]
            for n in ("F5_hull", "F5_table16", "F3_hull", "F3_table16"):
                cells.append(f"{r[n + '_abs']:.3g} ∠ {r[n + '_phase_deg']:.0f}°")
            for n in ("B55", "A35", "B35", "B53"):
                cells.append(f"{r[n + '_hull_stf']:.3g} / {r[n + '_paper']:.3g}")
            out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def phase_sensitivity(exps=(1172, 1185, 1191), shifts_deg=(-20, -10, 0, 10, 20)) -> list[dict]:
    """h of the exact stiffness on the hybrid's orbit moved by ``shifts_deg`` against the wave at G (the uncertainty
    of Table 16's phase reference x0), for the tests ``exps``; printed, not written."""
    hs = HullShip(SHIP)
    hull = load_model(SHIP, family="hull")
    data = load_ship_data()
    x0 = table16_phase_reference(hs, data)
    hyb = paper_hybrid_model(hs, data=data, x0=x0)
    out = []
    for x in exps:
        e = data.experiment(x)
        k = e.omega**2 / hull.data.g
        o = upright_orbit(hyb, Condition.from_experiment(e), per_period=PER_PERIOD, periods=PERIODS)
        for d in shifts_deg:
            kv = exact_roll_stiffness(hull, o["z"], o["theta"], o["psi"] + k * x0 + np.radians(d), e.A_w, k)
            H = harmonics(kv, o["psi"])
            out.append({"exp": x, "shift_deg": d, "h": H["amplitude"] / H["mean"]})
            print(f"{x}: hybrid orbit moved {d:+d} deg: h of the exact stiffness {H['amplitude'] / H['mean']:.4f}")
    return out


def inputs_only() -> None:
    """Recompute the heave-pitch inputs alone and merge them into excitation.json (the rest unchanged)."""
    hs = HullShip(SHIP)
    hull = load_model(SHIP, family="hull")
    data = load_ship_data()
    x0 = table16_phase_reference(hs, data)
    hyb = paper_hybrid_model(hs, data=data, x0=x0)
    meta = json.loads((OUT / "excitation.json").read_text())
    meta["heave_pitch_inputs"] = heave_pitch_inputs(hull, hs, hyb, x0, data.experiments)
    (OUT / "excitation.json").write_text(json.dumps(meta, indent=2, default=str))


def main(exps=None) -> None:
    t0 = time.perf_counter()
    timing = {}
    hs = HullShip(SHIP)
    hull = load_model(SHIP, family="hull")
    d = hull.data
    data = load_ship_data()
    x0 = table16_phase_reference(hs, data)
    hyb = paper_hybrid_model(hs, data=data, x0=x0)
    paper = load_model("container-2007")
    hc = hs.coefficients()
    timing["models_s"] = time.perf_counter() - t0
    # the hull model's right-hand side, compiled (the persistent compile cache: 80 s once)
    xs, us, ps = ca.MX.sym("x", hull.n_states), ca.MX.sym("u", 1), ca.MX.sym("p", hull.f.size1_in(2))
    f_hull = jit_function("excite_f_hull", [xs, us, ps], [hull.f(xs, us, ps)])
    timing["compile_s"] = time.perf_counter() - t0 - timing["models_s"]

    # the roll block of the radiation state space (driven by phi_dot, into the roll moment only)
    nr = hull.n_radiation
    roll_rows = np.flatnonzero(np.abs(d.Br[:, 1]) > 0)
    others = np.setdiff1d(np.arange(nr), roll_rows)
    assert np.all(d.Br[roll_rows][:, [0, 2]] == 0) and np.all(d.Cr[[0, 2]][:, roll_rows] == 0)
    assert np.all(d.Cr[1, others] == 0) and np.all(d.Ar[np.ix_(roll_rows, others)] == 0)
    I_hull = float(hull.mass_matrix[1, 1])
    w0_hull = hull.roll_natural_frequency()
    K_ph_exact = float(hull.stiffness()[1, 1])
    bem = hs.bem()
    B44_rad_w0 = float(np.interp(w0_hull, bem["omega"], bem["B"][:, 1, 1]))
    A44_w0 = float(np.interp(w0_hull, bem["omega"], bem["A"][:, 1, 1]))

    rest_hyb = dict(hyb.restoring)
    rest_paper = dict(paper.restoring)
    order = sorted(data.experiments, key=lambda e: (e.A_w, e.omega, e.omega_e_table))
    if exps:
        order = [e for e in order if e.exp in set(exps)]
    rows, summary_tests = [], []
    dyn_cases = {key: [] for key in DYN_CASES}
    times = {"orbits": 0.0, "dynamic": 0.0}
    def one_test(e) -> None:
        cond = Condition.from_experiment(e)
        k = e.omega**2 / d.g
        we = cond.omega_e
        ta = time.perf_counter()
        o_hull = Orbit(upright_orbit(hull, cond, per_period=PER_PERIOD, periods=PERIODS, f=f_hull), 0.0)
        o_hyb = Orbit(upright_orbit(hyb, cond, per_period=PER_PERIOD, periods=PERIODS), k * x0)
        o_pap = Orbit(upright_orbit(paper, cond, per_period=PER_PERIOD, periods=PERIODS), k * x0)
        orbits = {"hull": o_hull, "hybrid": o_hyb, "paper": o_pap}
        ch = hyb.coefficients.as_dict(e.omega, e.U, extrapolate=True)
        cp = paper.coefficients.as_dict(e.omega, e.U, extrapolate=True)

        def taylor(rest, c, orb, z=None, th=None):
            """3rd-order stiffness on orbit ``orb`` (phase of the hybrid's reference: psi_G - k x0)."""
            psi_own = orb.raw["psi"] + orb.shift - k * x0
            return taylor_roll_stiffness(rest, c["K_wph_c"], c["K_wph_s"], e.A_w,
                                         orb.raw["z"] if z is None else z, orb.raw["theta"] if th is None else th,
                                         psi_own)

        def exact(orb, z=None, th=None):
            return exact_roll_stiffness(hull, orb.raw["z"] if z is None else z,
                                        orb.raw["theta"] if th is None else th, orb.raw["psi"] + orb.shift, e.A_w, k)

        zero = np.zeros(PER_PERIOD)
        stiff = {("exact", "hull"): exact(o_hull), ("exact", "hybrid"): exact(o_hyb), ("exact", "paper"): exact(o_pap),
                 ("taylor", "hybrid"): taylor(rest_hyb, ch, o_hyb), ("taylor", "hull"): taylor(rest_hyb, ch, o_hull),
                 ("taylor-paper", "paper"): taylor(rest_paper, cp, o_pap),
                 ("exact", "none"): exact(o_hull, zero, zero), ("taylor", "none"): taylor(rest_hyb, ch, o_hull, zero,
                                                                                        zero)}
        # the exact restoring with its mean stiffness along the orbit moved to the 3rd-order's there (k1 unchanged)
        dk = {o: float(np.mean(stiff[("exact", o)]) - np.mean(stiff[("taylor", o)])) for o in ("hull", "hybrid")}
        for o in dk:
            stiff[("exact-mean", o)] = stiff[("exact", o)] - dk[o]
        times["orbits"] += time.perf_counter() - ta
        # the Taylor phasors: wave, heave, pitch parts of k1 (linear terms) on each orbit
        phasor = {}
        for name, orb in (("hull", o_hull), ("hybrid", o_hyb)):
            cz, cth = orb.harmonic(0), orb.harmonic(2)
            cw = e.A_w * (ch["K_wph_c"] - 1j * ch["K_wph_s"]) * np.exp(-1j * k * x0)  # at G
            phasor[name] = {"wave": cw, "heave": rest_hyb["K_zph"] * cz, "pitch": rest_hyb["K_phth"] * cth}

        # ---------------------------------------------------------------- the dynamic check
        tb = time.perf_counter()
        dyn = {}
        if True:
            B44v, B44q, _ = hull.damping_at(e.U)
            ph_hull_p = hull.parameters_many([cond], extrapolate=True)[0][0]
            ph_hyb_p = hyb.parameters_many([cond], extrapolate=True)[0][0]
            I_pap = float(hyb.rigid["I_x"] + ch["A44"])

            def hull_rhs(orb, roll_path, dk=0.0):
                def rhs(t, r):
                    psi_G = we * t + orb.shift
                    if orb is o_hull:
                        x = orb.at(psi_G)
                    else:  # the heave-pitch radiation and speed states do not enter the roll equation
                        x = np.zeros(hull.n_states)
                        x[:7] = orb.at(psi_G)[:7]
                    x[6] = psi_G
                    x[1], x[4] = r[0], r[1]
                    x[7 + roll_rows] = r[2:] if roll_path == "hull" else 0.0
                    xd = np.array(f_hull(x, 0.0, ph_hull_p)).ravel()
                    xd[4] += dk * r[0] / I_hull  # the stiffness lowered by dk: Q_phi + dk phi
                    if roll_path == "hull":
                        return np.concatenate([[r[1], xd[4]], xd[7 + roll_rows]])
                    # the exact restoring with the paper's roll inertia and damping (Tables 9-11)
                    Q_phi = xd[4] * I_hull + B44v * r[1] + B44q * abs(r[1]) * r[1]  # mu_roll = 0 (xi_roll = 0)
                    return np.array([r[1], (Q_phi - ch["B44"] * r[1] - ch["B44q"] * abs(r[1]) * r[1]) / I_pap])
                return rhs

            def taylor_rhs(orb):
                def rhs(t, r):
                    psi_G = we * t + orb.shift
                    x = orb.at(psi_G)[:7]
                    x[6] = psi_G - k * x0
                    x[1], x[4] = r[0], r[1]
                    xd = np.array(hyb.f(x, 0.0, ph_hyb_p)).ravel()
                    return np.array([r[1], xd[4]])
                return rhs

            r_hull0 = np.concatenate([[e.phi0, 0.0], np.zeros(roll_rows.size)])
            for key in dyn_cases:
                if key in SELF_CASES and e.exp not in SELF_CHECK:
                    continue
                restoring, orbit, path = key
                orb = orbits[orbit]
                if restoring.startswith("exact"):
                    rhs = hull_rhs(orb, path, dk[orbit] if restoring == "exact-mean" else 0.0)
                    r0 = r_hull0 if path == "hull" else np.array([e.phi0, 0.0])
                else:
                    rhs = taylor_rhs(orb)
                    r0 = np.array([e.phi0, 0.0])
                tt, phi = roll_only(rhs, r0, we)
                dyn[key] = summarise(tt, phi)
                dyn_cases[key].append(dyn[key])
        times["dynamic"] += time.perf_counter() - tb

        base = {"exp": e.exp, "A_w_m": e.A_w, "omega_rad_s": e.omega, "U_m_s": e.U, "omega_e_rad_s": we,
                "tuning_hull": we / w0_hull, "tank_max_roll_deg": e.max_roll_exp_deg,
                "resonant_tank": e.max_roll_exp_deg >= RESONANCE_DEG}
        test_sum = dict(base)
        for (restoring, orbit), kv in stiff.items():
            H = harmonics(kv, orbits["hull" if orbit == "none" else orbit].raw["psi"])
            orb = orbits["hull" if orbit == "none" else orbit]
            c1 = H["first"] * np.exp(-1j * orb.shift)  # phase relative to the wave at G
            cz, cth = orb.harmonic(0), orb.harmonic(2)
            paths = [p for (rr, oo, p) in dyn if rr == restoring and oo == orbit] or [""]
            for path in paths:
                dy = dyn.get((restoring, orbit, path), {})
                rows.append(base | {
                    "restoring": restoring, "orbit": orbit, "roll_path": path,
                    "heave_amp_m": abs(cz) if orbit != "none" else 0.0,
                    "heave_phase_deg": float(np.degrees(np.angle(cz))) if orbit != "none" else 0.0,
                    "pitch_amp_deg": float(np.degrees(abs(cth))) if orbit != "none" else 0.0,
                    "pitch_phase_deg": float(np.degrees(np.angle(cth))) if orbit != "none" else 0.0,
                    "k0_N_m_rad": H["mean"], "k1_N_m_rad": H["amplitude"],
                    "k1_phase_deg": float(np.degrees(np.angle(c1))), "h_ratio": H["amplitude"] / H["mean"],
                    "dyn_peak_deg": dy.get("peak_deg", float("nan")),
                    "dyn_settled_deg": dy.get("settled_deg", float("nan")),
                    "dyn_resonant": (dy["settled_deg"] >= RESONANCE_DEG) if dy else "",
                })
            test_sum[f"h_{restoring}_on_{orbit}"] = H["amplitude"] / H["mean"]
        test_sum["phasors_N_m_rad"] = {o: {n: [abs(v), float(np.degrees(np.angle(v)))] for n, v in p.items()}
                                       for o, p in phasor.items()}
        summary_tests.append(test_sum)
        print(f"{e.exp}: h exact/hull {test_sum['h_exact_on_hull']:.4f} taylor/hybrid "
              f"{test_sum['h_taylor_on_hybrid']:.4f}"
              f" exact/hybrid {test_sum['h_exact_on_hybrid']:.4f} taylor/hull {test_sum['h_taylor_on_hull']:.4f} "
              f"paper {test_sum['h_taylor-paper_on_paper']:.4f} | dyn "
              + " ".join(f"{'/'.join(kk)} {v['peak_deg']:.1f}" for kk, v in dyn.items()), flush=True)

    for e in order:
        one_test(e)

    measured = [e.max_roll_exp_deg for e in order]
    res_tank = [m >= RESONANCE_DEG for m in measured]
    sub = [i for i, e in enumerate(order) if e.exp in SELF_CHECK]
    dyn_scores = {}
    for key, v in dyn_cases.items():
        idx = range(len(order)) if len(v) == len(order) else sub
        if len(v) != len(idx):
            continue
        dyn_scores["/".join(key)] = scores([r["peak_deg"] for r in v], [r["settled_deg"] >= RESONANCE_DEG for r in v],
                                           [measured[i] for i in idx], [res_tank[i] for i in idx]) | {
            "tests": [order[i].exp for i in idx]}
    zeta_hull = (B44v_ref := hull.damping_at(5.4806)[0]) + B44_rad_w0
    cref = hyb.coefficients.as_dict(0.464, 5.4806)
    I_hull_w0 = d.I_x + A44_w0
    meta = {
        "what": "the parametric roll excitation along each model's upright heave-pitch orbit, crossed between the hull "
                "model and the 3rd-order model of the same hull, and the roll equation alone on prescribed orbits "
                "through the 22 tank tests (issue 29)",
        "ship": SHIP, "fitted_to_tank": False,
        "models": {"hull": f"hull model of {SHIP} (exact wetted-hull forces, Cummins radiation, own BEM excitation)",
                   "hybrid": hyb.ship, "paper": paper.ship},
        "phase_reference": {"x0_m": x0, "meaning": "the hybrid's (and the paper's) encounter phase is psi_G - k x0; "
                            "every phase in the CSV is relative to the wave elevation at G (zeta_G = A cos psi_G); "
                            "heave z is positive downwards"},
        "settings": {"orbit": {"steps_per_period": PER_PERIOD, "periods": PERIODS, "method": "rk4",
                               "start": "rest, roll upright"},
                     "dynamic": {"steps_per_period": DYN_PER_PERIOD, "t_final_s": T_FINAL, "method": "rk4",
                                 "initial_roll": "Table 7 phi0", "heave_pitch": "prescribed on the orbit (its Fourier "
                                 "series in the phase at G), the roll's back-coupling on heave and pitch left out",
                                 "resonant": f"max |phi| over the last {WINDOW:g} s >= {RESONANCE_DEG:g} deg"}},
        "roll_paths": {
            "hull": {"inertia_kg_m2": I_hull, "A44_bem_at_omega_0_kg_m2": A44_w0, "inertia_at_omega_0_kg_m2": I_hull_w0,
                     "B44_viscous_at_5.48_N_m_s": B44v_ref, "B44_radiation_at_omega_0_N_m_s": B44_rad_w0,
                     "K_phi_N_m_rad": K_ph_exact,
                     "zeta_linear_at_5.48": zeta_hull / (2 * np.sqrt(K_ph_exact * I_hull_w0)),
                     "omega_0_rad_s": w0_hull},
            "paper": {"inertia_at_omega_0_kg_m2": hyb.rigid["I_x"] + cref["A44"], "B44_N_m_s": cref["B44"],
                      "B44q_N_m_s2": cref["B44q"], "K_phi_hybrid_N_m_rad": rest_hyb["K_ph"],
                      "zeta_linear_at_5.48": cref["B44"] / (2 * np.sqrt(rest_hyb["K_ph"] * (hyb.rigid["I_x"]
                                                                                             + cref["A44"])))}},
        "hull_coefficients": {"K_ph": rest_hyb["K_ph"], "K_zph": rest_hyb["K_zph"], "K_phth": rest_hyb["K_phth"],
                              "K_zzph": rest_hyb["K_zzph"], "K_ththph": rest_hyb["K_ththph"],
                              "smith": bool(hc.smith)},
        "dynamic_scores": dyn_scores, "tests": summary_tests,
        "heave_pitch_inputs": heave_pitch_inputs(hull, hs, hyb, x0, order),
        "columns": {"restoring": "exact: -dQ_phi/dphi of the hull model's wetted-hull forces; taylor: the 3rd-order "
                                 "stiffness with this hull's Tables 12-15 (the hybrid); taylor-paper: with the paper's",
                    "orbit": "whose upright heave-pitch orbit (none: z = theta = 0, the wave alone)",
                    "roll_path": "the dynamic check's roll inertia and damping: hull (I_x + A44(inf), Cummins roll "
                                 "memory, Table 11 less B44_rad) or paper (Tables 9-11); empty: not run",
                    "heave_amp_m, heave_phase_deg": "first harmonic of z (down) on the orbit, phase against the wave "
                                                    "at G",
                    "pitch_amp_deg, pitch_phase_deg": "first harmonic of theta (bow up)",
                    "k0_N_m_rad, k1_N_m_rad, k1_phase_deg": "mean and first harmonic of the roll stiffness along the "
                                                            "orbit (k ~ k0 + |k1| cos(psi_G + phase))",
                    "h_ratio": "|k1| / k0 (Mathieu: growth at exact tuning when h > 4 zeta)",
                    "dyn_peak_deg, dyn_settled_deg, dyn_resonant": "the roll equation alone on the orbit: max |phi| "
                                                                   "over 1000 s, over the last 200 s, resonant"},
        "run_time_s": {"total": time.perf_counter() - t0, "orbits_and_stiffness": times["orbits"],
                       "dynamic": times["dynamic"]} | timing,
    }
    cols = list(rows[0])
    write_csv(OUT / "excitation.csv", rows, cols, float_fmt=".6g")
    (OUT / "excitation.json").write_text(json.dumps(meta, indent=2, default=str))
    for k_, v in dyn_scores.items():
        print(k_, v)


if __name__ == "__main__":
    if sys.argv[1:] == ["inputs"]:
        inputs_only()
    elif sys.argv[1:] == ["tables"]:
        print(tables())
    elif sys.argv[1:] == ["sensitivity"]:
        phase_sensitivity()
    else:
        main([int(a) for a in sys.argv[1:]] or None)
