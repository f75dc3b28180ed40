"""Operator guidance from a polar map (issue 30 item 4): the nearest safe (speed, heading), ``prctl polar --map/--at``
and the supervisor's third option.

Independent truths: a brute-force scan of every cell and its mirror heading with the metric written out here
(angles by complex exponentials, not the library's modular arithmetic); the mirror symmetry χ ↔ 360° − χ; the
Clopper-Pearson bound with no exceedance from scipy's beta quantile (the number of realisations a risk level needs);
the map written by the polar study's own writer and read back; the supervisor's log against the engagement times a
scripted alarm gives. The maps are built from arrays (no simulation), so the file runs in seconds."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.stats import beta

from prctl.errors import ConditionError, DataError
from prctl.plant.polar_map import PolarMap, fold_heading, read_polar_map


def _map(P, hi, speeds, headings, *, ship="s175", Hs=6.0, Tp=11.0, gamma=3.3, n=20, lo=None):
    P, hi = np.asarray(P, float), np.asarray(hi, float)
    return PolarMap(ship=ship, model="hull", Hs_m=Hs, Tp_s=Tp, gamma=gamma, threshold_deg=20.0, hours=0.5,
                    realisations=n, confidence=0.95, speeds_m_s=np.asarray(speeds, float),
                    headings_deg=np.asarray(headings, float), p_exceed=P,
                    p_low=np.zeros_like(P) if lo is None else lo, p_high=hi)


def _random_map(rng, *, nan=False):
    speeds = np.sort(rng.choice(np.arange(0.0, 13.0, 1.5), size=rng.integers(1, 6), replace=False))
    headings = np.sort(rng.choice(np.arange(0.0, 181.0, 15.0), size=rng.integers(1, 8), replace=False))
    P = rng.random((speeds.size, headings.size)) * 0.6
    hi = np.minimum(1.0, P + rng.random(P.shape) * 0.4)
    if nan:
        P[rng.random(P.shape) < 0.2] = np.nan
        hi = np.where(np.isnan(P), np.nan, hi)
    return _map(P, hi, speeds, headings, lo=np.where(np.isnan(P), np.nan, 0.0))


def _brute(m, U0, c0, max_risk, sU, sc, *, turn=True, rng_U=None):
    """Every cell and its mirror, the metric written out with complex exponentials: (distance, cells at it)."""
    best, at = np.inf, []
    for i, U in enumerate(m.speeds_m_s):
        for j, c in enumerate(m.headings_deg):
            if not np.isfinite(m.p_high[i, j]) or m.p_high[i, j] > max_risk:
                continue
            if rng_U is not None and not rng_U[0] <= U <= rng_U[1]:
                continue
            for h in {c % 360, (360 - c) % 360}:
                dchi = abs(np.degrees(np.angle(np.exp(1j * np.radians(h - c0)))))
                if not turn and dchi > 1e-9:
                    continue
                d = np.hypot((U - U0) / sU, dchi / sc)
                if d < best - 1e-9:
                    best, at = d, [(float(U), float(h))]
                elif abs(d - best) <= 1e-9:
                    at.append((float(U), float(h)))
    return best, at


def test_nearest_safe_equals_a_brute_force_scan():
    """300 random maps (some cells failed) and present points, three metrics, with and without turning, with a speed
    range: the advised cell is one the brute-force scan puts at the least distance (1e-9), it is safe by p_high, and
    the search says 'none' exactly when the scan finds none."""
    rng = np.random.default_rng(7)
    for case in range(300):
        m = _random_map(rng, nan=case % 3 == 0)
        U0, c0 = float(rng.uniform(0, 14)), float(rng.uniform(0, 360))
        risk = float(rng.choice([0.1, 0.3, 0.5]))
        sU, sc = [(1.0, 10.0), (2.0, 45.0), (0.5, 5.0)][case % 3]
        turn = case % 4 != 0
        rngU = (2.0, 9.0) if case % 5 == 0 else None
        if not turn:
            c0 = float(rng.choice(np.concatenate([m.headings_deg, 360 - m.headings_deg]))) % 360
        a = m.nearest_safe(U0, c0, max_risk=risk, speed_scale_m_s=sU, heading_scale_deg=sc, turn=turn,
                           speed_range_m_s=rngU)
        d, cells = _brute(m, U0, c0, risk, sU, sc, turn=turn, rng_U=rngU)
        if not cells:
            assert a.safe is None and a.reason, (case, a)
            continue
        assert a.safe is not None, case
        assert a.change["distance"] == pytest.approx(d, abs=1e-9)
        assert any(abs(a.safe["speed_m_s"] - U) < 1e-12 and abs(a.safe["heading_deg"] - h) < 1e-9 for U, h in cells)
        assert a.safe["p_high"] <= risk
        assert len(a.alternatives) == len(cells) - 1
        assert a.change["speed_m_s"] == pytest.approx(a.safe["speed_m_s"] - U0, abs=1e-12)


def test_the_advice_is_mirror_symmetric():
    """χ and 360° − χ: the same distance, speed and risk, the advised heading mirrored (the map holds 0-180 deg
    only; its cells serve both sides); a map that gives a heading and its mirror different risks is refused."""
    rng = np.random.default_rng(11)
    for _ in range(200):
        m = _random_map(rng)
        U0, c0 = float(rng.uniform(0, 13)), float(rng.uniform(0, 360))
        a = m.nearest_safe(U0, c0, max_risk=0.4)
        b = m.nearest_safe(U0, (360.0 - c0) % 360.0, max_risk=0.4)
        assert (a.safe is None) == (b.safe is None)
        if a.safe is None:
            continue
        assert b.change["distance"] == pytest.approx(a.change["distance"], abs=1e-12)
        assert b.safe["speed_m_s"] == a.safe["speed_m_s"] and b.safe["p_high"] == a.safe["p_high"]
        if fold_heading(c0) not in (0.0, 180.0):  # off the centreline the choice itself mirrors
            assert b.safe["heading_deg"] == pytest.approx((360.0 - a.safe["heading_deg"]) % 360.0, abs=1e-9)
            assert b.change["turn_deg"] == pytest.approx(-a.change["turn_deg"], abs=1e-9)
        assert a.at_cell["p_high"] == b.at_cell["p_high"]
    P = np.array([[0.1, 0.5]])
    with pytest.raises(DataError, match="mirror images"):
        _map(P, P + 0.1, [3.0], [90.0, 270.0])


def test_safe_is_the_upper_bound_not_the_estimate():
    """No exceedance in 8 realisations (p_exceed 0) is not safe at 0.2: its p_high is 0.369 = scipy's beta quantile,
    and the reason names the realisations a risk of 0.2 needs (17: the first n with the bound <= 0.2); the same cell
    with 20 realisations (bound 0.168) is safe."""
    hi8 = float(beta.ppf(0.975, 1, 8))
    m = _map([[0.0, 1.0]], [[hi8, 1.0]], [4.0], [150.0, 180.0], n=8)
    a = m.nearest_safe(4.0, 180.0, max_risk=0.2)
    assert a.safe is None and "17 realisations" in a.reason and "0.369" in a.reason
    assert beta.ppf(0.975, 1, 17) <= 0.2 < beta.ppf(0.975, 1, 16)
    hi20 = float(beta.ppf(0.975, 1, 20))
    m20 = _map([[0.0, 1.0]], [[hi20, 1.0]], [4.0], [150.0, 180.0], n=20)
    a = m20.nearest_safe(4.0, 180.0, max_risk=0.2)
    assert a.safe["heading_deg"] == 150.0 and a.change == {"speed_m_s": 0.0, "turn_deg": -30.0, "distance": 3.0}
    # enough realisations, but every cell risky: the lowest p_high is named
    a = _map([[0.5, 1.0]], [[0.8, 1.0]], [4.0], [150.0, 180.0]).nearest_safe(4.0, 180.0, max_risk=0.2)
    assert a.safe is None and "lowest is 0.800" in a.reason


def test_outside_the_map_and_the_present_cell():
    """A present point beyond the map's speeds or (folded) headings is reported with the excess; the present
    point's estimate is its nearest cell's, with the distance."""
    m = _map([[0.0, 0.0], [0.5, 0.0]], [[0.1, 0.1], [0.9, 0.1]], [3.0, 6.0], [120.0, 180.0])
    a = m.nearest_safe(8.5, 100.0, max_risk=0.2)
    assert a.outside == {"speed_m_s": pytest.approx(2.5), "heading_deg": pytest.approx(-20.0)}
    assert a.at_cell["speed_m_s"] == 6.0 and a.at_cell["heading_deg"] == 120.0
    assert a.at_cell["distance"] == pytest.approx(np.hypot(2.5, 2.0))
    assert m.nearest_safe(4.0, 240.0, max_risk=0.2).outside is None  # 240 folds to 120: inside
    with pytest.raises(ConditionError, match="max_risk"):
        m.nearest_safe(4.0, 180.0, max_risk=1.0)
    with pytest.raises(ConditionError):
        m.nearest_safe(-1.0, 180.0, max_risk=0.2)
    with pytest.raises(ConditionError, match="not 'container-2007'"):
        m.check_ship("container-2007")
    m.check_sea(6.2, 11.4, 3.3, tolerance=0.05)
    with pytest.raises(ConditionError, match="Tp 12"):
        m.check_sea(6.0, 12.0, 3.3, tolerance=0.05)


# ---------------------------------------------------------------------- the map file and the CLI
def _write_result(tmp_path, *, ship="s175", Hs=6.0, Tp=11.0, speeds=(3.0, 4.0, 5.5, 7.0), headings=(160.0, 180.0),
                  risky=((5.5, 180.0), (7.0, 180.0), (4.0, 180.0)), n=20, name="map"):
    """A map through the polar study's own writer (write_polar of a PolarResult whose rows are built here)."""
    from prctl.analysis.exceedance import clopper_pearson
    from prctl.analysis.polar import POLAR_COLUMNS, PolarResult, PolarSpec, write_polar

    spec = PolarSpec(ship=ship, Hs=Hs, Tp=Tp, speeds_m_s=tuple(speeds), headings_deg=tuple(headings), hours=0.5,
                     realisations=n, threshold_deg=20.0)
    rows = []
    for U in speeds:
        for c in headings:
            k = n if (U, c) in risky else 0
            lo, hi = clopper_pearson(k, n, 0.95)
            r = dict.fromkeys(POLAR_COLUMNS, 0.0)
            r.update(speed_m_s=U, heading_deg=c, p_exceed=k / n, p_low=float(lo), p_high=float(hi), exceeded=k,
                     realisations=n, mirror_of_deg="", status="ok")
            rows.append(r)
    res = PolarResult(spec=spec, rows=tuple(rows), model="hull", omega_0_rad_s=0.35, notes=())
    out = tmp_path / name
    write_polar(res, out, formats=())
    return res, out


