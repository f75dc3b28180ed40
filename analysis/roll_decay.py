"""Roll damping from a measured free roll-decay record (``prctl roll-decay``).

A user who brings a ship measures its roll damping in a free decay (heel, release, record the roll) instead of
taking Ikeda's estimate. This module reads such a record, finds its extrema, and fits the equivalent linear
damping ratio per half-cycle against the mean amplitude (the Froude extinction analysis):

* peaks: the record is split into half-cycles (lobes of one sign, with hysteresis), and the extremum of each lobe
  is the vertex of a least-squares parabola in time through the samples within ``0.05 T`` of the largest sample
  (at least three: three-point parabolic interpolation on a coarse record; a smoothing fit on a dense, noisy one);
* natural period T = 2 (t_last - t_first) / (N - 1) from the N peaks, ω_d = 2π / T;
* per half-cycle n: δ_n = ln(|φ_n| / |φ_{n+1}|), the linear system's exact relation δ = π ζ / sqrt(1 - ζ²) inverted,
  ζ_n = δ_n / sqrt(π² + δ_n²), at the mean amplitude φ_m = (|φ_n| + |φ_{n+1}|) / 2;
* the fit ζ_eq(φ_a) = a + b φ_a (φ_a in rad), weighted least squares with weights 1 / (1/φ_n² + 1/φ_{n+1}²), the
  inverse variance of δ_n for a constant absolute error of the peaks (small, noisy peaks count less). The standard
  errors treat the half-cycles as independent; adjacent ones share a peak (anti-correlated errors), so they are
  conservative (about 3x the scatter over noise seeds in tests/test_roll_decay.py).

For I φ̈ + B1 φ̇ + B2 |φ̇| φ̇ + C φ = 0 the energy dissipated per cycle of φ = φ_a cos ωt equals that of a linear
damper B_eq = B1 + (8 / (3π)) ω φ_a B2, and ζ_eq = B_eq / (2 sqrt(C I)) (Himeno 1981, "Prediction of ship roll damping
- state of the art", Univ. of Michigan NAME report 239; ITTC Recommended Procedure 7.5-02-07-04.5 "Numerical
estimation of roll damping" (2011), section 3: equivalent linear damping and decay coefficients). Hence

    B1 = 2 a sqrt(C I)  [N m s],        B2 = 3π sqrt(C I) b / (4 ω_d)  [N m s²]

with I = I_x + A44 the total roll inertia and C = m g GM the restoring. A decay measures the *total* damping; the
ship.toml's ``B44_viscous`` is the part beside the BEM radiation damping (:meth:`prctl.hull.ship.HullShip.
roll_damping`), so with a hull ship the radiation B44(ω_0) is subtracted. SI (rad, s) inside; degrees only in
the record, the tables and the printed range, each with the unit in its name.

Accuracy (tests/test_roll_decay.py, records integrated with rtol 1e-10): the energy balance is first order in the
damping; its bias grows with the quadratic part. For an S175-like decay from 20° (I = 2.9e9 kg m², C = 2.38e8 N m/rad,
B1 = 5e6 N m s, B2 = 3e8 N m s², ζ_eq 0.003-0.018) B1 and B2 are recovered within 0.05 %; with B2 = 1e9 (ζ_eq up to
0.05) within 1 % (B1) and 0.2 % (B2); with B2 = 3e9 (ζ_eq up to 0.09) B1 is 11 % high, B2 1 % low: the intercept B1
is a small difference, extrapolated, when the quadratic part dominates. Limitations: the record must oscillate about
the upright (remove a static heel or sensor offset first); the decay is analysed from its largest peak on (crop
a disturbed release or forced cycles before it); ship.toml's B44 and B44q are speed-independent, so the decay should
be at the speed of interest.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from prctl._runtime.formats import save_figure, write_csv
from prctl.errors import DataError, PrctlError

__all__ = ["DecayRecord", "RollDecayResult", "read_decay_record", "find_decay_peaks", "analyse_roll_decay",
           "ship_roll_properties", "run_roll_decay", "write_roll_decay", "plot_roll_decay", "G_M_S2",
           "DEFAULT_MIN_AMPLITUDE_DEG"]

#: gravity of C = m g GM when the restoring is given as mass and GM [m/s²]
G_M_S2 = 9.81
#: peaks below this |roll| end the analysed decay (noise and Coulomb-like effects dominate small amplitudes) [deg]
DEFAULT_MIN_AMPLITUDE_DEG = 1.0
#: half-width of the parabola fitted around each extremum, as a fraction of the period
_PEAK_WINDOW_PERIODS = 0.05


@dataclass(frozen=True)
class DecayRecord:
    """A roll-decay record: time [s] (strictly increasing) and roll [rad]."""

    time_s: np.ndarray
    roll_rad: np.ndarray
    source: str = ""


@dataclass(frozen=True)
class RollDecayResult:
    """The analysis of one decay (SI; the few ``_deg`` fields are for people).

    ``peak_*`` has one entry per peak, ``half_cycle_*`` one per pair of consecutive peaks. ``zeta_linear`` (a) and
    ``zeta_quadratic_per_rad`` (b) are the fit ζ_eq(φ_a) = a + b φ_a; the dimensional ``B44_*`` are None unless the
    restoring C (and the inertia I, or the record's period) were given.
    """

    period_s: float
    omega_d_rad_s: float
    omega_n_rad_s: float
    peak_time_s: np.ndarray
    peak_roll_rad: np.ndarray
    half_cycle_amplitude_rad: np.ndarray
    half_cycle_log_decrement: np.ndarray
    half_cycle_zeta: np.ndarray
    zeta_linear: float
    zeta_linear_se: float | None
    zeta_quadratic_per_rad: float
    zeta_quadratic_per_rad_se: float | None
    r_squared: float | None
    amplitude_range_deg: tuple[float, float]
    inertia_kg_m2: float | None = None
    inertia_source: str | None = None
    C44_N_m_rad: float | None = None
    B44_linear_N_m_s: float | None = None
    B44_linear_N_m_s_se: float | None = None
    B44_quadratic_N_m_s2: float | None = None
    B44_quadratic_N_m_s2_se: float | None = None
    B44_radiation_N_m_s: float | None = None
    B44_viscous_N_m_s: float | None = None
    ship_toml: str | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)
    warnings: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict:
        """Everything as JSON-ready values (arrays as lists)."""
        d = asdict(self)
        for k, v in d.items():
            if isinstance(v, np.ndarray):
                d[k] = [float(x) for x in v]
            elif isinstance(v, tuple):
                d[k] = list(v)
        lo, hi = self.amplitude_range_deg
        d["valid_for"] = f"valid for roll amplitudes {lo:.1f}-{hi:.1f} deg"
        return d


# ---------------------------------------------------------------------------------------------- reading
def read_decay_record(path: str | Path) -> DecayRecord:
    """Read a CSV with a header row and the columns ``time_s`` and ``roll_deg`` (others ignored).

    Raises
    ------
    DataError
        Missing file or columns, a cell that is not a finite number, times not strictly increasing, fewer than
        three samples.
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such file")
    try:
        with path.open(newline="") as fh:
            rd = csv.reader(fh)
            header = [h.strip() for h in next(rd, [])]
            rows = [r for r in rd if any(c.strip() for c in r)]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise DataError(f"{path}: cannot read ({exc})") from None
    missing = [c for c in ("time_s", "roll_deg") if c not in header]
    if missing:
        raise DataError(f"{path}: the header row needs the columns time_s and roll_deg; missing "
                        f"{', '.join(missing)} (found: {', '.join(header) or 'nothing'})")
    if len(rows) < 3:
        raise DataError(f"{path}: needs at least three samples, got {len(rows)}")
    data = {}
    for name in ("time_s", "roll_deg"):
        j = header.index(name)
        vals = np.empty(len(rows))
        for i, r in enumerate(rows):
            try:
                vals[i] = float(r[j])
            except (IndexError, ValueError):
                raise DataError(f"{path}: line {i + 2}: {name} is missing or not a number") from None
            if not math.isfinite(vals[i]):
                raise DataError(f"{path}: line {i + 2}: {name} is {r[j].strip()} (NaN or infinite values are not "
                                "accepted)")
        data[name] = vals
    t = data["time_s"]
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.flatnonzero(dt <= 0)[0])
        raise DataError(f"{path}: times must increase strictly (line {i + 3}: {t[i + 1]:g} s after {t[i]:g} s)")
    return DecayRecord(t, np.radians(data["roll_deg"]), str(path))


