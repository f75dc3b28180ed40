"""The speed guidance's target on the S175's 3rd-order model (issue 28's measured failure): the lines computed from
the controller's model at the estimated sea (prctl.mpc.guidance.ModelStabilityMap, prctl.stability.bistability.
speed_line) against independent truth, and the summary's verdict on a guided run that ends worse than uncontrolled.

The case: head seas, ω = 0.5555 rad/s, A_w = 1.5 m, U = 5 m/s (tuning 2.00), the S175's speed actuator 4-12 m/s.
Independent truth:

* the tongue's edges by Brent's method on max|μ| − 1 at 96 RK4 steps a period (``analysis.bifurcation.flip_points``;
  the line uses 48 steps on a 0.125 m/s grid);
* the large orbit's band by the pseudo-arclength continuation of the 2T orbit, ``prctl bifurcation --ship s175
  --sweep U --fixed 0.5555 --A-w 1.5 --lam-min 2 --lam-max 12`` (measured 2026-12-17: flips 4.4834 and 7.6684 m/s,
  bistable 7.6753 m/s to the range's end, 12.0 m/s; 130 s, too slow for a test, so its numbers are quoted here), and
  live by brute force: runs from a grid of initial rolls and wave phases at single speeds, none of them the
  continuation's states, that end on a large orbit inside the band and never below the lower flip.
"""

from __future__ import annotations

import numpy as np
import pytest

from prctl.model.third_order import Condition
from prctl.simulation.simulator import simulate_batch

OMEGA, A_W, U0 = 0.5555, 1.5, 5.0
#: the continuation's numbers at (OMEGA, A_W) (the command in the module's notes)
FLIPS_CONTINUATION = (4.4834, 7.6684)
BAND_LOW_CONTINUATION = 7.6753
STEP = 0.125  # the guidance grid's step [m/s]


@pytest.fixture(scope="module")
def s175():
    from prctl.hull.ship import load_model

    return load_model("s175")


@pytest.fixture(scope="module")
def loops(s175):
    from prctl.mpc.studies import Loops

    return Loops(s175, "speed", compiled=False)


@pytest.fixture(scope="module")
def line(loops):
    return loops.map.speed_line(OMEGA, A_W)


def _brute_force_late_roll(model, U, *, phi0_deg=(8.0, 16.0, 24.0, 32.0), phases=4, t_final=1000.0):
    """Largest late roll [deg] (last 200 s) over runs from φ0 × wave phases ψ0 (rest otherwise) at speed U."""
    conds, x0 = [], []
    for p in phi0_deg:
        for k in range(phases):
            c = Condition(omega=OMEGA, U=float(U), A_w=A_W)
            conds.append(c)
            x0.append(np.array([0.0, np.radians(p), 0.0, 0.0, 0.0, 0.0, 2 * np.pi * k / phases]))
    sims = simulate_batch(model, conds, t_final=t_final, h=1.0, x0=x0, extrapolate=True)
    return max(np.inf if r.status == "capsized" else np.degrees(r.max_abs("phi", t_from=t_final - 200)) for r in sims)


def test_grid_covers_the_speed_actuator(s175, loops, model):
    """The S175's lines are computed at the estimated sea and span its speed actuator (4-12 m/s) with half a metre per
    second to spare; the paper ship keeps its grid map (2.5-9.5 m/s; its actuator: 3-9 m/s), so its NLP and its
    measured closed loops are the ones they were."""
    from prctl.mpc.guidance import ModelStabilityMap, StabilityMap
    from prctl.mpc.studies import Loops, guidance_grid, stability_map

    assert isinstance(loops.map, ModelStabilityMap)
    paper_loops = Loops(model, "speed", compiled=False, guidance="floquet")
    assert type(paper_loops.map) is StabilityMap and paper_loops.map is stability_map(model)
    U = loops.map.U_eff
    sp = loops.ctl_model.speed
    assert U[0] <= sp.U_min - 0.5 + 1e-9 and U[-1] >= sp.U_max + 0.5 - 1e-9
    np.testing.assert_allclose(np.diff(U), STEP, atol=1e-9)
    paper = guidance_grid(paper_loops.ctl_model)
    np.testing.assert_array_equal(paper, np.round(np.arange(2.5, 9.5 + 1e-9, 0.125), 6))


def test_floquet_line_at_the_estimate_is_the_models_own(s175, loops):
    """The line at the estimated sea is ship_floquet of the controller's model at the rounded sea (1e-9), and its
    tongue's edges lie within one grid step of Brent's flip points (96 steps a period) and of the continuation's."""
    from analysis.bifurcation import BifurcationSpec, flip_points
    from prctl.stability.ship_floquet import ship_floquet

    m = loops.map
    om, A = m.key(OMEGA, A_W)  # the sea the lines are computed at (ω to 5e-4 rad/s, A_w to 0.05 m)
    assert om == OMEGA and A == A_W
    L = m.line(OMEGA, A_W)
    np.testing.assert_array_equal(L, m.line(om + 2e-4, A + 0.02))  # the same key
    for u in (4.0, 5.0, 8.0):
        f = ship_floquet(s175, Condition(omega=om, U=u, A_w=A), n_steps=48, extrapolate=True)
        assert L[np.argmin(np.abs(m.U_eff - u))] == pytest.approx(np.log(f.verdict.max_abs), abs=1e-9)
    spec = BifurcationSpec(sweep="U", A_w=A_W, fixed=OMEGA, lam_min=3.0, lam_max=12.0).resolved(s175)
    lam = np.array([3.0, 5.0, 10.0])
    mu = np.array([ship_floquet(s175, spec.condition(v), n_steps=96, extrapolate=True).verdict.max_abs for v in lam])
    flips = flip_points(s175, spec, lam, mu)
    assert len(flips) == 2
    np.testing.assert_allclose(flips, FLIPS_CONTINUATION, atol=2e-3)
    bad = m.U_eff[L > 0]
    assert flips[0] - STEP <= bad.min() <= flips[0] + STEP
    assert flips[1] - STEP <= bad.max() <= flips[1] + STEP