def test_map_file_round_trip_and_polar_at(run_cli, tmp_path):
    """polar.nc read back is the result's map (arrays exact); ``prctl polar --map --at`` prints and writes the
    library's advice; misuse (another ship, another sea, an option of the simulation) is one line, exit 2, no
    output folder."""
    res, out = _write_result(tmp_path)
    m = read_polar_map(out)
    ref = res.to_map()
    for k in ("speeds_m_s", "headings_deg", "p_exceed", "p_low", "p_high"):
        assert np.array_equal(getattr(m, k), getattr(ref, k)), k
    assert (m.ship, m.Hs_m, m.Tp_s, m.realisations, m.confidence) == ("s175", 6.0, 11.0, 20, 0.95)
    g = tmp_path / "g"
    rc, err = run_cli(["polar", "--map", str(out / "polar.nc"), "--at", "5.5,180", "--out", str(g)])
    assert rc == 0, err
    d = json.loads((g / "guidance.json").read_text())
    lib = m.nearest_safe(5.5, 180.0, max_risk=0.2).as_dict()
    assert d == json.loads(json.dumps(lib))
    # from 5.5 m/s in head seas: turning 20 deg (distance 2) beats slowing to 3 m/s (2.5); 4 m/s is risky
    assert d["safe"]["speed_m_s"] == 5.5 and d["safe"]["heading_deg"] == 160.0 and d["change"]["distance"] == 2.0
    assert d["at_cell"]["p_exceed"] == 1.0 and d["max_risk"] == 0.2 and d["speed_scale_m_s"] == 1.0
    # a heading scale of 5 deg makes the turn dearer (4) than slowing (2.5)
    rc, err = run_cli(["polar", "--map", str(out), "--at", "5.5,180", "--heading-scale-deg", "5", "--out", str(g)])
    d = json.loads((g / "guidance.json").read_text())
    assert rc == 0 and d["safe"]["speed_m_s"] == 3.0 and d["safe"]["heading_deg"] == 180.0
    for extra in (["--ship", "container-2007"], ["--Hs", "7"], ["--threshold-deg", "10"], ["--hours", "1"],
                  ["--max-risk", "1.5"], [], ["--at", "5,400"]):
        bad = tmp_path / "bad"
        argv = ["polar", "--map", str(out), "--out", str(bad)]
        if "--at" not in extra and extra != []:
            argv += ["--at", "5.5,180"]
        rc, err = run_cli(argv + extra)
        assert rc == 2 and err.startswith("prctl: error:") and len(err.strip().splitlines()) == 1, (extra, err)
        assert not bad.exists()
    (tmp_path / "garbage.nc").write_text("not NetCDF")
    import xarray as xr

    xr.Dataset({"p_exceed": (("speed", "heading"), np.zeros((1, 1)))},
               coords={"speed": [1.0], "heading": [180.0]}).to_netcdf(tmp_path / "other.nc", engine="h5netcdf")
    for path, msg in ((tmp_path / "nowhere", "no polar map"), (tmp_path / "garbage.nc", "not a readable NetCDF"),
                      (tmp_path / "other.nc", "lacks p_low, p_high, ship")):
        rc, err = run_cli(["polar", "--map", str(path), "--at", "1,180", "--out", str(tmp_path / "b")])
        assert rc == 2 and msg in err and len(err.strip().splitlines()) == 1 and not (tmp_path / "b").exists(), err


