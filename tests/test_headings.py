"""Every heading: the hull model in oblique and following seas, and the polar chart of risk (issue: every heading).

Independent truths: the mesh's pressure integral (:meth:`Hydrostatics.generalized_forces`, exact in Y across the
beam) for the sections' oblique forces; the BEM's linear excitation for the model's small-amplitude excitation;
port-starboard symmetry; the mesh's GM in waves for the quasi-static (ω_e → 0) verdict; the exact binomial
interval of scipy."""

import csv
import json

import casadi as ca
import numpy as np
import pytest

from prctl.hull.hydrostatics import Pose, Wave
from prctl.hull.ship import HullShip, load_model
from prctl.model.third_order import Condition
from prctl.model.wetted import wetted_forces
from prctl.stability.hull_floquet import hull_floquet, roll_state_indices


@pytest.fixture(scope="module")
def hull():
    return HullShip("s175")


@pytest.fixture(scope="module")
def hm():
    return load_model("s175", family="hull")


def _sections_Q(hm, pose, wave, chi):
    d = hm.data
    k = wave.k
    return np.array(ca.Function("Q", [], [wetted_forces(
        d.sections, xG=d.xG, KG=d.KG, mass=d.mass, rho=d.rho, g=d.g, zG=pose.zG, phi=pose.phi, theta=pose.theta,
        amplitude=[wave.amplitude], k=[k], phase=[wave.phase], kx=[-k * np.cos(chi)], ky=[-k * np.sin(chi)],
        smith=wave.smith)])()["o0"]).ravel()


@pytest.mark.parametrize("chi_deg,heel_deg,phase,smith", [(135.0, 20.0, 1.0, False), (90.0, 0.0, 2.0, False),
                                                          (135.0, 20.0, 1.0, True), (150.0, 10.0, 0.0, True),
                                                          (60.0, 30.0, np.pi, True)])
def test_oblique_forces_equal_the_pressure_integral(hull, hm, chi_deg, heel_deg, phase, smith):
    """The wave part (Q in the wave minus Q in calm water at the same pose) of the sections' forces in an oblique
    wave of length 350 m (2 L_pp), A = 1.5 m, against the mesh's pressure integral, which takes the wave exactly in
    Y. Tolerances as measured plus margin: hydrostatic pressure under the profile (the tangent-plane cut alone;
    its error is the surface's curvature across the beam, (k_y B/2)²/6 <= 0.9 %): heave 1 %, roll moment 2 % of the
    larger of itself and 1 % of m g B; with the Smith effect (the decay at the wetted centroid, the lateral decay
    to leading order): 3 % and 6 %."""
    H = hull.hydrostatics
    eq = hull.equilibrium
    chi = np.radians(chi_deg)
    pose = Pose(eq.zG - 0.2, np.radians(heel_deg), eq.theta + 0.003)
    wave = Wave(amplitude=1.5, k=2 * np.pi / 350.0, phase=phase, smith=smith, heading=chi)
    calm = Wave(amplitude=0.0, k=1.0, heading=chi)
    ref = H.generalized_forces(pose, wave) - H.generalized_forces(pose, calm)
    ours = _sections_Q(hm, pose, wave, chi) - _sections_Q(hm, pose, calm, chi)
    W, B = hm.data.mass * hm.data.g, 25.4
    tz, tr = (0.01, 0.02) if not smith else (0.03, 0.06)
    assert abs(ours[0] - ref[0]) <= tz * abs(ref[0])
    assert abs(ours[1] - ref[1]) <= tr * max(abs(ref[1]), 0.01 * W * B)


def test_head_seas_through_the_oblique_path_equal_the_head_sea_model(hm):
    """At chi = 180 deg the oblique sea function (tilted cuts, lateral gradients, roll excitation) equals the
    head-sea one to 1e-9 relative at states away from equilibrium; so does the sections' force with explicit
    kx = k, ky = 0 against the default (head seas)."""
    from prctl.seas import spectra as seas
    sea = seas.Jonswap(6.0, 10.0).realise(3, seed=4)
    p, _, _, oblique = hm.sea_parameters(sea.amplitude, sea.omega, sea.phase, 4.0, chi=np.pi)
    assert not oblique and np.all(p[2:-1].reshape(3, -1)[:, 3] == 0.0)  # ky exactly 0 (p ends with U)
    f_head, f_obl = hm.sea_function(3), hm.sea_function(3, oblique=True)
    rng = np.random.default_rng(0)
    for _ in range(3):
        x = np.zeros(hm.n_states)
        x[:7] = [0.4, 0.35, 0.02, -0.3, 0.05, 0.004, 17.0]
        x[7:] = rng.normal(scale=1e3, size=hm.n_radiation + hm.n_speed)  # radiation and speed memory
        a = np.array(f_head(x, 0.0, p)).ravel()
        b = np.array(f_obl(x, 0.0, p)).ravel()
        np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-9 * np.abs(a).max())


