"""Stability charts in the (ω_e/ω_0, A_w) plane: Floquet multipliers and the nonlinear roll amplitude.

How the tuning ratio is varied: either the wave frequency ω at a fixed speed U (``sweep="omega"``) or
the speed U at a fixed wave frequency ω (``sweep="U"``), with ω_e = ω + ω²U/g (head seas) and ω_0 the
model's own roll natural frequency. The condition-dependent coefficients are interpolated in (ω, U)
(:mod:`prctl.model.coefficients`); outside the tables the chart is refused unless ``extrapolate=True``, in which
case the coefficients are clamped to the table edge and every point says so.

Charts are computed row by row (one wave amplitude at a time, all tuning values in one compiled,
multi-threaded call). With ``out`` given, each finished row is appended to a CSV at once, so an
interrupted chart resumes where it stopped and nothing finished is recomputed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from prctl.errors import ConditionError
from prctl.model.third_order import Condition, ShipModel
from prctl.seas.waves import G
from prctl.simulation.simulator import simulate_batch
from prctl.stability.ship_floquet import ship_floquet_batch
from prctl.study_runner import run_tasks

__all__ = ["ChartSpec", "ChartResult", "stability_chart", "amplitude_map", "tuning_to_condition", "boundary"]

KINDS = ("stable", "flip", "fold", "torus")


@dataclass(kw_only=True, frozen=True)
class ChartSpec:
    """The grid of a chart.

    Attributes
    ----------
    sweep : {"omega", "U"}
        Which quantity varies the tuning ratio.
    fixed : float
        The other one: U [m/s] when sweeping ω, ω [rad/s] when sweeping U.
    tuning_min, tuning_max : float or None
        Range of ω_e/ω_0; None = the tabulated range along the sweep.
    n_tuning : int
    A_min, A_max : float
        Wave amplitude range [m].
    n_amp : int
    extrapolate : bool
    """

    sweep: str = "U"
    fixed: float | None = None
    tuning_min: float | None = None
    tuning_max: float | None = None
    n_tuning: int = 100
    A_min: float = 0.0
    A_max: float = 4.0
    n_amp: int = 60
    extrapolate: bool = False

    def resolved(self, model: ShipModel) -> ChartSpec:
        """Validate and fill in defaults (the fixed value and the tabulated tuning range)."""
        if self.sweep not in ("omega", "U"):
            raise ConditionError(f"sweep must be 'omega' or 'U', got {self.sweep!r}")
        for name in ("A_min", "A_max"):
            v = getattr(self, name)
            if not np.isfinite(v) or v < 0:
                raise ConditionError(f"{name} must be a finite non-negative amplitude [m], got {v}")
        if self.A_max < self.A_min:
            raise ConditionError(f"A_max ({self.A_max}) is below A_min ({self.A_min})")
        if self.n_tuning < 2 or self.n_amp < 1:
            raise ConditionError("the grid needs n_tuning >= 2 and n_amp >= 1")
        om0, U0 = model.coefficients.centre
        fixed = self.fixed if self.fixed is not None else (U0 if self.sweep == "omega" else om0)
        if not np.isfinite(fixed) or fixed < 0 or (self.sweep == "U" and fixed <= 0):
            raise ConditionError(f"fixed {'U' if self.sweep == 'omega' else 'omega'} must be positive, got {fixed}")
        r = model.coefficients.range
        w0 = model.roll_natural_frequency()
        if self.sweep == "omega":
            lo, hi = (om + om**2 * fixed / G for om in (r.omega_min, r.omega_max))
        else:
            lo, hi = (fixed + fixed**2 * u / G for u in (r.U_min, r.U_max))
        tmin = lo / w0 if self.tuning_min is None else self.tuning_min
        tmax = hi / w0 if self.tuning_max is None else self.tuning_max
        if not (np.isfinite(tmin) and np.isfinite(tmax)) or tmin <= 0 or tmax <= tmin:
            raise ConditionError(f"tuning range must satisfy 0 < tuning_min < tuning_max, got {tmin}, {tmax}")
        out = ChartSpec(sweep=self.sweep, fixed=float(fixed), tuning_min=float(tmin), tuning_max=float(tmax),
                        n_tuning=int(self.n_tuning), A_min=float(self.A_min),
                        A_max=float(self.A_max), n_amp=int(self.n_amp), extrapolate=bool(self.extrapolate))
        for t in (tmin, tmax):  # the ends of the line map to valid head-sea conditions (monotone in the tuning)
            tuning_to_condition(model, out, t, self.A_min)
        return out

    @property
    def tunings(self) -> np.ndarray:
        return np.linspace(self.tuning_min, self.tuning_max, self.n_tuning)

    @property
    def amplitudes(self) -> np.ndarray:
        return np.linspace(self.A_min, self.A_max, self.n_amp)


def tuning_to_condition(model: ShipModel, spec: ChartSpec, tuning: float, A_w: float, *, phi0: float = 0.0,
                        z0: float = 0.0) -> Condition:
    """The head-sea condition with ω_e = tuning·ω_0 on the chart's sweep line."""
    we = tuning * model.roll_natural_frequency()
    if spec.sweep == "omega":
        U = spec.fixed
        om = we if U == 0 else (-1 + np.sqrt(1 + 4 * U * we / G)) / (2 * U / G)
    else:
        om = spec.fixed
        U = (we - om) * G / om**2
        if U < 0:
            raise ConditionError(
                f"tuning {tuning:.4f} needs omega_e = {we:.4f} rad/s below omega = {om} rad/s: "
                "a negative speed (following seas), which the head-sea model does not cover"
            )
    return Condition(omega=float(om), U=float(U), A_w=float(A_w), phi0=phi0, z0=z0)


