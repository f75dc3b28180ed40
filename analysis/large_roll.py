"""The ship at large roll: the 3rd-order model beside the hull model, across the principal tongue.

For a hull ship, both model families run the same physical conditions (a head wave of length λ, default L_pp,
speeds that put ω_e/ω_0 of the hull model on a tuning grid, several wave amplitudes) from the same initial roll;
the steady roll amplitude of each is the largest |φ| over the last ``settle_s`` seconds. Beside it: the exact
calm-water GZ of the hull (the hull model's restoring) against the 3rd-order model's cubic
(K_φ φ + K_φφφ φ³/6) / (m g). Results carry the ship, the settings and each family's notes.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from prctl._runtime.formats import save_figure, write_csv
from prctl.errors import ConditionError
from prctl.model.third_order import Condition
from prctl.simulation.simulator import simulate_batch

__all__ = ["LargeRollResult", "large_roll_comparison", "write_large_roll", "read_large_roll", "read_rows",
           "exceedance_comparison", "write_exceedance_comparison", "onset_comparison"]


@dataclass(kw_only=True, frozen=True)
class LargeRollResult:
    """Steady roll amplitudes of both families on (tuning, A_w), and the two restoring curves.

    Attributes
    ----------
    ship : str
    omega_rad_s, wavelength_m : float
        The wave's frequency and length.
    omega_0 : dict
        ω_0 [rad/s] of each family ("hull", "3rd-order").
    tuning : numpy.ndarray
        ω_e/ω_0 of the hull model (the grid); the 3rd-order model's own tuning is ``tuning * omega_0["hull"] /
        omega_0["3rd-order"]``.
    U_m_s : numpy.ndarray
        The speeds that give those tunings [m/s].
    A_w_m : numpy.ndarray
        Wave amplitudes [m].
    roll_deg : dict
        family -> (n_tuning, n_A) steady roll amplitude [deg] (NaN where the run did not finish: ``status``).
    status : dict
        family -> (n_tuning, n_A) run status.
    heel_deg, gz_exact_m, gz_cubic_m : numpy.ndarray
        The hull's GZ and the 3rd-order model's cubic on the same heels.
    settings : dict
        t_final_s, settle_s, h_s, phi0_deg.
    notes : dict
        family -> the model's notes.
    """

    ship: str
    omega_rad_s: float
    wavelength_m: float
    omega_0: dict
    tuning: np.ndarray
    U_m_s: np.ndarray
    A_w_m: np.ndarray
    roll_deg: dict
    status: dict
    heel_deg: np.ndarray
    gz_exact_m: np.ndarray
    gz_cubic_m: np.ndarray
    settings: dict
    notes: dict = field(default_factory=dict)


def _tongue_speeds(hull, tunings: np.ndarray, wavelength_m: float) -> tuple[float, float, np.ndarray]:
    """(ω [rad/s], the hull model's ω_0 [rad/s], the head-sea speeds U [m/s]) that put ω_e/ω_0 of the hull model on
    ``tunings`` in a wave of length ``wavelength_m`` (a :class:`ConditionError` where a speed would be negative)."""
    if not (np.isfinite(wavelength_m) and wavelength_m > 0):
        raise ConditionError(f"wavelength_m must be positive, got {wavelength_m}")
    g = hull.data.g
    omega = float(np.sqrt(2 * np.pi * g / wavelength_m))
    w0 = hull.roll_natural_frequency()
    U = (tunings * w0 - omega) * g / omega**2
    if np.any(U < 0):
        raise ConditionError(f"tunings below {omega / w0:.3f} need a negative speed at this wavelength")
    return omega, w0, U


def large_roll_comparison(third, hull, *, tunings, amplitudes, wavelength_m: float,
                          t_final: float = 1500.0, settle_s: float = 300.0, h: float = 0.5,
                          phi0_deg: float = 2.0) -> LargeRollResult:
    """Run both families (``third``: the ship's :class:`~prctl.model.third_order.ShipModel`, ``hull``: its
    :class:`~prctl.model.hull_model.HullModel`) on the tuning × amplitude grid.

    Parameters
    ----------
    tunings, amplitudes : sequence of float
        ω_e/ω_0 of the hull model and wave amplitudes [m].
    wavelength_m : float
        Wave length [m] (the CLI's default: the ship's L_pp).
    t_final, settle_s, h : float
        Run length, the final window of the amplitude and the RK4 step [s].
    phi0_deg : float
        Initial roll [deg].
    """
    tunings = np.asarray(tunings, dtype=float)
    amplitudes = np.asarray(amplitudes, dtype=float)
    if tunings.size == 0 or amplitudes.size == 0 or np.any(tunings <= 0) or np.any(amplitudes < 0):
        raise ConditionError("tunings must be positive and amplitudes non-negative, at least one of each")
    if not 0 < settle_s < t_final:
        raise ConditionError(f"settle_s must lie in (0, t_final), got {settle_s}")
    L = float(wavelength_m)
    omega, w0_hull, U = _tongue_speeds(hull, tunings, L)
    w0 = {"hull": w0_hull}
    w0["3rd-order"] = float(np.mean([third.roll_natural_frequency(omega, u) for u in U]))
    conds = [Condition(omega=omega, U=float(u), A_w=float(a), phi0=np.radians(phi0_deg), label=f"{t:.3f}/{a:g}")
             for t, u in zip(tunings, U, strict=True) for a in amplitudes]
    roll, status = {}, {}
    for name, m in (("3rd-order", third), ("hull", hull)):
        res = simulate_batch(m, conds, t_final=t_final, h=h, extrapolate=False)
        amp = np.array([np.degrees(r.max_abs("phi", t_final - settle_s)) if r.ok else np.nan for r in res])
        roll[name] = amp.reshape(tunings.size, amplitudes.size)
        status[name] = np.array([r.status for r in res]).reshape(tunings.size, amplitudes.size)
    heel = np.arange(0.0, 61.0, 2.5)
    gz = hull.gz(np.radians(heel))
    r = third.restoring
    ph = np.radians(heel)
    cubic = (r["K_ph"] * ph + r["K_phphph"] * ph**3 / 6) / (hull.data.mass * hull.data.g)
    return LargeRollResult(ship=hull.ship, omega_rad_s=omega, wavelength_m=L, omega_0=w0, tuning=tunings, U_m_s=U,
                           A_w_m=amplitudes, roll_deg=roll, status=status, heel_deg=heel, gz_exact_m=gz,
                           gz_cubic_m=cubic,
                           settings={"t_final_s": t_final, "settle_s": settle_s, "h_s": h, "phi0_deg": phi0_deg},
                           notes={"hull": list(hull.notes), "3rd-order": list(third.source.notes)})


def write_large_roll(res: LargeRollResult, out: Path, *, formats: tuple = ("png",)) -> list[Path]:
    """``large_roll.csv`` (one row per family, tuning, amplitude), ``gz.csv``, ``large_roll.json`` (settings,
    ω_0, notes) and ``large_roll.png`` (in each of ``formats``: png, svg, pdf)."""
    out = Path(out)
    rows = []
    for fam in ("3rd-order", "hull"):
        for i, t in enumerate(res.tuning):
            for j, a in enumerate(res.A_w_m):
                rows.append({"model": fam, "tuning_hull": float(t),
                             "tuning_model": float(t * res.omega_0["hull"] / res.omega_0[fam]),
                             "U_m_s": float(res.U_m_s[i]), "A_w_m": float(a),
                             "roll_deg": float(res.roll_deg[fam][i, j]), "status": str(res.status[fam][i, j])})
    paths = [write_csv(out / "large_roll.csv", rows,
                       ["model", "tuning_hull", "tuning_model", "U_m_s", "A_w_m", "roll_deg", "status"])]
    gz_rows = [{"heel_deg": float(h), "GZ_exact_m": float(e), "GZ_cubic_m": float(c),
                "cubic_over_exact": float(c / e) if e > 0 else float("nan")}
               for h, e, c in zip(res.heel_deg, res.gz_exact_m, res.gz_cubic_m, strict=True)]
    paths.append(write_csv(out / "gz.csv", gz_rows, ["heel_deg", "GZ_exact_m", "GZ_cubic_m", "cubic_over_exact"]))
    meta = {"ship": res.ship, "omega_rad_s": res.omega_rad_s, "wavelength_m": res.wavelength_m,
            "omega_0_rad_s": res.omega_0, "settings": res.settings, "notes": res.notes,
            "columns": {"tuning_hull": "omega_e/omega_0 of the hull model", "tuning_model": "omega_e/omega_0 of the "
                        "row's model", "roll_deg": "largest |roll| over the last settle_s seconds"}}
    (out / "large_roll.json").write_text(json.dumps(meta, indent=2))
    paths.append(out / "large_roll.json")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4.2))
    ax = fig.subplots(1, 2)
    for j, a in enumerate(res.A_w_m):
        col = f"C{j}"
        ax[0].plot(res.tuning, res.roll_deg["hull"][:, j], "-o", color=col, ms=3, label=f"hull, A_w {a:g} m")
        ax[0].plot(res.tuning, res.roll_deg["3rd-order"][:, j], "--", color=col, lw=1, label=f"3rd-order, {a:g} m")
    ax[0].set_xlabel("ω_e/ω_0 (hull model)")
    ax[0].set_ylabel("steady roll amplitude [deg]")
    ax[0].legend(fontsize=6, ncol=2)
    ax[0].grid(alpha=0.3)
    ax[1].plot(res.heel_deg, res.gz_exact_m, "b-", label="exact GZ (hull model)")
    ax[1].plot(res.heel_deg, res.gz_cubic_m, "r--", label="3rd-order cubic")
    ax[1].set_xlabel("heel [deg]")
    ax[1].set_ylabel("GZ [m]")
    ax[1].legend(fontsize=8)
    ax[1].grid(alpha=0.3)
    fig.suptitle(f"{res.ship}: head waves λ = {res.wavelength_m:.0f} m, the 3rd-order model and the hull model")
    fig.tight_layout()
    save_figure(fig, out / "large_roll.png", formats=formats, dpi=80)
    paths += [out / f"large_roll.{fmt}" for fmt in formats]
    return paths


def read_rows(path: Path) -> list[dict]:
    """The rows of a CSV written by :func:`write_large_roll`, :func:`write_exceedance_comparison` or ``prctl
    large-roll --onset-A-w`` (numbers as float, ``true``/``false`` as bool, text as it is)."""
    import csv

    def value(v):
        if v in ("true", "false"):
            return v == "true"
        try:
            return float(v)
        except ValueError:
            return v

    with Path(path).open(newline="") as fh:
        return [{k: value(v) for k, v in r.items()} for r in csv.DictReader(fh)]


def read_large_roll(folder: Path) -> LargeRollResult:
    """The :class:`LargeRollResult` of a folder written by :func:`write_large_roll` (``prctl large-roll --out``):
    ``large_roll.csv``, ``gz.csv`` and ``large_roll.json``; a :class:`ConditionError` naming a missing file."""
    folder = Path(folder)
    for n in ("large_roll.csv", "gz.csv", "large_roll.json"):
        if not (folder / n).is_file():
            raise ConditionError(f"{folder} holds no {n} (a folder written by prctl large-roll --out)")
    meta = json.loads((folder / "large_roll.json").read_text())
    rows = read_rows(folder / "large_roll.csv")
    tun = np.array(sorted({r["tuning_hull"] for r in rows}))
    amp = np.array(sorted({r["A_w_m"] for r in rows}))
    roll = {f: np.full((tun.size, amp.size), np.nan) for f in ("3rd-order", "hull")}
    status = {f: np.full((tun.size, amp.size), "missing", dtype=object) for f in ("3rd-order", "hull")}
    U = np.full(tun.size, np.nan)
    for r in rows:
        i, j = int(np.searchsorted(tun, r["tuning_hull"])), int(np.searchsorted(amp, r["A_w_m"]))
        roll[r["model"]][i, j], status[r["model"]][i, j], U[i] = r["roll_deg"], str(r["status"]), r["U_m_s"]
    gz = read_rows(folder / "gz.csv")
    return LargeRollResult(ship=meta["ship"], omega_rad_s=float(meta["omega_rad_s"]),
                           wavelength_m=float(meta["wavelength_m"]), omega_0=dict(meta["omega_0_rad_s"]), tuning=tun,
                           U_m_s=U, A_w_m=amp, roll_deg=roll, status=status,
                           heel_deg=np.array([r["heel_deg"] for r in gz]),
                           gz_exact_m=np.array([r["GZ_exact_m"] for r in gz]),
                           gz_cubic_m=np.array([r["GZ_cubic_m"] for r in gz]), settings=dict(meta["settings"]),
                           notes=dict(meta.get("notes", {})))


def exceedance_comparison(third, hull, *, Hs, Tp: float, U: float, realisations: int, duration: float,
                          seed: int = 1, levels_deg=(10.0, 20.0, 30.0), n_components: int = 40,
                          h: float = 0.5, phi0_deg: float = 0.5) -> list[dict]:
    """P(max roll > level) within ``duration`` [s] in JONSWAP head seas (γ 3.3) for both families on the same seas
    (realisation r has seed ``seed + r``; the 3rd-order model takes every component, with its coefficients clamped
    at the table edge where a component lies outside them, so both run the identical realisations), with exact
    Clopper-Pearson 95 % intervals. One row per (model, Hs, level)."""
    from prctl.seas import spectra as seas
    from prctl.simulation.hull_sea import hull_sea_max_roll
    from prctl.simulation.sea_runs import SeaRun, sea_statistics

    from .exceedance import clopper_pearson

    rows = []
    for hs in Hs:
        spec = seas.Jonswap(float(hs), float(Tp), 3.3)
        runs = [SeaRun(sea=spec.realise(n_components, seed=seed + r), U=U, phi0=np.radians(phi0_deg))
                for r in range(int(realisations))]
        st = sea_statistics(third, runs, duration=duration, h=h, levels_deg=levels_deg, extrapolate=True)
        mx = {"3rd-order": st.max_roll_deg, "hull": np.degrees(hull_sea_max_roll(hull, runs, duration=duration, h=h))}
        for fam, m in mx.items():
            for lv in levels_deg:
                k, n = int(np.sum(m > lv)), m.size
                lo, hi = (float(v) for v in clopper_pearson(k, n, 0.95))
                rows.append({"model": fam, "Hs_m": float(hs), "Tp_s": float(Tp), "U_m_s": float(U),
                             "level_deg": float(lv), "exceeded": k, "realisations": n, "p_exceed": k / n,
                             "p_low": lo, "p_high": hi, "median_max_roll_deg": float(np.median(m))})
    return rows


def write_exceedance_comparison(rows: list[dict], out: Path, settings: dict) -> Path:
    """``exceedance.csv`` (header row first) and ``exceedance.json`` (the settings) in ``out``."""
    out = Path(out)
    cols = ["model", "Hs_m", "Tp_s", "U_m_s", "level_deg", "exceeded", "realisations", "p_exceed", "p_low",
            "p_high", "median_max_roll_deg"]
    write_csv(out / "exceedance.csv", rows, cols)
    (out / "exceedance.json").write_text(json.dumps(settings, indent=2))
    return out / "exceedance.csv"


def onset_comparison(third, hull, *, tunings, amplitudes, wavelength_m: float) -> list[dict]:
    """Floquet verdicts of the upright ship of both families on (tuning, A_w): the 3rd-order model's
    (:func:`prctl.stability.ship_floquet.ship_floquet_batch`, radiation at ω_e for every mode) and the hull model's
    (:func:`prctl.stability.hull_floquet.hull_floquet`, Cummins radiation: roll radiates at the frequency it moves
    at), same
    conditions as :func:`large_roll_comparison`. One row per (model, tuning, A_w) with the largest exponent [1/s]
    and, per (model, tuning), the onset amplitude interpolated where the exponent crosses zero on the grid."""
    from prctl.stability.hull_floquet import hull_floquet
    from prctl.stability.ship_floquet import ship_floquet_batch

    tunings = np.asarray(tunings, dtype=float)
    amplitudes = np.sort(np.asarray(amplitudes, dtype=float))
    omega, _, U = _tongue_speeds(hull, tunings, float(wavelength_m))
    conds = [Condition(omega=omega, U=float(u), A_w=float(a), label=f"{t:.3f}/{a:g}")
             for t, u in zip(tunings, U, strict=True) for a in amplitudes]
    expo = {"hull": np.array([r.exponent for r in hull_floquet(hull, conds)]),
            "3rd-order": np.array([r.verdict.exponent for r in ship_floquet_batch(third, conds)])}
    rows = []
    for fam, e in expo.items():
        e = e.reshape(tunings.size, amplitudes.size)
        for i, t in enumerate(tunings):
            onset = float("nan")
            for j in range(amplitudes.size):
                if e[i, j] > 0:
                    da, de = amplitudes[j] - amplitudes[j - 1], e[i, j] - e[i, j - 1]
                    onset = float(amplitudes[j]) if j == 0 else float(amplitudes[j - 1] - da * e[i, j - 1] / de)
                    break
            for j, a in enumerate(amplitudes):
                rows.append({"model": fam, "tuning_hull": float(t), "U_m_s": float(U[i]), "A_w_m": float(a),
                             "exponent_1_s": float(e[i, j]), "unstable": bool(e[i, j] > 0),
                             "onset_A_w_m": onset})
    return rows