def test_roll_excitation_vanishes_along_the_hull(hm):
    """Port-starboard symmetry: no roll excitation in head or following seas (exactly zero), but some in oblique
    ones; chi and 360 - chi have opposite roll excitation and equal heave and pitch excitation."""
    om = np.array([0.4, 0.6, 0.9])
    for chi in (0.0, np.pi):
        F, _ = hm.diffraction_at(om, chi)
        assert np.all(F[:, 1] == 0.0)
    F90, _ = hm.diffraction_at(om, np.radians(120.0))
    F270, _ = hm.diffraction_at(om, np.radians(240.0))
    assert np.all(np.abs(F90[:, 1]) > 1e5)
    np.testing.assert_allclose(F270[:, 1], -F90[:, 1], rtol=1e-12)
    np.testing.assert_allclose(F270[:, [0, 2]], F90[:, [0, 2]], rtol=1e-12)


def test_small_amplitude_excitation_is_the_bem_excitation(hull, hm):
    """In oblique seas the model's excitation per metre of amplitude at the calm equilibrium (the exact
    derivative of the sections' pressure forces plus the diffraction and the linear correction the model adds)
    equals the BEM's Froude-Krylov + diffraction force at its grid points (heave, roll, pitch), to 1e-6 of its
    largest entry: the signs, phases and heading interpolation of the whole excitation path."""
    bh = hull.bem_headings()
    j = int(np.flatnonzero(np.isclose(np.degrees(bh["headings"]), 120.0))[0])
    idx = [6, 12, 18]
    om = bh["omega"][idx]
    chi = bh["headings"][j]
    lin = hm.linear_froude_krylov(om, [chi])[:, 0]
    extra, _ = hm.diffraction_at(om, chi)
    model = lin + extra
    bem = (bh["F_FK"] + bh["F_D"])[idx, j, 1:4]
    for c in range(3):
        np.testing.assert_allclose(model[:, c], bem[:, c], atol=1e-6 * np.abs(bem[:, c]).max())


def test_mirror_headings_give_mirror_motions(hm):
    """The right-hand side at chi and 360 - chi with the roll states mirrored (phi, phi_dot and the roll
    radiation states negated): heave and pitch rates equal, roll rates opposite, to 1e-9."""
    from prctl.seas import spectra as seas
    sea = seas.Jonswap(6.0, 11.0).realise(2, seed=2)
    pa, *_ = hm.sea_parameters(sea.amplitude, sea.omega, sea.phase, 3.0, chi=np.radians(120.0))
    pb, *_ = hm.sea_parameters(sea.amplitude, sea.omega, sea.phase, 3.0, chi=np.radians(240.0))
    f = hm.sea_function(2, oblique=True)
    x = np.zeros(hm.n_states)
    x[:7] = [0.3, 0.2, 0.01, -0.2, 0.03, 0.002, 9.0]
    x[7:] = np.linspace(-2e3, 2e3, hm.n_radiation + hm.n_speed)  # radiation and speed memory (heave-pitch)
    roll = roll_state_indices(hm)
    xm = x.copy()
    xm[roll] *= -1
    a = np.array(f(x, 0.0, pa)).ravel()
    b = np.array(f(xm, 0.0, pb)).ravel()
    sign = np.ones(hm.n_states)
    sign[roll] = -1
    sign[[1, 4]] = -1
    np.testing.assert_allclose(b, sign * a, rtol=1e-9, atol=1e-9 * np.abs(a).max())


def test_following_seas_encounter_is_signed(hm):
    """The encounter phase rate is omega - k U cos chi with its sign: positive when the waves overtake the ship,
    negative when the ship overtakes them (no absolute value in the physics); head seas unchanged."""
    om, U = 0.6, 5.0
    k = om**2 / hm.data.g
    for chi, expect in ((0.0, om - k * U), (np.pi, om + k * U)):
        p, _ = hm.parameters_many([Condition(omega=om, U=U, A_w=1.0, chi=chi)])[0]
        assert p[2] == pytest.approx(expect, rel=1e-12)
        assert p[9] == pytest.approx(-k * np.cos(chi), rel=1e-12)
    p, _ = hm.parameters_many([Condition(omega=0.9, U=12.0, A_w=1.0, chi=0.0)])[0]
    assert p[2] == pytest.approx(0.9 - 0.9**2 / hm.data.g * 12.0, rel=1e-12) and p[2] < 0
    with pytest.raises(Exception, match="across the hull"):
        hm.parameters_many([Condition(omega=om, U=U, A_w=1.0, chi=np.radians(150.0))])