@dataclass(kw_only=True, frozen=True)
class ChartResult:
    """A chart: ``values[i_amp, i_tuning]`` and the grid."""

    spec: ChartSpec
    tuning: np.ndarray
    A_w: np.ndarray
    omega: np.ndarray
    U: np.ndarray
    fields: dict
    extrapolated: bool
    quantity: str
    #: the model's data range (its coefficient tables or BEM-derived grid): (ω_min, ω_max) [rad/s], (U_min, U_max) [m/s]
    table_range: tuple = ()

    def field(self, name: str) -> np.ndarray:
        return self.fields[name]

    def to_dataset(self):
        """The chart as an ``xarray.Dataset``: dims (A_w, tuning), coordinates with units, one variable a field."""
        import xarray as xr

        units = {"max_abs_multiplier": "1", "exponent": "1/s", "residual": "SI", "liouville_error": "1",
                 "steady_roll_deg": "deg", "max_roll_deg": "deg"}
        coords = {
            "A_w": ("A_w", np.asarray(self.A_w, float), {"units": "m", "long_name": "wave amplitude"}),
            "tuning": ("tuning", np.asarray(self.tuning, float),
                       {"units": "1", "long_name": "encounter over natural roll frequency omega_e/omega_0"}),
            "omega": ("tuning", np.asarray(self.omega, float), {"units": "rad/s", "long_name": "wave frequency"}),
            "U": ("tuning", np.asarray(self.U, float), {"units": "m/s", "long_name": "ship speed"}),
        }
        data = {}
        for name, v in self.fields.items():
            a = np.asarray(v)
            if a.dtype == bool or name == "extrapolated":
                if a.dtype.kind in "OUS":  # rows resumed from a CSV: "True"/"true"/"1"
                    a = np.isin(np.char.lower(a.astype(str)), ("true", "1"))
                a = a.astype(np.int8)  # NetCDF has no bool: 1 = true
                attrs = {"units": "1", "flag_values": "0, 1", "flag_meanings": "false true"}
            elif a.dtype.kind in "OUS":
                a = a.astype(str)
                attrs = {}
            else:
                a = a.astype(float)
                attrs = {"units": units.get(name, "1")}
            data[name] = (("A_w", "tuning"), a, attrs)
        from dataclasses import asdict

        spec = {k: ("" if v is None else v) for k, v in asdict(self.spec).items()}
        spec = {k: (int(v) if isinstance(v, bool) else v) for k, v in spec.items()}
        return xr.Dataset(data, coords=coords, attrs={"quantity": self.quantity, "extrapolated": int(self.extrapolated),
                                                      **self._range_attrs(), **spec})

    def _range_attrs(self) -> dict:
        if not self.table_range:
            return {}
        (w0, w1), (u0, u1) = self.table_range
        return {"table_range_omega_rad_s": f"{w0:g}-{w1:g}", "table_range_U_m_s": f"{u0:g}-{u1:g}"}

    def to_netcdf(self, path) -> Path:
        """Write :meth:`to_dataset` to NetCDF-4 (h5netcdf engine)."""
        self.to_dataset().to_netcdf(path, engine="h5netcdf")
        return Path(path)


