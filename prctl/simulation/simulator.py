"""Simulation of the container-ship model: the paper's fixed-step RK4 and an adaptive integrator (CVODES).

Both return :class:`SimulationResult`. A run whose roll exceeds the capsize threshold, or whose state
stops being finite, ends there with ``status`` ``"capsized"`` or ``"diverged"`` and the time of the event;
what was computed up to that time is kept.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import casadi as ca
import numpy as np

from prctl._runtime.formats import write_csv
from prctl._runtime.threads import batch_threads
from prctl.errors import ConditionError
from prctl.model.third_order import N_INPUTS, N_STATES, STATE_LABELS, STATE_UNITS, Condition, ShipModel
from prctl.simulation.integrators import CVODES, FAST_FLAGS, RK4, integrator, jit_function, symbol_type

__all__ = ["SimulationResult", "simulate", "simulate_batch", "METHODS", "step_count", "truncate_at_failure",
           "rk4_batch", "result_labels"]

METHODS = ("rk4", "cvodes")
#: status of a simulation
SimStatus = Literal["ok", "capsized", "diverged", "failed"]

_CHUNK = 100.0  # [s] adaptive runs are integrated in chunks so that a failure keeps what was computed


@dataclass(kw_only=True, frozen=True)
class SimulationResult:
    """Time series of one simulation.

    Attributes
    ----------
    time : numpy.ndarray
        Times [s], shape (n,).
    states : numpy.ndarray
        Shape (n, 7), columns :attr:`labels` in SI units (:attr:`units`).
    status : str
        ``"ok"``, ``"capsized"`` (|φ| exceeded the threshold), ``"diverged"`` (non-finite state) or
        ``"failed"`` (the adaptive integrator gave up).
    message : str
        Human-readable account of the status.
    t_event : float or None
        Time of the capsize / divergence / failure [s].
    method : str
        ``"rk4"`` or ``"cvodes"``.
    condition : Condition
    extrapolated : bool
        True if the coefficients were clamped outside the tabulated range.
    """

    time: np.ndarray
    states: np.ndarray
    status: SimStatus
    message: str
    t_event: float | None
    method: str
    condition: Condition
    extrapolated: bool
    labels: tuple[str, ...] = STATE_LABELS
    units: tuple[str, ...] = STATE_UNITS

    def state(self, label: str) -> np.ndarray:
        """One state's time series in SI units, e.g. ``res.state("phi")`` [rad]."""
        if label not in self.labels:
            raise KeyError(f"no state {label!r}; states are {', '.join(self.labels)}")
        return self.states[:, self.labels.index(label)]

    @property
    def phi(self) -> np.ndarray:
        """Roll angle [rad]."""
        return self.state("phi")

    @property
    def theta(self) -> np.ndarray:
        """Pitch angle [rad]."""
        return self.state("theta")

    @property
    def z(self) -> np.ndarray:
        """Heave [m]."""
        return self.state("z")

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def max_abs(self, label: str, t_from: float = 0.0) -> float:
        """max |x| of one state over t >= t_from (SI units)."""
        sel = self.time >= t_from
        v = self.states[sel, self.labels.index(label)]
        return float(np.max(np.abs(v))) if v.size else float("nan")

    def to_csv(self, path: str | Path) -> None:
        """Write the time series: header line only (metadata go to the caller's sidecar JSON), units in the
        column names: ``time_s, z_m, phi_deg, theta_deg, z_dot_m_s, phi_dot_rad_s, theta_dot_rad_s, psi_rad``
        (roll and pitch in degrees at this edge, everything else SI)."""
        cols = ["time_s", "z_m", "phi_deg", "theta_deg", "z_dot_m_s", "phi_dot_rad_s", "theta_dot_rad_s", "psi_rad"]
        fmt = {"time_s": ".6g", "z_m": ".9g", "phi_deg": ".9g", "theta_deg": ".9g"} | dict.fromkeys(cols[4:], ".12g")
        X = np.column_stack([self.time, self.states[:, 0], np.degrees(self.states[:, 1:3]), self.states[:, 3:7]])
        write_csv(path, [dict(zip(cols, map(float, row), strict=True)) for row in X], cols, float_fmt=fmt)


def step_count(t_final: float, h: float) -> int:
    """The number of fixed steps h [s] in t_final [s] (an error unless both are positive and h divides t_final)."""
    if not (np.isfinite(t_final) and np.isfinite(h)) or t_final <= 0 or h <= 0:
        raise ConditionError(f"t_final and h must be positive and finite, got t_final={t_final}, h={h}")
    n = int(round(t_final / h))
    if abs(n * h - t_final) > 1e-9 * max(1.0, t_final):
        raise ConditionError(f"t_final={t_final} s is not a whole number of steps h={h} s")
    return n