# ---------------------------------------------------------------------------------------------- peaks
def _lobes(phi: np.ndarray, band: float) -> list[tuple[int, int, int]]:
    """Half-cycles as (sign, first, last) sample index: a lobe starts when φ passes beyond ±band and ends when it
    passes beyond the opposite band (hysteresis: noise about zero makes no lobe)."""
    out, sign, start = [], 0, 0
    for i in np.flatnonzero(np.abs(phi) > band):
        s = 1 if phi[i] > 0 else -1
        if s != sign:
            if sign != 0:
                out.append((sign, start, int(i) - 1))
            sign, start = s, int(i)
    if sign != 0:
        out.append((sign, start, phi.size - 1))
    return out


def _vertex(t: np.ndarray, phi: np.ndarray, k: int, half_width_s: float) -> tuple[float, float] | None:
    """The extremum near sample ``k``: vertex of the least-squares parabola through the samples within
    ``half_width_s`` of t[k] (at least k-1..k+1); None if the window leaves the record or has no vertex inside."""
    lo = int(np.searchsorted(t, t[k] - half_width_s, side="left"))
    hi = int(np.searchsorted(t, t[k] + half_width_s, side="right")) - 1
    lo, hi = min(lo, k - 1), max(hi, k + 1)
    if lo < 0 or hi >= t.size:
        return None
    tt = t[lo:hi + 1] - t[k]
    c2, c1, c0 = np.polyfit(tt, phi[lo:hi + 1], 2)
    if c2 == 0:
        return None
    tv = -c1 / (2 * c2)
    if not (tt[0] <= tv <= tt[-1]):
        return None
    return float(t[k] + tv), float(c0 - c1 * c1 / (4 * c2))