# ---------------------------------------------------------------------- the supervisor
class _Script:
    """An alarm that raises at the given times only."""

    def __init__(self, times):
        self.times = list(times)

    def update(self, t, roll, pitch, heave=0.0):
        return [object()] if any(abs(t - s) < 1e-9 for s in self.times) else []


class _Quiet:
    Ts, name = 1.0, "quiet"
    observer = None

    def start(self, meas, info):
        pass

    def observe(self, meas, u):
        pass

    def idle(self):
        return np.zeros(1)


def test_the_supervisor_logs_advice_at_each_engagement(tmp_path):
    """Two scripted alarms 400 s apart (quiet 100 s between: two engagements): two advice entries at those times,
    each from the ordered point (5.5 m/s, head seas) to the map's nearest safe cell, the heading advised only,
    nothing actuated by a controller that has no polar order."""
    from prctl.mpc.controllers import RunInfo
    from prctl.mpc.supervisor import PolarAdvisor, Supervisor
    from prctl.plant.sensors import Measurement

    _, out = _write_result(tmp_path)
    adv = PolarAdvisor(read_polar_map(out), max_risk=0.2, speed_scale_m_s=1.0, heading_scale_deg=10.0)
    sup = Supervisor(_Quiet(), _Script([50.0, 450.0]), quiet_s=100.0, advisor=adv)
    sup.start(Measurement(0.0, np.zeros(2), ("phi", "theta")), RunInfo(U_ord=5.5, chi_ord=np.pi, omega_e_prior=0.9,
                                                                        A_w_prior=2.0))
    for t in np.arange(1.0, 600.0, 1.0):
        sup.observe(Measurement(float(t), np.zeros(2), ("phi", "theta")), np.zeros(1))
    s = sup.summary(600.0)
    assert [e[0] for e in s["engagements"]] == [50.0, 450.0]
    log = s["polar_advice"]
    assert [e["t_s"] for e in log] == [50.0, 450.0]
    for e in log:
        assert e["present"] == {"speed_m_s": 5.5, "heading_deg": 180.0}
        assert e["advised"]["speed_m_s"] == 5.5 and e["advised"]["heading_deg"] == 160.0
        assert e["advised"]["p_high"] <= 0.2 and e["present_cell"]["p_exceed"] == 1.0
        assert e["actuated"] is None and "operator" in e["heading"]
    assert s["polar_guidance"]["max_risk"] == 0.2