def truncate_at_failure(time, X, capsize_rad):
    """Cut a trajectory at the first capsize / non-finite state. Returns (time, X, status, msg, t_event)."""
    finite = np.all(np.isfinite(X), axis=1)
    over = np.abs(np.where(finite, X[:, 1], 0.0)) > capsize_rad
    bad_nan = np.flatnonzero(~finite)
    bad_cap = np.flatnonzero(over)
    k_nan = bad_nan[0] if bad_nan.size else None
    k_cap = bad_cap[0] if bad_cap.size else None
    if k_cap is not None and (k_nan is None or k_cap <= k_nan):
        t = float(time[k_cap])
        msg = f"roll exceeded the capsize threshold {np.degrees(capsize_rad):.1f} deg at t = {t:g} s"
        return time[: k_cap + 1], X[: k_cap + 1], "capsized", msg, t
    if k_nan is not None:
        t = float(time[k_nan])
        msg = f"state became non-finite at t = {t:g} s (the integration diverged)"
        return time[:k_nan], X[:k_nan], "diverged", msg, t
    return time, X, "ok", "completed", None


class _RK4Batch:
    """RK4 trajectories of n steps for many cases in one CasADi call, no Python loop over steps.

    The step is an SX function; ``mapaccum`` runs it over the steps and ``map`` over the cases
    (:func:`prctl._runtime.threads.batch_threads` threads). Where a C compiler works, the whole batch function is
    JIT-compiled with :data:`~prctl.simulation.integrators.FAST_FLAGS` (``flags``).
    """

    flags = FAST_FLAGS

    def __init__(self, model: ShipModel, h: float, n_steps: int, compiled: bool = True, f: ca.Function | None = None,
                 method=None):
        f = model.f if f is None else f
        step = (method or RK4()).step(f, h)
        nx = f.size1_in(0)
        self.nx = nx
        sym = symbol_type(f)
        x = sym.sym("x", nx)
        p = sym.sym("p", f.size1_in(2))
        step_p = ca.Function("step_p", [x, p], [step(x, ca.DM.zeros(N_INPUTS), p)])
        acc = step_p.mapaccum("acc", n_steps, [0], [0])  # x accumulates, p is the same each step
        X0 = ca.MX.sym("X0", nx)
        P = ca.MX.sym("P", p.numel())
        self.traj = ca.Function("traj", [X0, P], [acc(X0, ca.repmat(P, 1, n_steps))])
        self.n_p = p.numel()
        self.compiled = compiled
        self._mapped: dict[tuple[int, int], ca.Function] = {}
        self._one: ca.Function | None = None

    def __call__(self, X0: np.ndarray, P: np.ndarray) -> np.ndarray:
        n = X0.shape[1]
        nt = batch_threads()
        if (n, nt) not in self._mapped:
            # one case's trajectory is compiled once, and mapped over any number of cases (threads): a batch of a
            # new size does not compile again (the same C per case, so the same numbers)
            if self._one is None:
                X1, P1 = ca.MX.sym("X1", self.nx), ca.MX.sym("P1", self.n_p)
                self._one = jit_function("rk4_batch", [X1, P1], [self.traj(X1, P1)], compiled=self.compiled,
                                         flags=self.flags)
            one = self._one
            self._mapped[n, nt] = one.map(n, "thread", nt) if n > 1 and nt > 1 else (one.map(n) if n > 1 else one)
        return np.array(self._mapped[n, nt](X0, P))


def rk4_batch(model: ShipModel, h: float, n_steps: int, compiled: bool = True, f: ca.Function | None = None,
              key_extra=(), method=None) -> _RK4Batch:
    """The batched fixed-step trajectories of ``model`` (or of its function ``f``) over ``n_steps`` steps of ``h``
    [s] by RK4 (or the fixed-step integrator ``method``), built once per model and settings (memoised in
    ``model.functions``)."""
    key = ("rk4", float(h), n_steps, compiled, *key_extra) if method is None or method == RK4() else (
        "fixed-step", method, float(h), n_steps, compiled, *key_extra)
    return model.functions.get(key, lambda: _RK4Batch(model, h, n_steps, compiled, f, method))


def _cvodes(model: ShipModel, h: float, n_out: int, rtol: float, atol: float) -> ca.Function:
    key = ("cvodes", float(h), n_out, rtol, atol)

    def build():
        sym = symbol_type(model.f)
        x = sym.sym("x", model.n_states)
        up = sym.sym("up", N_INPUTS + model.f.size1_in(2))
        ode = model.f(x, up[:N_INPUTS], up[N_INPUTS:])
        grid = np.arange(1, n_out + 1) * h
        return ca.integrator(
            "cv", "cvodes", {"x": x, "p": up, "ode": ode}, 0.0, grid,
            {"abstol": atol, "reltol": rtol, "max_num_steps": 100000},
        )

    return model.functions.get(key, build)


def _x0(model, cond: Condition, x0) -> np.ndarray:
    n = getattr(model, "n_states", N_STATES)
    if x0 is None:
        return np.asarray(model.initial_state(cond), dtype=float)
    x0 = np.asarray(x0, dtype=float).ravel()
    if x0.size in (6, 7) and n > x0.size:  # the physical states; the rest (phase, internal states) from rest
        x0 = np.concatenate([x0, np.zeros(n - x0.size)])
    if x0.size != n or not np.all(np.isfinite(x0)):
        raise ConditionError(f"initial state must be 6, 7 or {n} finite numbers, got {x0}")
    return x0