def find_decay_peaks(time_s, roll_rad, *, min_amplitude_rad: float = math.radians(DEFAULT_MIN_AMPLITUDE_DEG)
                     ) -> tuple[np.ndarray, np.ndarray]:
    """The extrema of both signs of a decay, from the largest one to the last one above ``min_amplitude_rad``.

    Each half-cycle's extremum is refined by a local parabola (see the module docstring); an extremum at the
    record's edge (e.g. the release at t = 0) is dropped. Returns (times [s], roll [rad]) of consecutive,
    alternating peaks.
    """
    t, phi = np.asarray(time_s, dtype=float), np.asarray(roll_rad, dtype=float)
    lobes = _lobes(phi, 0.5 * min_amplitude_rad)
    raw = [int(a + np.argmax(s * phi[a:b + 1])) for s, a, b in lobes]
    if len(raw) >= 2:
        T_est = 2 * (t[raw[-1]] - t[raw[0]]) / (len(raw) - 1)
    else:
        T_est = 0.0
    peaks = []
    for k in raw:
        v = _vertex(t, phi, k, _PEAK_WINDOW_PERIODS * T_est)
        peaks.append(v)
    # keep the longest run of valid peaks starting at the largest one
    amps = [abs(p[1]) if p is not None else -1.0 for p in peaks]
    if not peaks or max(amps) < min_amplitude_rad:
        return np.empty(0), np.empty(0)
    i0 = int(np.argmax(amps))
    sel = []
    for p in peaks[i0:]:
        if p is None or abs(p[1]) < min_amplitude_rad:
            break
        sel.append(p)
    return np.array([p[0] for p in sel]), np.array([p[1] for p in sel])


# ---------------------------------------------------------------------------------------------- analysis
def _weighted_line(x: np.ndarray, y: np.ndarray, w: np.ndarray):
    """Weighted least squares y = a + b x: (a, b, se_a, se_b, R²); the errors from the weighted residuals (None
    without degrees of freedom)."""
    A = np.column_stack([np.ones_like(x), x])
    sw = np.sqrt(w)
    coef, *_ = np.linalg.lstsq(A * sw[:, None], y * sw, rcond=None)
    a, b = float(coef[0]), float(coef[1])
    r = y - A @ coef
    dof = x.size - 2
    ybar = np.sum(w * y) / np.sum(w)
    ss_tot = float(np.sum(w * (y - ybar) ** 2))
    r2 = None if dof < 1 or ss_tot == 0 else 1.0 - float(np.sum(w * r * r)) / ss_tot
    if dof < 1:
        return a, b, None, None, r2
    s2 = float(np.sum(w * r * r)) / dof
    cov = s2 * np.linalg.inv((A * w[:, None]).T @ A)
    return a, b, float(np.sqrt(cov[0, 0])), float(np.sqrt(cov[1, 1])), r2