def test_riding_the_wave_is_quasi_static(hull, hm):
    """A following wave of half the ship's length at its celerity (omega_e = 0): no division by omega_e, the
    verdict is the frozen wave's, and its least roll stiffness equals the mesh's least GM over the crest positions
    (`HullShip.gm_in_waves` with the Smith effect, balanced in sinkage and trim) within 2 % of the GM range."""
    lam = 87.5
    om = np.sqrt(2 * np.pi * hm.data.g / lam)
    U = hm.data.g / om  # the celerity
    H = 4.0
    r = hull_floquet(hm, [Condition(omega=om, U=U, A_w=H / 2, chi=0.0)])[0]
    assert r.regime == "quasi-static" and r.period_s > 1e6
    ref = hull.gm_in_waves(wavelength_m=lam, height_m=H, n=36, smith=True)
    gm = ref.GM_m
    assert r.gm_min_m == pytest.approx(float(gm.min()), abs=0.02 * float(gm.max() - gm.min()))
    assert r.unstable == bool(gm.min() < 0)


def test_polar_cli_map_and_guidance(run_cli, tmp_path, monkeypatch):
    """The interface of the checks on a tiny map (interpreted, seconds): polar.csv with the documented columns
    (csv.DictReader), summary.json's keys, the mirror heading equal to its mirror's row, the head-sea column equal
    to `hull_exceedance` at the same seeds exactly, Clopper-Pearson bounds as scipy's beta quantiles, guidance.json
    with --at; bad input exits 2 before any work with no output folder."""
    from scipy.stats import beta

    from prctl.analysis.polar import PolarSpec, hull_exceedance

    monkeypatch.setenv("PRCTL_NO_JIT", "1")
    out = tmp_path / "polar"
    argv = ["polar", "--ship", "s175", "--Hs", "6", "--Tp", "11", "--speeds", "0,4", "--headings", "180,90,270",
            "--hours", "0.0025", "--realisations", "2", "--components", "2", "--threshold-deg", "1", "--seed", "3",
            "--at", "4,180", "--max-risk", "0.5", "--out", str(out)]
    rc, err = run_cli(argv)
    assert rc == 0, err
    with open(out / "polar.csv") as f:
        rows = list(csv.DictReader(f))
    assert {"speed_m_s", "heading_deg", "p_exceed", "p_low", "p_high"} <= set(rows[0])
    assert len(rows) == 6
    s = json.loads((out / "summary.json").read_text())
    for k, v in {"ship": "s175", "model": "hull", "Hs_m": 6.0, "Tp_s": 11.0, "threshold_deg": 1.0, "hours": 0.0025,
                 "realisations": 2, "seed": 3}.items():
        assert s[k] == v
    assert len(s["sway_yaw_neglect"]["ratio_at_omega_0"]) == 13
    by = {(float(r["speed_m_s"]), float(r["heading_deg"])): r for r in rows}
    for U in (0.0, 4.0):
        a, b = by[U, 90.0], by[U, 270.0]
        assert float(b["mirror_of_deg"]) == 90.0 and a["mirror_of_deg"] == "" and a["p_exceed"] == b["p_exceed"]
        assert a["max_max_roll_deg"] == b["max_max_roll_deg"]
    hm = load_model("s175", family="hull")
    spec = PolarSpec(ship="s175", Hs=6.0, Tp=11.0, speeds_m_s=(0.0, 4.0), headings_deg=(180.0,), hours=0.0025,
                     realisations=2, n_components=2, threshold_deg=1.0, seed=3)
    ex = hull_exceedance(hm, spec, 4.0, 180.0, compiled=False)
    r = by[4.0, 180.0]
    assert float(r["p_exceed"]) == ex["p_exceed"]
    assert float(r["max_max_roll_deg"]) == pytest.approx(float(ex["max_roll_deg"].max()), rel=1e-7)
    k, n = int(r["exceeded"]), int(r["realisations"])
    lo = 0.0 if k == 0 else beta.ppf(0.025, k, n - k + 1)
    hi = 1.0 if k == n else beta.ppf(0.975, k + 1, n - k)
    assert float(r["p_low"]) == pytest.approx(lo, abs=1e-7) and float(r["p_high"]) == pytest.approx(hi, abs=1e-7)
    g = json.loads((out / "guidance.json").read_text())
    assert g["at"] == {"speed_m_s": 4.0, "heading_deg": 180.0} and g["max_risk"] == 0.5
    # safe is judged by the interval's upper end: 2 realisations give at least 0.84 (> 0.5), so no cell is safe
    assert g["safe"] is None and "2 realisations" in g["reason"] and g["at_cell"]["p_high"] >= 0.84
    assert (out / "polar.png").stat().st_size > 1000
    # a regular wave across the hull through `prctl simulate --model hull` keeps its own condition
    sim = tmp_path / "sim"
    rc, err = run_cli(["simulate", "--ship", "s175", "--model", "hull", "--omega", "0.5", "--U", "3", "--A-w", "1",
                       "--chi-deg", "120", "--t-final", "4", "--h", "0.5", "--out", str(sim)])
    assert rc == 0, err
    c = json.loads((sim / "summary.json").read_text())["condition"]
    assert c["A_w_m"] == 1.0 and c["chi_deg"] == 120.0
    for bad_argv in (["--headings", "180,400"], ["--speeds", "-1,3"], ["--speeds", "0,40"], ["--at", "3"],
                     ["--format", "gif"], ["--threshold-deg", "70"], ["--max-risk", "0.3", "--at", "1,2,3"]):
        bad = tmp_path / "bad"
        base = ["polar", "--ship", "s175", "--Hs", "6", "--Tp", "11", "--speeds", "0,3", "--headings", "180",
                "--out", str(bad)]
        a = base.copy()
        for i in range(0, len(bad_argv), 2):
            if bad_argv[i] in a:
                a[a.index(bad_argv[i]) + 1] = bad_argv[i + 1]
            else:
                a += bad_argv[i:i + 2]
        rc, err = run_cli(a)
        assert rc == 2 and err.startswith("prctl: error:") and len(err.strip().splitlines()) == 1, (a, err)
        assert not bad.exists()


