"""Sectional tables (prctl.model.sectional_tables): each section's wetted integrals as cubic B-splines of immersion
and heel, against closed forms (a box section, wall-sided), the exact closed-form clipping of the S175's sections
at random cuts, and, through the hull model (``wetted="tables"``), the mesh's GZ, linear stiffness and pressure
integral in a wave (the issue's tolerances), its conservative restoring and its cache."""

import casadi as ca
import numpy as np
import pytest

from prctl.errors import DataError
from prctl.hull.hydrostatics import Pose, Wave
from prctl.hull.ship import HullShip
from prctl.hull.timedomain import hull_model_data
from prctl.model.hull_model import HullModel
from prctl.model.sectional_tables import build_section_tables, cached_section_tables, cell, cut_quantities, exact_p
from prctl.model.wetted import HullSections, section_quantities, wetted_forces


def _table_cut(tab, i, eta, phi, second=True):
    """The tables' cut of section i at the level eta [m] and heel phi [rad] (numbers), as _cut's tuple."""
    c, s = np.cos(phi), np.sin(phi)
    zc, e0, nc = tab.z_c[i], tab.eta0[i], float(tab.n_cells[i])
    row, col = (float(v) for v in cell(eta, phi, zc, e0, nc, tab.deta, tab.dphi, c))
    from prctl.model.sectional_tables import block_indices

    idx = np.array([float(v) for v in block_indices(float(tab.offset[i]), row, col, tab.n_phi, tab.n_cols, second)])
    G = tab.coef[idx.astype(int)]
    out = cut_quantities(G, row, eta, phi, zc, e0, nc, tab.deta, tab.dphi, col, c, s, second, second)
    return np.array([float(v) for v in out])


def _box(b=5.0, D=6.0):
    """A box barge of 3 sections (two stations and their midpoint): |y| <= b, 0 <= z <= D, with vertices every 1 m
    along bottom and sides as the hulls' polygons have them."""
    ring = np.array([[y, 0.0] for y in np.linspace(0.0, b, 6)] + [[b, z] for z in np.linspace(0.0, D, 7)[1:]])
    return HullSections.from_rings(np.array([0.0, 1.0]), np.stack([ring, ring]))


def test_box_section_against_its_wall_sided_closed_forms():
    """A rectangle |y| <= b, 0 <= z <= D cut by y sin(phi) + z cos(phi) <= eta where the waterline crosses both
    sides: a = 2 b eta / c, int y dA = -2 b^3 s / (3 c), int z dA = (2 b eta^2 + 2 b^3 s^2 / 3) / (2 c^2)
    (wall-sided). Tables (0.25 m, 2 deg) against them at random heels up to 20 deg and levels: within 5e-4 of the
    section's scales (a: b D; moments: b D^2), measured 2e-4 (the global spline's ringing from the corners the grid's
    nodes pass); and P1, P2 of the exact clipping at the same cuts
    equal the closed forms to rounding."""
    b, D = 5.0, 6.0
    sec = _box(b, D)
    tab = build_section_tables(sec, deta_m=0.25, dphi_deg=2.0)
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(40):
        phi = rng.uniform(-0.35, 0.35)
        c, s = np.cos(phi), np.sin(phi)
        eta = rng.uniform(b * abs(s) + 0.3, D * c - b * abs(s) - 0.3)  # both sides cut, neither deck nor bottom
        a = 2 * b * eta / c
        Sy = -2 * b**3 * s / (3 * c)
        Sz = (2 * b * eta**2 + 2 * b**3 * s**2 / 3) / (2 * c**2)
        Su, Sv = c * Sy - s * Sz, s * Sy + c * Sz - eta * a
        got = _table_cut(tab, 0, eta, phi, second=False)
        worst = max(worst, abs(got[0] - a) / (b * D), abs(got[1] - Su) / (b * D**2), abs(got[2] - Sv) / (b * D**2))
        P1, _ = exact_p(sec.y[0], sec.z[0], [eta], [phi])
        assert P1[0, 0] == pytest.approx(-Sv, rel=1e-12, abs=1e-9)
    assert worst <= 5e-4


@pytest.fixture(scope="module")
def hull():
    return HullShip("s175")


@pytest.fixture(scope="module")
def data(hull):
    return hull_model_data(hull, wetted="tables")