def analyse_roll_decay(record: DecayRecord, *, C44_N_m_rad: float | None = None, inertia_kg_m2: float | None = None,
                       B44_radiation_N_m_s: float | None = None, min_amplitude_deg: float = DEFAULT_MIN_AMPLITUDE_DEG,
                       ship: str | None = None) -> RollDecayResult:
    """Fit ζ_eq(φ_a) = a + b φ_a to a decay; with the restoring ``C44_N_m_rad`` also B1, B2 and the ship.toml lines.

    Parameters
    ----------
    record : DecayRecord
        The measured roll (about the upright equilibrium: a static heel must be removed first).
    C44_N_m_rad : float, optional
        Roll restoring C = m g GM [N m/rad]. Without it only the non-dimensional a, b are returned.
    inertia_kg_m2 : float, optional
        Total roll inertia I = I_x + A44 [kg m²]; default (with C): I = C / ω_n² from the record's period.
    B44_radiation_N_m_s : float, optional
        Radiation damping at the natural frequency (a hull ship's BEM), subtracted for ship.toml's B44_viscous.
    min_amplitude_deg : float
        Peaks below this end the analysed decay.
    ship : str, optional
        Name for the notes and the ship.toml source line.

    Raises
    ------
    DataError
        Fewer than three peaks above ``min_amplitude_deg``.
    """
    if not (math.isfinite(min_amplitude_deg) and min_amplitude_deg > 0):
        raise PrctlError(f"min_amplitude_deg must be positive, got {min_amplitude_deg!r}")
    for name, v in (("C44_N_m_rad", C44_N_m_rad), ("inertia_kg_m2", inertia_kg_m2)):
        if v is not None and not (math.isfinite(v) and v > 0):
            raise PrctlError(f"{name} must be a positive number, got {v!r}")
    if inertia_kg_m2 is not None and C44_N_m_rad is None:
        raise PrctlError("the inertia alone gives no damping: give the restoring C (mass and GM) too")
    src = record.source or "the record"
    tp, pp = find_decay_peaks(record.time_s, record.roll_rad, min_amplitude_rad=math.radians(min_amplitude_deg))
    if tp.size < 3:
        raise DataError(f"{src}: {tp.size} peak{'s' if tp.size != 1 else ''} of at least {min_amplitude_deg:g} deg "
                        "found (excluding one at the record's edge); the decay analysis needs at least 3 "
                        "(a longer record, or a smaller --min-amplitude-deg)")
    n = tp.size
    T = 2.0 * float(tp[-1] - tp[0]) / (n - 1)
    wd = 2 * math.pi / T
    amp = np.abs(pp)
    delta = np.log(amp[:-1] / amp[1:])  # every peak is at least min_amplitude_deg
    zeta = delta / np.sqrt(math.pi ** 2 + delta ** 2)
    phim = 0.5 * (amp[:-1] + amp[1:])
    w = 1.0 / (1.0 / amp[:-1] ** 2 + 1.0 / amp[1:] ** 2)
    w = w / np.max(w)
    a, b, sa, sb, r2 = _weighted_line(phim, zeta, w)
    # natural frequency of the equivalent linear system at the smallest amplitudes
    z0 = min(max(a, 0.0), 0.99)
    wn = wd / math.sqrt(1.0 - z0 * z0)
    lo_deg, hi_deg = float(np.degrees(phim.min())), float(np.degrees(phim.max()))
    notes = [f"fit over {n - 1} half-cycles, mean amplitudes {lo_deg:.2f}-{hi_deg:.2f} deg; valid for roll "
             f"amplitudes {lo_deg:.1f}-{hi_deg:.1f} deg (extrapolation outside is the user's risk)",
             "zeta per half-cycle from the linear system's exact log-decrement relation; B_eq = B1 + 8/(3 pi) "
             "omega phi_a B2 (energy balance, Himeno 1981; ITTC 7.5-02-07-04.5)"]
    if sa is None:
        notes.append("3 peaks: the two-parameter fit is exact, no standard errors")
    kw: dict = {}
    warnings: list[str] = []
    if C44_N_m_rad is None:
        notes.append("dimensional B44 needs the restoring C = m g GM and the inertia I = I_x + A44: give --mass-kg "
                     "and --gm-m (and --inertia-kg-m2), or --ship")
    else:
        C = float(C44_N_m_rad)
        if inertia_kg_m2 is None:
            I, I_src = C / wn ** 2, "C / omega_n^2 from the record's natural period"
        else:
            I, I_src = float(inertia_kg_m2), "given"
            w0 = math.sqrt(C / I)
            if abs(w0 / wn - 1) > 0.05:
                warnings.append(f"sqrt(C/I) = {w0:.4f} rad/s differs from the record's natural frequency {wn:.4f} "
                                f"rad/s by {100 * (w0 / wn - 1):+.1f} %: check I (with added inertia A44) and C")
        crit = 2.0 * math.sqrt(C * I)
        B1, B2 = a * crit, 3 * math.pi * crit * b / (8 * wd)
        kw = {"inertia_kg_m2": I, "inertia_source": I_src, "C44_N_m_rad": C, "B44_linear_N_m_s": B1,
              "B44_linear_N_m_s_se": None if sa is None else sa * crit,
              "B44_quadratic_N_m_s2": B2,
              "B44_quadratic_N_m_s2_se": None if sb is None else 3 * math.pi * crit * sb / (8 * wd)}
        rad = B44_radiation_N_m_s
        visc = B1 - rad if rad is not None else B1
        kw.update(B44_radiation_N_m_s=rad, B44_viscous_N_m_s=visc)
        neg_q = b * phim.max() < -0.02 * abs(a) and (sb is None or b < -2 * sb)  # beyond noise and 2 % of ζ
        if neg_q or visc < 0:
            warnings.append("a negative damping coefficient: prctl's hull model refuses it; check the record "
                            "(offset, noise, too few cycles)")
        kw["ship_toml"] = _ship_toml(src, T, lo_deg, hi_deg, visc, B2, B1, rad, ship)
    return RollDecayResult(period_s=T, omega_d_rad_s=wd, omega_n_rad_s=wn, peak_time_s=tp, peak_roll_rad=pp,
                           half_cycle_amplitude_rad=phim, half_cycle_log_decrement=delta, half_cycle_zeta=zeta,
                           zeta_linear=a, zeta_linear_se=sa, zeta_quadratic_per_rad=b, zeta_quadratic_per_rad_se=sb,
                           r_squared=r2, amplitude_range_deg=(lo_deg, hi_deg), notes=tuple(notes),
                           warnings=tuple(warnings), **kw)