def test_supervise_polar_map_checks_before_any_work(run_cli, tmp_path):
    """``prctl supervise --polar-map``: a map of another ship, a sea outside the tolerance, a polar option without a
    map, the polar controller without the speed actuator or without a map: one line, exit 2, no output folder."""
    _, s175 = _write_result(tmp_path)
    _, paper = _write_result(tmp_path, ship="container-2007", Hs=9.0, Tp=13.54, name="paper")
    base = ["supervise", "--Hs", "9", "--Tp", "13.54", "--U", "5.5", "--realisations", "1", "--hours", "0.01"]
    for extra, msg in ((["--polar-map", str(s175)], "is of ship 's175', not 'container-2007'"),
                       (["--polar-map", str(paper), "--Hs", "8"], "Hs 8 (map 9)"),
                       (["--polar-map", str(paper), "--Tp", "14.5", "--polar-sea-tolerance", "0.05"], "Tp 14.5"),
                       (["--polar-max-risk", "0.3"], "apply with --polar-map only"),
                       (["--polar-map", str(paper), "--controller", "polar"], "needs --actuator speed"),
                       (["--actuator", "speed", "--controller", "polar"], "needs --polar-map"),
                       (["--polar-map", str(paper), "--polar-max-risk", "1.2"], "max_risk")):
        out = tmp_path / "bad"
        argv = base.copy()
        for i in range(0, len(extra), 2):
            if extra[i] in argv:
                argv[argv.index(extra[i]) + 1] = extra[i + 1]
            else:
                argv += extra[i:i + 2]
        rc, err = run_cli([*argv, "--out", str(out)])
        lines = [ln for ln in err.strip().splitlines() if ln.startswith("prctl: error:")]
        assert rc == 2 and len(lines) == 1 and msg in lines[0] and not out.exists(), (extra, err)


