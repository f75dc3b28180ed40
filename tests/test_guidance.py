"""The basin-aware speed guidance (prctl.mpc.guidance.basin_line) on synthetic maps whose answers follow from
the construction, and in closed loop on the two recoveries it was built for (1185: into the bistable band by the
Floquet map alone; 1182: no safe speed in this model)."""

from __future__ import annotations

import numpy as np
import pytest

from prctl.errors import ConditionError
from prctl.mpc.guidance import MU_TARGET, StabilityMap, basin_line, check_guidance, default_guidance
from prctl.plant.actuators import SpeedActuator

U = np.round(np.arange(2.5, 9.5 + 1e-9, 0.125), 6)
LT = np.log(MU_TARGET)


def _smap(L, cap):
    """A map with one ω and two equal A_w rows of the line ``L`` and capture ``cap`` [rad] on the grid U."""
    def stack(a):
        return np.repeat(a[:, None, None], 2, axis=2)

    return StabilityMap(U_eff=U, omega=np.array([0.46]), A_w=np.array([2.0, 3.0]), log_mu=stack(L),
                        U_table=(4.66, 7.67), capture=stack(cap))


def _map(capture_deg_above: float | None = 10.0):
    """One ω, two A_w (equal): a tongue 5-7 m/s (ln|μ| peak 0.1), stable elsewhere (ln|μ| −0.1); above the tongue
    a bistable band 7-8.5 m/s whose capture amplitude rises from 0.5° at the edge to ``capture_deg_above`` at 8.5
    (the bisection's resolution keeps it above zero at the first stable point), free (no large orbit) beyond it
    and below the tongue."""
    L = np.where((U > 5.0) & (U < 7.0), 0.1 * np.sin(np.pi * (U - 5.0) / 2.0), -0.1)
    cap = np.where((U > 5.0) & (U < 7.0), 0.0, np.inf)
    if capture_deg_above is not None:
        band = (U >= 7.0) & (U <= 8.5)
        cap = np.where(band, np.radians(0.5 + (capture_deg_above - 0.5) * (U - 7.0) / 1.5), cap)
    return _smap(L, cap)


def test_small_roll_is_the_floquet_line():
    """A roll below every capture amplitude: the Floquet line unchanged (verdict floquet)."""
    m = _map()
    g = basin_line(m, 0.46, 2.5, U_eff=6.0, roll_amplitude=np.radians(0.001))
    assert g.verdict == "floquet" and g.interval is None
    np.testing.assert_array_equal(g.values, m.line(0.46, 2.5))


def test_large_roll_escapes_to_the_side_without_a_large_orbit():
    """8° of roll inside the tongue: the bistable band above it would catch the ship (capture ≤ 10° < 1.5 × 8°
    everywhere in it), so the interval is the free side below the tongue; the line equals the Floquet line inside
    the interval and rises strictly with the distance from it outside, above the Floquet line and the target."""
    m = _map()
    L = m.line(0.46, 2.5)
    g = basin_line(m, 0.46, 2.5, U_eff=6.0, roll_amplitude=np.radians(8.0))
    assert g.verdict == "escape"
    lo, hi = g.interval
    assert lo == U[0] and hi == 5.0
    inside = (U >= lo) & (U <= hi)
    np.testing.assert_array_equal(g.values[inside], L[inside])
    v = g.values[~inside]
    assert np.all(np.diff(v) > 0)  # rising away from the interval (everything outside lies above it)
    assert np.all(v >= L[~inside]) and np.all(v > LT)


def test_small_roll_in_the_band_keeps_the_fast_side():
    """1° of roll: the band's far part (capture > 1.5°) is safe and nearer than the slow side from 6.9 m/s."""
    m = _map()
    g = basin_line(m, 0.46, 2.5, U_eff=6.9, roll_amplitude=np.radians(1.0))
    assert g.verdict == "escape" and g.interval[0] > 7.0 and g.interval[1] == U[-1]


def test_hysteresis_keeps_the_chosen_side():
    """A roll between capture/margin and capture/keep_margin at the band's top: a fresh choice goes slow, the
    kept fast interval stays (it is still safe with keep_margin 1)."""
    m = _map()
    a = np.radians(9.0)  # band top 10°: 1.5 × 9 > 10 > 1.0 × 9 at 8.5 m/s only
    fresh = basin_line(m, 0.46, 2.5, U_eff=7.5, roll_amplitude=a)
    kept = basin_line(m, 0.46, 2.5, U_eff=7.5, roll_amplitude=a, keep=(8.25, 9.5))
    assert fresh.interval[1] == 5.0 or fresh.interval[0] > 8.5
    assert kept.interval[0] <= 8.5 <= kept.interval[1]


def test_no_safe_speed():
    """The band's capture everywhere below the roll and the tongue filling the rest (no free point): verdict
    no_safe_speed, the Floquet line."""
    L = np.where(U < 7.0, 0.05, -0.1)
    cap = np.where(U < 7.0, 0.0, np.radians(3.0))
    m = _smap(L, cap)
    g = basin_line(m, 0.46, 2.5, U_eff=6.0, roll_amplitude=np.radians(10.0))
    assert g.verdict == "no_safe_speed" and g.interval is None
    np.testing.assert_array_equal(g.values, L)