def _ship_toml(src, T, lo, hi, visc, B2, B1, rad, ship) -> str:
    name = Path(src).name
    if rad is None:
        c = ("the decay's total linear damping; subtract the BEM radiation B44 at omega_0 (prctl ship info "
             "--ship NAME: roll_damping.B44_radiation) for the viscous part")
    else:
        c = f"total {B1:.4g} minus the BEM radiation {rad:.4g} at omega_0"
    of = f" of {ship}" if ship else ""
    return "\n".join([
        f"# in [hydrodynamics]{of} (replaces roll_damping = \"ikeda\"); valid for roll amplitudes "
        f"{lo:.1f}-{hi:.1f} deg",
        'roll_damping = "values"',
        f'roll_damping_source = "roll decay {name} (prctl roll-decay): T = {T:.3f} s, fit over {lo:.1f}-{hi:.1f} deg"',
        f"B44_viscous = {visc:.6g}  # N m s: {c}",
        f"B44q = {B2:.6g}  # N m s^2",
    ])


def ship_roll_properties(ship: str) -> dict:
    """I = I_x + A44(ω_0), C44 and the radiation B44(ω_0) of a hull ship (BEM at its undamped natural frequency,
    as :meth:`~prctl.hull.ship.HullShip.natural_frequencies`)."""
    from prctl.hull.ship import HullShip
    from prctl.model.ships import load_ship

    s = load_ship(ship)
    if s.kind != "hull" or s.hydrodynamics.get("source") != "bem":
        raise PrctlError(f"--ship {ship}: roll_damping = \"values\" applies to a hull ship whose hydrodynamics come "
                         "from the BEM; for this ship give --mass-kg, --gm-m and --inertia-kg-m2")
    h = HullShip(s)
    b, lo, c = h.bem(), h.loading, h.restoring()
    w0 = h.natural_frequencies()["roll"]
    A44 = float(np.interp(w0, b["omega"], b["A"][:, 1, 1]))
    return {"ship": s.name, "omega_0_rad_s": w0, "I_x_kg_m2": float(lo.I_x), "A44_kg_m2": A44,
            "inertia_kg_m2": float(lo.I_x) + A44, "C44_N_m_rad": float(c["K_ph"]),
            "B44_radiation_N_m_s": float(np.interp(w0, b["omega"], b["B"][:, 1, 1]))}


