"""The Floquet chart of the ship with a passive U-tank: the 8-state period map against the matrix exponential of
the calm-water system, and the split tongues at the roll-tank modes."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.linalg import expm

from prctl.analysis.charts import ChartSpec, tuning_to_condition
from prctl.analysis.tank_chart import _period_map, tank_chart, tank_modes
from prctl.stability.floquet import floquet_multipliers


def test_calm_water_multipliers_are_the_matrix_exponential(model):
    """A_w = 0: the system is autonomous and linear about rest, so the monodromy over T is expm(A T)."""
    pm, ship = _period_map(model, 96)
    c = tuning_to_condition(model, ChartSpec(sweep="omega", fixed=5.4806).resolved(model), 2.0, 0.0)
    p, _ = model.parameters(c)
    T = 2 * np.pi / c.omega_e
    _, M, _ = pm(np.zeros(9), p, T)
    x = ca.SX.sym("x", ship.nx)
    A = np.array(ca.Function("A", [x], [ca.jacobian(ship.f(x, ca.DM.zeros(ship.nu), p), x)])(np.zeros(ship.nx)))
    keep = [0, 1, 2, 3, 4, 5, 7, 8]  # all but the phase
    want = np.sort(np.abs(np.linalg.eigvals(expm(A[np.ix_(keep, keep)] * T))))
    got = np.sort(np.abs(floquet_multipliers(M)))
    # RK4, 96 steps per period: global error ~ n (h|λ|)^5 / 120 ≈ 1e-5 for the heave-pitch modes (|λ| ≈ 0.6 1/s)
    np.testing.assert_allclose(got, want, rtol=1e-5)


def test_modes_split_about_omega_0(model):
    m = tank_modes(model)
    assert m["omega_minus"] < m["omega_0"] < m["omega_plus"]
    assert m["omega_t"] == pytest.approx(m["omega_0"], rel=1e-9)  # the default tank is tuned to the roll


def test_split_tongues(model):
    """With the tank, the principal tongue gives way to tongues at ω_e ≈ 2ω_± (onset at larger waves); the bare
    ship is unstable at 2ω_0 for A_w = 1.5 m where the tank ship is stable."""
    m = tank_modes(model)
    t_plus = 2 * m["omega_plus"] / m["omega_0"]
    spec = ChartSpec(sweep="omega", fixed=5.4806, tuning_min=1.99, tuning_max=t_plus + 0.01, n_tuning=2, A_min=1.5,
                     A_max=4.5, n_amp=2, extrapolate=True)
    r = tank_chart(model, spec)
    assert r["bare"][0, 0] > 1 and r["tank"][0, 0] < 1  # 2 ω_0, A_w = 1.5 m
    assert r["tank"][1, 1] > 1  # near 2 ω_+, A_w = 4.5 m
    assert r["extrapolated"][1, 1]
