"""The hull model's Floquet chart (`prctl chart --model hull`).

Independent truth: in calm water (A_w = 0) the upright ship is an equilibrium, so the monodromy's exponent must be
the largest real part of the eigenvalues of the linearised roll subsystem (φ, φ̇ and the radiation memory that
feeds roll) — an eigenvalue problem of the model's Jacobian, not a time integration; the RK4 map of 32 steps per
encounter period agrees with exp(λT) to the RK4 error, |λ|h ≈ ω_0 T/32 ≈ 0.1 here, (|λ|h)^4/120 ≈ 1e-6 relative
(tolerance 2e-5). And it cannot depend on the wave frequency (no wave): equal along a frequency sweep up to the
same RK4 error (the step is T/32 of each column's own period; measured 9e-7 apart).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from prctl.analysis.charts import ChartSpec
from prctl.analysis.hull_chart import resolve_hull_chart, write_hull_chart
from prctl.hull.ship import load_model
from prctl.model.third_order import Condition
from prctl.stability.hull_floquet import roll_state_indices


@pytest.fixture(scope="module")
def hm():
    return load_model("s175", family="hull")


def test_calm_water_row_is_the_roll_subsystems_eigenvalue(hm, tmp_path):
    spec = ChartSpec(sweep="omega", fixed=3.0, tuning_min=1.9, tuning_max=2.1, n_tuning=2, A_min=0.0, A_max=0.0,
                     n_amp=1)
    # calm water: the orbit is the rest state from the start, so a short settling suffices
    s = write_hull_chart(hm, spec, tmp_path, n_steps=32, settle_s=20.0, compiled=False)
    import csv

    rows = list(csv.DictReader((tmp_path / "chart.csv").open()))
    e = [float(r["exponent_1_s"]) for r in rows]
    assert e[0] == pytest.approx(e[1], rel=2e-5)  # no wave: the wave frequency cannot matter
    # the linearised roll subsystem at the same speed (U = 3 m/s): its slowest-decaying eigenvalue
    c = Condition(omega=float(rows[0]["omega_rad_s"]), U=3.0, A_w=0.0)
    (p, _), = hm.parameters_many([c])
    x = ca.MX.sym("x", hm.n_states)
    J = np.array(ca.Function("J", [x], [ca.jacobian(hm.f(x, 0.0, p), x)])(np.zeros(hm.n_states)))
    idx = roll_state_indices(hm)
    lam = np.linalg.eigvals(J[np.ix_(idx, idx)])
    assert e[0] == pytest.approx(float(np.max(lam.real)), rel=2e-5)
    assert e[0] < 0 and s["n_unstable"] == 0 and s["model"] == "hull"
    # the data range is the hull model's own (BEM grid, damping table), not the paper's tables
    assert s["data_range"] == {"omega_rad_s": [0.2, 1.8], "U_m_s": [0.0, 12.0]}
    assert (tmp_path / "chart_ship_units.png").exists() and (tmp_path / "chart.nc").exists()


def test_the_line_must_stay_inside_the_models_data(hm):
    from prctl.errors import ConditionError

    with pytest.raises(ConditionError, match="damping table"):
        resolve_hull_chart(hm, ChartSpec(sweep="U", fixed=0.5, n_tuning=3, n_amp=2))
    with pytest.raises(ConditionError, match="BEM grid"):
        resolve_hull_chart(hm, ChartSpec(sweep="omega", fixed=3.0, tuning_min=0.5, tuning_max=2.0, n_tuning=3,
                                         n_amp=2))
    r = resolve_hull_chart(hm, ChartSpec(sweep="omega", fixed=3.0, n_tuning=3, n_amp=2))
    assert (r.tuning_min, r.tuning_max) == (1.6, 2.4)  # the principal tongue by default


@pytest.mark.parametrize("extra, needle", [
    ([], "--no-amplitude"),
    (["--no-amplitude", "--tank", "passive"], "--tank passive"),
    (["--no-amplitude", "--extrapolate"], "--extrapolate"),
    (["--no-amplitude", "--sweep", "U", "--fixed", "0.5"], "damping table"),
])
def test_cli_refusals_are_one_line_and_leave_no_folder(run_cli, tmp_path, extra, needle):
    out = tmp_path / "o"
    rc, err = run_cli(["chart", "--ship", "s175", "--model", "hull", *extra, "--out", str(out)])
    assert rc == 2 and err.startswith("prctl: error:") and needle in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