def test_large_orbit_band_against_the_continuation_and_brute_force(s175, line):
    """The large orbit coexists with the stable upright ship from the upper flip to beyond the actuator's 12 m/s
    (the continuation: 7.675 m/s to its range's end), and nowhere below the lower flip; at three speeds in the band a
    brute-force grid of starts finds the large orbit (late roll > 10°), at the slow side's speeds none (< 1°)."""
    band = line.large_orbit_band()
    assert len(band) == 1
    lo, hi = band[0]
    assert abs(lo - BAND_LOW_CONTINUATION) <= STEP + 1e-9 and hi == line.U_eff[-1]
    assert np.all(line.orbit[line.U_eff < FLIPS_CONTINUATION[0]] == 0)
    assert np.all(np.isinf(line.capture[line.U_eff < FLIPS_CONTINUATION[0]]))
    for u in (8.5, 9.25, 11.0):
        assert _brute_force_late_roll(s175, u) > 10.0
        assert line.capture[np.argmin(np.abs(line.U_eff - u))] <= line.orbit[np.argmin(np.abs(line.U_eff - u))]
    for u in (4.0, 4.25):
        assert _brute_force_late_roll(s175, u) < 1.0


def test_target_lies_below_the_lower_flip(loops, line):
    """The basin guidance from 5 m/s with 5° (and 10°, 20°) of roll: the slow side, 4.0 m/s (the actuator's least
    speed) to the last grid speed below the lower flip, stable to the target there and free of large orbits; the
    fast side, where the old grid map escaped to (9.1-9.4 m/s: the ship arrived at 22° and stayed), is inside the
    band. A roll of 0.5° needs no escape (the Floquet line)."""
    from prctl.mpc.guidance import MU_TARGET, basin_line

    sp = loops.ctl_model.speed
    for roll in (5.0, 10.0, 20.0):
        g = basin_line(loops.map, OMEGA, A_W, U_eff=U0, roll_amplitude=np.radians(roll), speed=sp)
        assert g.verdict == "escape"
        lo, hi = g.interval
        assert lo == pytest.approx(sp.U_min) and FLIPS_CONTINUATION[0] - STEP < hi < FLIPS_CONTINUATION[0]
        inside = (line.U_eff >= lo) & (line.U_eff <= hi)
        assert np.all(line.log_mu[inside] <= np.log(MU_TARGET)) and np.all(line.orbit[inside] == 0)
    small = basin_line(loops.map, OMEGA, A_W, U_eff=U0, roll_amplitude=np.radians(0.5), speed=sp)
    assert small.verdict == "floquet"
    d = loops.map.describe()
    assert d["seas_large_orbits"] >= 1 and d["U_eff_m_s"] == [2.5, 12.5] and d["omega_resolution_rad_s"] == 5e-4


def test_guidance_outcome_verdict():
    """Worse than uncontrolled by more than 0.1° or 5 %: failed, status partial (the measured failure: 22.74° against
    7.57°); the recovered run (0.26°) and the sensors' noise against a passive tank's 0 (0.08°) are not."""
    from prctl.mpc.studies import guidance_outcome

    assert guidance_outcome(22.74, 7.57)["guidance_failed"] is True
    assert guidance_outcome(22.74, 7.57)["status"] == "partial"
    assert guidance_outcome(0.26, 7.57)["guidance_failed"] is False
    assert guidance_outcome(0.08, 0.0)["guidance_failed"] is False
    assert guidance_outcome(7.9, 7.57)["guidance_failed"] is False  # within 5 %
    assert guidance_outcome(8.0, 7.57)["guidance_failed"] is True


def test_cli_exits_3_on_a_failed_guidance(run_cli, tmp_path, monkeypatch):
    """`prctl mpc` on a run whose summary says the guidance failed: one warning line on stderr, exit 3 (partial); the
    run itself replaced by its summary (the closed loop is measured in reports/mpc_hull_s175, not here)."""
    import prctl.mpc.studies as studies

    def fake(sc, actuator, **kw):
        s = {"controller": "nmpc", "actuator": actuator, "mode": sc.mode, "feedback": "output", "noise": "imu",
             "mismatch": {"profile": "none"}, "guidance": "basin", "max_roll_deg": 23.1,
             "uncontrolled_max_roll_deg": 8.1,
             "final_roll_amplitude_deg": 22.7, "failures": 0, "solve_time_ms": {}, "extrapolated": False,
             "damping": {"method": "ikeda", "source": "test"}, "actuator_hardware": {"notes": []}}
        return s | studies.guidance_outcome(22.7, 7.6)

    monkeypatch.setattr(studies, "run_scenario", fake)
    monkeypatch.setattr("prctl.model.third_order.damping_line", lambda d: "damping: test")
    rc, err = run_cli(["mpc", "--exp", "1172", "--actuator", "speed", "--t-final", "100", "--out", str(tmp_path / "o")])
    assert rc == 3, err
    lines = [ln for ln in err.splitlines() if ln.startswith("prctl: warning:")]
    assert len(lines) == 1 and "basin guidance failed" in lines[0] and "22.70 deg against 7.60" in lines[0]