_FLOQ_COLS = ["i_amp", "i_tuning", "tuning", "omega", "U", "A_w", "max_abs_multiplier", "exponent", "kind",
              "residual", "liouville_error", "status", "extrapolated"]
_AMP_COLS = ["i_amp", "i_tuning", "tuning", "omega", "U", "A_w", "steady_roll_deg", "max_roll_deg", "status",
             "extrapolated"]


def _run_rows(model, spec, tag, cols, evaluate, out, resume, progress):
    """Compute the grid row by row (a row of amplitudes is one point of :func:`prctl.study_runner.run_tasks`, run in
    this process: each is one batched evaluation); each row is evaluate(conds) -> list of dicts of the extra
    columns. With ``out``, finished rows are in ``out/<tag>.points.csv`` and a re-run resumes."""
    spec = spec.resolved(model)
    tun, amps = spec.tunings, spec.amplitudes
    conds0 = [tuning_to_condition(model, spec, t, 0.0) for t in tun]
    for c in conds0:  # range policy once, before any work
        model.coefficients.check(c.omega, c.U, extrapolate=spec.extrapolate)

    def row(p, ws=None):  # the result's own status is "result_status" in the file (the engine's is "status")
        conds = [Condition(omega=c.omega, U=c.U, A_w=amps[p["i_amp"]], z0=c.z0, phi0=c.phi0) for c in conds0]
        return [{"i_amp": p["i_amp"], "i_tuning": j, "tuning": tun[j], "omega": c.omega, "U": c.U, "A_w": c.A_w,
                 **{("result_status" if k == "status" else k): x for k, x in v.items()}}
                for j, (c, v) in enumerate(zip(conds, evaluate(conds), strict=True))]

    points = [{"point": i, "i_amp": i} for i in range(spec.n_amp)]
    if out is None:
        rows = []
        for k, p in enumerate(points):
            rows += row(p)
            if progress:
                progress(k + 1, spec.n_amp)
    else:
        meta = {"spec": asdict(spec), "tag": tag, "ship": model.ship,
                "data": model.data.source if model.data is not None else model.coefficients.source}
        rows = run_tasks(row, points, Path(out), f"{tag}.points.csv",
                         [("result_status" if c == "status" else c) for c in cols],
                         meta=meta, scheduler="serial", resume=resume, record_errors=False, progress=progress)
    by_amp: dict[int, list[dict]] = {}
    for r in rows:
        by_amp.setdefault(int(r["i_amp"]), []).append({**r, "status": r["result_status"]})
    return spec, by_amp, conds0


def _assemble(model, spec, rows, conds0, names, quantity, numeric):
    n_a, n_t = spec.n_amp, spec.n_tuning
    fields = {}
    for n in names:
        fields[n] = np.empty((n_a, n_t), dtype=float if n in numeric else object)
    extrap = False
    for i, rec in rows.items():
        for r in rec:
            j = int(r["i_tuning"])
            for n in names:
                fields[n][i, j] = float(r[n]) if n in numeric else r[n]
            extrap |= str(r["extrapolated"]) in ("True", "true", "1")
    return ChartResult(spec=spec, tuning=spec.tunings, A_w=spec.amplitudes, omega=np.array([c.omega for c in conds0]),
                       U=np.array([c.U for c in conds0]), fields=fields, extrapolated=extrap, quantity=quantity,
                       table_range=_table_range(model))