# ---------------------------------------------------------------------------------------------- outputs
def run_roll_decay(record: DecayRecord, out: Path, *, figure: bool = True, ship_properties: dict | None = None,
                   **kw) -> RollDecayResult:
    """:func:`analyse_roll_decay` (with I, C and the radiation B44 of ``ship_properties``, from
    :func:`ship_roll_properties`, if given) and :func:`write_roll_decay` into ``out``."""
    if ship_properties is not None:
        kw.update(C44_N_m_rad=ship_properties["C44_N_m_rad"], inertia_kg_m2=ship_properties["inertia_kg_m2"],
                  B44_radiation_N_m_s=ship_properties["B44_radiation_N_m_s"], ship=ship_properties["ship"])
    res = analyse_roll_decay(record, **kw)
    write_roll_decay(record, res, out, figure=figure, ship_properties=ship_properties)
    return res


def write_roll_decay(record: DecayRecord, res: RollDecayResult, out: Path, *, figure: bool = True,
                     ship_properties: dict | None = None, formats: tuple = ("png",)) -> None:
    """peaks.csv (header row first), roll_decay.json (everything, the ship.toml lines, the valid amplitude range)
    and roll_decay.png (the record with its peaks; ζ per half-cycle against the mean amplitude, with the fit; in
    each of ``formats``: png, svg, pdf)."""
    out = Path(out)
    rows = []
    for i in range(res.peak_time_s.size):
        r = {"peak": i, "time_s": float(res.peak_time_s[i]), "roll_deg": float(np.degrees(res.peak_roll_rad[i]))}
        if i < res.half_cycle_zeta.size:
            r.update(mean_amplitude_deg=float(np.degrees(res.half_cycle_amplitude_rad[i])),
                     log_decrement=float(res.half_cycle_log_decrement[i]), zeta=float(res.half_cycle_zeta[i]))
        rows.append(r)
    write_csv(out / "peaks.csv", rows, ["peak", "time_s", "roll_deg", "mean_amplitude_deg", "log_decrement", "zeta"],
              float_fmt=".8g")
    d = res.to_dict()
    d = {"input": record.source, "samples": int(record.time_s.size), **d,
         "ship_properties": ship_properties,
         "columns_of_peaks_csv": "peak, time_s, roll_deg of each extremum; mean_amplitude_deg, log_decrement, zeta "
                                 "of the half-cycle from it to the next"}
    (out / "roll_decay.json").write_text(json.dumps(d, indent=2))
    if figure:
        plot_roll_decay(record, res, out / "roll_decay.png", formats=formats)


def plot_roll_decay(record: DecayRecord, res: RollDecayResult, path: Path, *, formats=None) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 7))
    a1, a2 = fig.subplots(2, 1)
    a1.plot(record.time_s, np.degrees(record.roll_rad), lw=0.7, color="k", label="record")
    a1.plot(res.peak_time_s, np.degrees(res.peak_roll_rad), "o", ms=3, color="tab:red", label="peaks")
    a1.set_xlabel("time [s]")
    a1.set_ylabel("roll [deg]")
    a1.legend(fontsize=8)
    x = np.degrees(res.half_cycle_amplitude_rad)
    a2.plot(x, res.half_cycle_zeta, "o", ms=4, label="per half-cycle")
    xs = np.linspace(0.0, x.max() * 1.05, 50)
    a2.plot(xs, res.zeta_linear + res.zeta_quadratic_per_rad * np.radians(xs), color="tab:red",
            label=f"fit: {res.zeta_linear:.4g} + {res.zeta_quadratic_per_rad:.4g} phi_a [rad]")
    a2.axvspan(*res.amplitude_range_deg, color="0.9", zorder=0, label="data range")
    a2.set_xlabel("mean amplitude of the half-cycle [deg]")
    a2.set_ylabel("equivalent damping ratio zeta")
    a2.legend(fontsize=8)
    title = f"roll decay: T = {res.period_s:.3f} s"
    if res.B44_linear_N_m_s is not None:
        title += f", B44 = {res.B44_linear_N_m_s:.3g} N m s, B44q = {res.B44_quadratic_N_m_s2:.3g} N m s^2"
    a1.set_title(title, fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, formats=formats, dpi=100)