def test_supervised_polar_speed_order(tmp_path):
    """The polar controller on the paper ship's speed plant (alarm forced on: engaged at t = 0): the advice logged
    once at t = 0 says turn to 160 deg (advised only); the actuated part is the nearest safe speed at the ordered
    heading inside the actuator's 3-9 m/s, 3 m/s (4 m/s is risky), ordered as U_c; the ship slows by its
    surge lag (closed form below); the map's threshold joins the levels."""
    from dataclasses import replace

    from prctl.app.supervise import SuperviseSpec, supervise_realisation, supervise_study
    from prctl.hull.ship import load_model
    from prctl.study_runner import Workspace

    _, paper = _write_result(tmp_path, ship="container-2007", Hs=9.0, Tp=13.54)
    spec = SuperviseSpec(Hs=9.0, Tp=13.54, U=5.5, hours=60 / 3600, components=6, actuator="speed",
                         controller="polar", alarm="on", polar_map=str(paper), compiled=False, noise="none")
    assert 20.0 in spec.levels_deg and spec.polar_max_risk == 0.2
    row = supervise_realisation(spec, 0, out=tmp_path / "run", workspace=Workspace(load_model))
    assert row["advisories"] == 1 and row["polar_speed_order_m_s"] == 3.0
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    log = s["supervision"]["polar_advice"]
    assert len(log) == 1 and log[0]["t_s"] == 0.0
    assert log[0]["advised"]["heading_deg"] == 160.0 and log[0]["actuated"]["U_c_m_s"] == 3.0
    assert log[0]["actuated"]["cell"]["heading_deg"] == 180.0 and log[0]["actuated"]["speed_range_m_s"] == [3.0, 9.0]
    # the surge lag U' = (U_c - U)/T_U (T_U 420 s; its -0.006 m/s^2 is inside the 0.01 m/s^2 deceleration limit):
    # U(60 s) = 3 + 2.5 exp(-60/420); the order's own rate limit (1 m/s per s: 2.5 s to reach 3 m/s) and the control
    # sample shift it by less than 2.5 s x 0.006 m/s^2 = 0.015 m/s
    assert s["final_U_m_s"] == pytest.approx(3.0 + 2.5 * np.exp(-60.0 / 420.0), abs=0.015)
    # the study: its summary's polar part (the advice at the ordered point, what is actuated, the map beside it)
    st = supervise_study(replace(spec, realisations=1), tmp_path / "study", scheduler="serial")
    g = st["polar_guidance"]
    assert g["advisories"] == 1 and g["speed_orders_m_s"] == [3.0] and "actuated" in g["speed"]
    assert g["advice_at_ordered_point"]["safe"]["heading_deg"] == 160.0 and "operator" in g["heading"]
    assert g["map_vs_study"]["map_at_ordered_point"]["p_exceed"] == 1.0 and g["map_vs_study"]["threshold_deg"] == 20.0
    assert g["map"]["source"] == str(paper / "polar.nc")