def test_arrival_growth_and_reach_of_the_speed_actuator():
    """With the speed actuator the roll is grown by the tongue on the way, so that a side that is safe for the
    present roll is not for the roll on arrival; points beyond the actuator's speed limits are never chosen."""
    L = np.where((U > 5.0) & (U < 7.0), 0.05, -0.1)
    # above the tongue capture 11° (safe for 7° × 1.5 = 10.5° as it is), 5° from 9.25 m/s (what triggers)
    cap = np.where((U > 5.0) & (U < 7.0), 0.0, np.where(U >= 9.25, np.radians(5.0),
                                                          np.where(U >= 7.0, np.radians(11.0), np.inf)))
    m = _smap(L, cap)
    sp = SpeedActuator()
    a = np.radians(7.0)
    no_growth = basin_line(m, 0.46, 2.5, U_eff=6.5, roll_amplitude=a)
    assert no_growth.interval == (7.0, 9.125)  # the nearer side, 0.5 m/s away
    # at full order 6.5 -> 7 m/s takes ~90 s (the lag: (9 - U)/T_U ≈ 0.0055 m/s²), ~9 encounter periods at
    # ln|μ| 0.05: the roll arrives ~1.5× larger, 1.5 × 10.6° > 11°, so the slow side (1.5 m/s away) it is
    grown = basin_line(m, 0.46, 2.5, U_eff=6.5, roll_amplitude=a, speed=sp)
    assert grown.interval == (sp.U_min, 5.0)
    reach = basin_line(m, 0.46, 2.5, U_eff=6.0, roll_amplitude=np.radians(20.0), speed=sp)
    assert reach.interval[0] >= sp.U_min - 1e-9 and reach.interval[1] <= sp.U_max + 1e-9


def test_guidance_choice_per_kind():
    assert default_guidance("speed") == "basin" and default_guidance("speed+heading") == "basin"
    assert default_guidance("heading") == "floquet" and default_guidance("tank") is None
    assert check_guidance("speed", "floquet") == "floquet"
    for kind, g in (("tank", "basin"), ("heading", "basin"), ("speed", "nope"), ("utank", "floquet")):
        with pytest.raises(ConditionError):
            check_guidance(kind, g)


@pytest.fixture(scope="module")
def speed_loops(model):
    from prctl.mpc.studies import Loops

    return model, {g: Loops(model, "speed", compiled=False, guidance=g) for g in ("floquet", "basin")}


def test_recovery_of_1185_ends_upright_with_the_basin_guidance(speed_loops):
    """Exp 1185, recovery engaged at 400 s, output feedback, the paper's ship as plant (README: speed recovery).
    Where the Floquet map alone ends (8.27 m/s, measured: 24.7° on the large orbit while the upright ship is
    linearly stable there) the capture amplitude (4.1°) lies above the roll at engagement (3.7°) but far below the
    roll the ship reaches while still in the tongue (13.7°): only the arrival prediction keeps the guidance from
    going there. It leaves by the slow side, final amplitude < 5°, without crossing the tongue."""
    from prctl.mpc.studies import judge_run, scenario

    m, loops = speed_loops
    sc = scenario(m, 1185, mode="recovery", t_final=800.0, t_engage=400.0)
    c = sc.condition
    smap = loops["basin"].map
    fast = np.interp(8.27, smap.U_eff, smap.capture_line(c.omega, c.A_w))
    assert smap.max_abs_multiplier(8.27, c.omega, c.A_w) < 1.0  # linearly stable, measured 0.97
    r = loops["basin"].run("nmpc", sc)
    bs = r.summary()
    assert bs["guidance"] == "basin" and np.radians(bs["max_roll_after_engage_deg"]) > 2 * fast
    assert bs["final_roll_amplitude_deg"] < 5.0 and bs["final_U_m_s"] < c.U
    assert judge_run(r, m, smap)["crossed_unstable_region"] is False
    assert bs["guidance_verdicts"].get("escape", 0) > 0


def test_recovery_of_1182_says_no_safe_speed(speed_loops):
    """Exp 1182 (ω 0.4893 rad/s, A_w 3.5 m): every speed the actuator reaches is inside the tongue or in the
    bistable band (README), so every engaged sample's verdict is no_safe_speed."""
    from prctl.mpc.studies import scenario

    m, loops = speed_loops
    sc = scenario(m, 1182, mode="recovery", t_final=500.0, t_engage=400.0)
    s = loops["basin"].run("nmpc", sc).summary()
    assert s["guidance_verdicts"] == {"no_safe_speed": 20}


def test_robust_study_rows_carry_their_guidance_and_never_resume_another(tmp_path, speed_loops):
    """A robustness study's rows say which guidance produced them; the same folder with another guidance is
    another study (an error, not a resume that would relabel the old rows) unless restarted."""
    from prctl.errors import PrctlError
    from prctl.mpc.studies import RobustSpec, robust_study

    m = speed_loops[0]  # the session's ship, its guidance maps built once
    spec = RobustSpec(actuators=("speed",), exps=(1172,), draws=1, t_final=10.0, guidance="floquet")
    res = robust_study(spec, tmp_path, scheduler="serial", compiled=False, model=m)
    nmpc = [r for r in res["rows"] if r["controller"] == "nmpc"]
    assert len(nmpc) == 2 and {r["guidance"] for r in nmpc} == {"floquet"}
    assert {r["guidance"] for r in res["rows"] if r["controller"] != "nmpc"} == {None}
    other = RobustSpec(actuators=("speed",), exps=(1172,), draws=1, t_final=10.0)  # default: basin
    with pytest.raises(PrctlError, match="another study"):
        robust_study(other, tmp_path, scheduler="serial", compiled=False, model=m)
    res2 = robust_study(other, tmp_path, scheduler="serial", compiled=False, model=m, resume=False)
    assert {r["guidance"] for r in res2["rows"] if r["controller"] == "nmpc"} == {"basin"}