def result_labels(model) -> dict:
    """The state labels and units of a model family's results (internal states after the physical seven)."""
    labels = tuple(getattr(model, "state_labels", STATE_LABELS))
    return {"labels": labels, "units": STATE_UNITS + ("",) * (len(labels) - len(STATE_UNITS))}


def simulate_batch(
    model: ShipModel,
    conditions: Sequence[Condition],
    *,
    t_final: float = 1000.0,
    method="rk4",
    h: float = 1.0,
    x0: Sequence | None = None,
    extrapolate: bool = False,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    capsize_deg: float = 60.0,
    compiled: bool = True,
) -> list[SimulationResult]:
    """Simulate many conditions at once.

    Parameters
    ----------
    model : ShipModel
    conditions : sequence of Condition
    t_final : float
        End time [s] (start at 0).
    method : {"rk4", "cvodes"} or integrator
        ``"rk4"``: fixed step ``h`` (paper: h = 1 s), all cases in one compiled CasADi call.
        ``"cvodes"``: adaptive BDF (SUNDIALS CVODES) at ``rtol``/``atol``, output every ``h`` seconds.
        Any fixed-step integrator object (:class:`prctl.simulation.integrators.FixedStep`) runs as ``"rk4"`` does.
    x0 : sequence of arrays, optional
        Initial states (6 or 7 entries each); default from each condition (z0, phi0, others zero).
    extrapolate : bool
        Allow (clamped) coefficients outside the tables; the results are flagged.
    capsize_deg : float
        |φ| threshold [deg] that ends a run with status ``"capsized"``.
    compiled : bool
        JIT-compile the RK4 step with the system C compiler where one works (same arithmetic, faster);
        falls back to CasADi's virtual machine otherwise.
    """
    method = integrator(method)
    if not capsize_deg > 0:  # also rejects NaN; inf disables the capsize check
        raise ConditionError(f"capsize_deg must be positive, got {capsize_deg}")
    n = step_count(t_final, h)
    conds = list(conditions)
    if not conds:
        return []
    x0s = [_x0(model, c, None if x0 is None else x0[i]) for i, c in enumerate(conds)]
    params = model.parameters_many(conds, extrapolate=extrapolate)
    time = np.arange(n + 1) * h
    cap = np.radians(capsize_deg)
    out = []
    if not isinstance(method, CVODES):
        X0 = np.stack(x0s, axis=1)
        P = np.stack([p for p, _ in params], axis=1)
        with np.errstate(all="ignore"):
            traj = rk4_batch(model, h, n, compiled, method=None if method == RK4() else method)(X0, P)
        for i, c in enumerate(conds):
            X = np.concatenate([x0s[i][:, None], traj[:, i * n : (i + 1) * n]], axis=1).T
            t, X, st, msg, te = truncate_at_failure(time, X, cap)
            out.append(SimulationResult(time=t, states=X, status=st, message=msg, t_event=te, method=method.name,
                                        condition=c, extrapolated=params[i][1], **result_labels(model)))
        return out
    n_chunk = max(1, int(round(_CHUNK / h)))
    for i, c in enumerate(conds):
        up = np.concatenate([np.zeros(N_INPUTS), params[i][0]])
        xs = [x0s[i]]
        status, msg, te = "ok", "completed", None
        done = 0
        while done < n:
            m = min(n_chunk, n - done)
            F = _cvodes(model, h, m, rtol, atol)
            try:
                res = np.array(F(x0=xs[-1], p=up)["xf"]).T
            except RuntimeError as exc:
                status, te = "failed", float(time[done])
                msg = f"adaptive integrator failed after t = {te:g} s: {str(exc).splitlines()[-1][:200]}"
                break
            xs.extend(res)
            done += m
            if not np.all(np.isfinite(res)) or np.max(np.abs(res[:, 1])) > cap:
                break
        X = np.array(xs)
        t = time[: X.shape[0]]
        if status == "ok":
            t, X, status, msg, te = truncate_at_failure(t, X, cap)
        out.append(SimulationResult(time=t, states=X, status=status, message=msg, t_event=te, method="cvodes",
                                    condition=c, extrapolated=params[i][1], **result_labels(model)))
    return out


def simulate(model: ShipModel, condition: Condition, *, t_final: float = 1000.0, method="rk4",
             h: float = 1.0, x0=None, extrapolate: bool = False, rtol: float = 1e-10, atol: float = 1e-12,
             capsize_deg: float = 60.0, compiled: bool = True) -> SimulationResult:
    """Simulate one condition; options as :func:`simulate_batch` (``x0`` a single state)."""
    return simulate_batch(model, [condition], t_final=t_final, method=method, h=h,
                          x0=None if x0 is None else [x0], extrapolate=extrapolate, rtol=rtol, atol=atol,
                          capsize_deg=capsize_deg, compiled=compiled)[0]