def test_mpc_in_a_sea_takes_the_polar_map(run_cli, tmp_path):
    """``prctl mpc --sea jonswap --supervised --polar-map``: the same checks as ``prctl supervise`` before any work
    (a map of another ship: one line, exit 2, no folder), its settings in the run's summary; the polar options
    outside a supervised sea run are refused, not ignored."""
    _, s175 = _write_result(tmp_path)
    _, paper = _write_result(tmp_path, ship="container-2007", Hs=9.0, Tp=13.54, name="paper")
    sea = ["mpc", "--sea", "jonswap", "--supervised", "--Hs", "9", "--Tp", "13.54", "--U", "5.5", "--actuator",
           "tank", "--t-final", "20", "--components", "4"]
    for argv, msg in (([*sea, "--polar-map", str(s175)], "is of ship 's175', not 'container-2007'"),
                      (["mpc", "--exp", "1172", "--actuator", "tank", "--polar-map", str(paper)],
                       "--sea jonswap --supervised only"),
                      (["mpc", "--exp", "1172", "--actuator", "speed", "--controller", "polar"],
                       "--sea jonswap --supervised only")):
        out = tmp_path / "bad"
        rc, err = run_cli([*argv, "--out", str(out)])
        lines = [ln for ln in err.strip().splitlines() if ln.startswith("prctl: error:")]
        assert rc == 2 and len(lines) == 1 and msg in lines[0] and not out.exists(), (argv, err)
    out = tmp_path / "ok"
    rc, err = run_cli([*sea, "--controller", "lqr", "--polar-map", str(paper), "--polar-max-risk", "0.3",
                       "--no-compile", "--out", str(out)])
    assert rc == 0, err
    sup = json.loads((out / "summary.json").read_text())["supervision"]
    assert sup["polar_guidance"]["max_risk"] == 0.3 and isinstance(sup["polar_advice"], list)