def _table_range(model) -> tuple:
    r = model.coefficients.range
    return ((float(r.omega_min), float(r.omega_max)), (float(r.U_min), float(r.U_max)))


def stability_chart(
    model: ShipModel,
    spec: ChartSpec,
    *,
    out: str | Path | None = None,
    resume: bool = True,
    n_steps: int = 96,
    progress: Callable[[int, int], None] | None = None,
) -> ChartResult:
    """Largest Floquet multiplier over the chart grid (see the module docstring)."""

    def evaluate(conds):
        res = ship_floquet_batch(model, conds, n_steps=n_steps, extrapolate=spec.extrapolate)
        return [{"max_abs_multiplier": r.verdict.max_abs, "exponent": r.verdict.exponent, "kind": r.verdict.kind,
                 "residual": r.residual, "liouville_error": r.liouville_error, "status": r.status,
                 "extrapolated": r.extrapolated} for r in res]

    spec_r, rows, conds0 = _run_rows(model, spec, f"floquet_n{n_steps}", _FLOQ_COLS, evaluate, out, resume, progress)
    return _assemble(model, spec_r, rows, conds0, ["max_abs_multiplier", "exponent", "kind", "residual",
                                            "liouville_error", "status", "extrapolated"], "floquet",
                     {"max_abs_multiplier", "exponent", "residual", "liouville_error"})


def amplitude_map(
    model: ShipModel,
    spec: ChartSpec,
    *,
    out: str | Path | None = None,
    resume: bool = True,
    t_final: float = 1500.0,
    window: float = 300.0,
    phi0: float = np.radians(0.5),
    z0: float = 0.05,
    progress: Callable[[int, int], None] | None = None,
) -> ChartResult:
    """Steady roll amplitude max |φ| over the last ``window`` s of a ``t_final`` s RK4 (h = 1 s) run from
    φ0 (default 0.5°) and z0 (default 0.05 m, as Table 7), over the chart grid: the nonlinear
    counterpart of the Floquet chart (the paper's Figure 24 generalised)."""

    def evaluate(conds):
        conds = [Condition(omega=c.omega, U=c.U, A_w=c.A_w, phi0=phi0, z0=z0) for c in conds]
        res = simulate_batch(model, conds, t_final=t_final, h=1.0, extrapolate=spec.extrapolate)
        return [{"steady_roll_deg": float(np.degrees(r.max_abs("phi", r.time[-1] - window))),
                 "max_roll_deg": float(np.degrees(r.max_abs("phi"))), "status": r.status,
                 "extrapolated": r.extrapolated} for r in res]

    tag = f"amplitude_T{t_final:g}_w{window:g}_phi{phi0:.6g}_z{z0:g}"
    spec_r, rows, conds0 = _run_rows(model, spec, tag, _AMP_COLS, evaluate, out, resume, progress)
    return _assemble(model, spec_r, rows, conds0, ["steady_roll_deg", "max_roll_deg", "status", "extrapolated"],
                     "amplitude", {"steady_roll_deg", "max_roll_deg"})


def boundary(chart: ChartResult, level: float = 1.0) -> list[dict]:
    """For each tuning, the wave amplitudes where max |μ| crosses ``level`` (linear interpolation in A_w)."""
    F = chart.field("max_abs_multiplier")
    out = []
    for j, t in enumerate(chart.tuning):
        col = F[:, j] - level
        for i in range(len(col) - 1):
            if np.sign(col[i]) != np.sign(col[i + 1]) and np.isfinite(col[i]) and np.isfinite(col[i + 1]):
                a0, a1 = chart.A_w[i], chart.A_w[i + 1]
                A = a0 + (a1 - a0) * col[i] / (col[i] - col[i + 1])
                out.append({"tuning": float(t), "A_w": float(A), "edge": "onset" if col[i + 1] > 0 else "restabilised"})
    return out