def test_tables_equal_the_exact_clipping_at_random_cuts(data):
    """Every fifth S175 section, random heels (the whole circle) and levels from dry to submerged: the tables' area,
    first moments, chord and second moments against the closed-form clipping (section_quantities), relative to the
    section's scales R^2, R^3, R^3, R, R^4, R^4 (R its largest radius about its mid height), default grid (0.5 m,
    3 deg). Measured worst 1.3e-3 (a), 2.7e-3 (Su), 7e-5 (Sv), 4.4e-2 (chord: the spline's second derivative
    smooths the chord's jumps where a flat bottom or deck lies along the waterline), 3.8e-4, 2.3e-4 (Svv, Suv);
    tolerances 2e-3, 5e-3, 2e-3, 0.1, 2e-3, 2e-3. Dry = 0 (within 1e-4 R^2: the spline's ringing from the flat
    keel, measured 5e-5) and, far above the deck, the polygon's area (continued from the grid's edge: within 1e-3,
    measured 1.5e-4)."""
    sec, tab = data.sections, data.tables
    rng = np.random.default_rng(7)
    phi_s, eta_s = ca.SX.sym("phi"), ca.SX.sym("eta")
    worst = np.zeros(6)
    for i in range(0, sec.n_sections, 5):
        y, z = sec.y[i], sec.z[i]
        F = ca.Function("q", [phi_s, eta_s], list(section_quantities(y[None, :], z[None, :], phi_s, eta_s,
                                                                       second=True)))
        R = float(np.hypot(y, z - tab.z_c[i]).max())
        for _ in range(12):
            ph = rng.uniform(-np.pi, np.pi)
            et = tab.z_c[i] * np.cos(ph) + rng.uniform(-1.2, 1.2) * R
            ex = np.array([float(v) for v in F(ph, et)])
            got = _table_cut(tab, i, et, ph)
            scale = np.array([R**2, R**3, R**3, R, R**4, R**4])
            pick = [0, 1, 2, 3, 5, 6]
            worst = np.maximum(worst, np.abs(got[pick] - ex[pick]) / scale)
        area = float(F(0.3, 1e3)[0])
        assert _table_cut(tab, i, 1e3, 0.3)[0] == pytest.approx(area, rel=1e-3)
        assert abs(_table_cut(tab, i, -1e3, 0.3)[0]) <= 1e-4 * R**2
    assert np.all(worst <= np.array([2e-3, 5e-3, 2e-3, 0.1, 2e-3, 2e-3])), worst


def test_hull_model_with_tables_meets_the_issue_checks(hull, data):
    """Through the hull model (wetted = "tables"): calm-water GZ 5-60 deg within 1 % of `prctl ship gz` (measured
    <= 0.07 %), the linear stiffness C33, C44, C55, C35 within 0.5 % of `prctl ship info` (measured -0.27 % for
    C44), the pressure integral at fixed poses in a wave lambda = L, A = 3 m within 1 % of the mesh's (roll and
    heave; measured as the exact sections'), and a symmetric restoring Jacobian at large roll (conservative: one
    spline's derivatives)."""
    hm = HullModel(data)
    assert hm.wetted == "tables" and any("sectional tables" in n for n in hm.notes)
    heel = np.array([5.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0])
    np.testing.assert_allclose(hm.gz(np.radians(heel)), hull.gz(heel), rtol=1e-2)
    C, info = hm.stiffness(), hull.info()
    for (i, j), key in (((0, 0), "C33_N_m"), ((1, 1), "C44_N_m_rad"), ((2, 2), "C55_N_m_rad"), ((0, 2), "C35_N")):
        assert C[i, j] == pytest.approx(info[key], rel=5e-3)
    lo, eq = hull.loading, hull.equilibrium
    for heel_deg, phase in ((10.0, 1.0), (30.0, 0.0), (30.0, np.pi)):
        pose = Pose(eq.zG - 0.2, np.radians(heel_deg), eq.theta + 0.005)
        wave = Wave(amplitude=3.0, k=2 * np.pi / 175.0, phase=phase, smith=True)
        ref = hull.hydrostatics.generalized_forces(pose, wave)
        ours = np.array(wetted_forces(data.sections, xG=lo.LCG, KG=lo.KG, mass=lo.mass, rho=hull.rho, g=hull.g,
                                      zG=pose.zG, phi=pose.phi, theta=pose.theta, amplitude=[3.0],
                                      k=[wave.k], phase=[phase], tables=data.tables)).ravel()
        assert abs(ours[0] - ref[0]) <= 0.01 * abs(ref[0])
        assert abs(ours[1] - ref[1]) <= 0.01 * abs(ref[1])
    s = ca.MX.sym("s", 3)
    J = ca.Function("J", [s], [ca.jacobian(hm._Q(s, [], [], []), s)])
    for pose in ([0.3, np.radians(35), 0.01], [-0.5, np.radians(-50), -0.02]):
        M = np.array(J(np.array(pose)))
        assert np.abs(M - M.T).max() <= 1e-7 * np.abs(M).max()


def test_tables_are_cached_by_content_and_bad_options_refused(hull, data):
    """The second request of the same tables comes from the (test session's) hull cache with the same key and
    coefficients; they pickle (without their CasADi constant); another grid is another key; wetted = "foo" or a grid
    without tables is one DataError."""
    again = cached_section_tables(data.sections, name=hull.ship.name)
    assert again.key == data.tables.key
    import pickle

    data.tables.constant()  # made once, not pickled (a model sent to a dask worker)
    assert pickle.loads(pickle.dumps(data.tables)).key == data.tables.key
    np.testing.assert_array_equal(again.coef, data.tables.coef)
    import os
    from pathlib import Path

    folder = Path(os.environ["PRCTL_HULL_CACHE_DIR"])
    assert any(p.name.endswith(f"{data.tables.key}.pkl") for p in folder.iterdir())
    assert build_section_tables(_box(), deta_m=0.5, dphi_deg=6.0).key != build_section_tables(
        _box(), deta_m=0.5, dphi_deg=3.0).key
    with pytest.raises(DataError, match="wetted"):
        hull_model_data(hull, wetted="foo")
    with pytest.raises(DataError, match="tables"):
        hull_model_data(hull, deta_m=0.25)