def test_sway_yaw_neglect_is_measured(hull, hm):
    """The 3-DOF model's neglect of sway and yaw, measured linearly: in beam seas at omega_0 the 3-DOF roll
    response is well below the 5-DOF one (the sway coupling), undefined (NaN) along the hull, and with sway
    added the ratio is nearer 1 in beam seas (sway carries most of the coupling)."""
    from prctl.hull.timedomain import sway_yaw_neglect

    r = sway_yaw_neglect(hull, hm)
    hd = list(np.round(r["headings_deg"]))
    beam = r["at_omega_0"][hd.index(90.0)]
    assert 0.2 < beam < 0.8
    assert np.isnan(r["at_omega_0"][hd.index(0.0)]) and np.isnan(r["at_omega_0"][hd.index(180.0)])
    assert abs(r["at_omega_0_with_sway"][hd.index(90.0)] - 1) < abs(beam - 1)


def test_polar_map_survives_a_killed_dask_worker(hm, tmp_path, monkeypatch):
    """A dask worker killed in the middle of a map (after the first cell is recorded): the map completes, every
    cell is recorded once (cells.csv), and the rows equal the undisturbed serial run (interpreted functions, so
    the workers compile nothing)."""
    distributed = pytest.importorskip("distributed")
    import os

    from prctl.analysis.polar import PolarSpec, polar_map

    monkeypatch.setenv("PRCTL_NO_JIT", "1")
    spec = PolarSpec(ship="s175", Hs=6.0, Tp=10.6, speeds_m_s=(0.0, 3.0, 6.0, 9.0), headings_deg=(180.0,),
                     hours=0.0025, realisations=1, n_components=2, threshold_deg=1.0)
    serial = polar_map(hm, spec, tmp_path / "serial", compiled=False)
    killed = []
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        with distributed.Client(cl) as c:
            def kill(done, total):
                if done == 1 and not killed:
                    w = sorted(c.scheduler_info()["workers"])[0]
                    killed.append(w)
                    try:
                        c.run(os._exit, 1, workers=[w], wait=False)
                    except Exception:  # noqa: BLE001 - the worker dies under the call
                        pass

            par = polar_map(hm, spec, tmp_path / "dask", scheduler=cl.scheduler_address, compiled=False,
                            progress=kill)
    assert killed
    with open(tmp_path / "dask" / "cells.csv") as f:
        points = [r["point"] for r in csv.DictReader(f)]
    assert sorted(points) == [str(i) for i in range(4)]
    keys = ("speed_m_s", "heading_deg", "p_exceed", "exceeded", "max_max_roll_deg", "median_max_roll_deg")
    assert [tuple(r[k] for k in keys) for r in par.rows] == [tuple(r[k] for k in keys) for r in serial.rows]
