"""The hull model in a sea: long-crested seas of components at any heading, fixed-step RK4, batched.

The sea runs of :class:`prctl.model.hull_model.HullModel` (the large-roll family): one run as a
:class:`~prctl.simulation.simulator.SimulationResult` (:func:`simulate_hull_sea`), many runs' largest roll in one
batched call (:func:`hull_sea_max_roll`, the exceedance and polar studies), the raw trajectories
(:func:`hull_sea_batch`).
"""

from __future__ import annotations

import numpy as np

from prctl.errors import ConditionError
from prctl.model.hull_model import HullModel
from prctl.model.third_order import Condition
from prctl.simulation.simulator import SimulationResult, result_labels, rk4_batch, step_count, truncate_at_failure

__all__ = ["hull_sea_batch", "simulate_hull_sea", "hull_sea_max_roll"]


def hull_sea_batch(model: HullModel, runs, *, duration: float, h: float, extrapolate: bool, capsize_deg: float,
               compiled: bool):
    """The RK4 trajectories of the hull model's sea runs (any heading) of equally many components in one batched call:
    (traj (n_x,
    n_steps R), X0 (n_x, R), per run the components outside the BEM grid (bool arrays), per run the speed outside the
    damping table, n_steps)."""
    runs = list(runs)
    if not runs:
        raise ConditionError("no realisations to run")
    if not capsize_deg > 0:
        raise ConditionError(f"capsize_deg must be positive, got {capsize_deg}")
    n = runs[0].sea.n_components
    if any(r.sea.n_components != n for r in runs):
        raise ConditionError("batched hull-model runs need seas of equally many components")
    for r in runs:
        model.check_heading(r.chi)
    n_steps = step_count(duration, h)
    pars = [model.sea_parameters(r.sea.amplitude, r.sea.omega, r.sea.phase, r.U, chi=r.chi, extrapolate=extrapolate)
            for r in runs]
    oblique = any(o for *_, o in pars)
    X0 = np.zeros((model.n_states, len(runs)))
    X0[0] = [r.z0 for r in runs]
    X0[1] = [r.phi0 for r in runs]
    key = ("sea", n) if not oblique else ("sea", n, "oblique")
    batch = rk4_batch(model, h, n_steps, compiled, f=model.sea_function(n, oblique=oblique), key_extra=key)
    with np.errstate(all="ignore"):
        traj = batch(X0, np.stack([p for p, *_ in pars], axis=1))
    return traj, X0, [o for _, o, _, _ in pars], [u for _, _, u, _ in pars], n_steps


def simulate_hull_sea(model: HullModel, run, *, t_final: float = 1000.0, h: float = 0.5, extrapolate: bool = False,
                      capsize_deg: float = 60.0, compiled: bool = True):
    """The hull model in the long-crested sea of ``run`` (a :class:`prctl.simulation.sea_runs.SeaRun`: its heading
    ``chi``
    included), fixed-step RK4.

    Every component enters the wetted-hull pressure nonlinearly (no band: radiation by Cummins needs no
    frequency, the diffraction beyond the BEM grid follows the stated asymptotics). Returns a
    :class:`~prctl.simulation.simulator.SimulationResult` whose ``condition`` summarises the sea (ω = ω_p, A_w = Hs/2)
    with
    ``extras["sea"]``, ``extras["bem_grid_energy_fraction"]`` (the sea's energy inside the BEM grid) and
    ``extras["components_outside_bem_grid"]``; the seventh state is time.
    """
    traj, X0, outside, u_out, n_steps = hull_sea_batch(model, [run], duration=t_final, h=h, extrapolate=extrapolate,
                                                   capsize_deg=capsize_deg, compiled=compiled)
    sea = run.sea
    time = np.arange(n_steps + 1) * h
    X = np.concatenate([X0, traj], axis=1).T
    t, X, st, msg, te = truncate_at_failure(time, X, np.radians(capsize_deg))
    E = sea.amplitude**2 / 2
    inside = (sea.omega >= model.data.omega_bem[0]) & (sea.omega <= model.data.omega_bem[-1])
    cond = Condition(omega=sea.omega_peak, U=run.U, A_w=sea.significant_height / 2, chi=run.chi, z0=run.z0,
                     phi0=run.phi0, label=sea.kind,
                     extras={"sea": sea.to_dict(), "bem_grid_energy_fraction": float(E[inside].sum() / E.sum()),
                             "components_outside_bem_grid": int(outside[0].sum())})
    return SimulationResult(time=t, states=X, status=st, message=msg, t_event=te, method="rk4", condition=cond,
                            extrapolated=bool(u_out[0]), **result_labels(model))


def hull_sea_max_roll(model: HullModel, runs, *, duration: float, h: float = 0.5, extrapolate: bool = False,
                      capsize_deg: float = 60.0, compiled: bool = True) -> np.ndarray:
    """Largest |φ| [rad] of each run (seas of equally many components, any heading) over ``duration`` [s], all runs
    in one batched RK4 call; a run that capsizes or diverges counts from then as the capsize angle (it exceeded every
    level below it)."""
    traj, X0, _, _, n_steps = hull_sea_batch(model, runs, duration=duration, h=h, extrapolate=extrapolate,
                                         capsize_deg=capsize_deg, compiled=compiled)
    phi = traj[1].reshape(X0.shape[1], n_steps)
    cap = np.radians(capsize_deg)
    bad = ~np.isfinite(phi) | (np.abs(phi) > cap)
    out = np.where(bad.any(axis=1), cap, np.nanmax(np.abs(np.where(bad, 0.0, phi)), axis=1))
    return np.maximum(out, np.abs(X0[1]))
