"""Hydrodynamics of a hull: the BEM set-up (capytaine) against published values, the committed S175 tables against a
fresh coarse solve, prctl's Froude-Krylov integral against capytaine's, and Ikeda's simplified method against the
reference implementation's published test value."""

import numpy as np
import pytest

from prctl.hull.bem import solve_bem
from prctl.hull.geometry import Offsets, Section
from prctl.hull.hydrostatics import Hydrostatics, Pose
from prctl.hull.ikeda import IkedaInput, equivalent_damping, ikeda_components, limits
from prctl.hull.ship import HullShip


def _hemisphere_hull(a=1.0):
    """A sphere as offsets (41 stations x 25 points); floating half-submerged (KG = a, the centre)."""
    secs = []
    for x in np.linspace(-0.999 * a, 0.999 * a, 41):
        r = np.sqrt(a * a - x * x)
        t = np.linspace(-np.pi / 2, np.pi / 2, 25)
        y = r * np.cos(t)
        y[[0, -1]] = 0.0
        secs.append(Section(x, np.clip(y, 0.0, None), a + r * np.sin(t)))
    mesh = Offsets(sections=tuple(secs)).mesh(n_side=24, n_x=41)
    V = 2 / 3 * np.pi * a**3
    return Hydrostatics(mesh, mass=1000.0 * V, xG=0.0, KG=a, rho=1000.0, g=9.81), V


def test_floating_hemisphere_against_hulme():
    """Heave added mass and damping of a floating hemisphere against Hulme (1982), J. Fluid Mech. 121, 443-463
    (Table 1; normalised by ρ 2/3 π a³ and ρ 2/3 π a³ ω): through prctl's mesh, clipping, symmetry, lid and sign
    conventions. 2,012 panels: within 3 % (measured 1.5 % on A, 0.7 % on B; the mesh's volume is 0.5 % low)."""
    H, V = _hemisphere_hull()
    ka = np.array([0.5, 1.0, 2.0])
    om = np.sqrt(ka * 9.81)
    r = solve_bem(H, Pose(0.0), om, rho=1000.0, g=9.81)
    M = 1000.0 * V
    np.testing.assert_allclose(r["A"][:, 0, 0] / M, [0.5861, 0.4284, 0.3884], rtol=0.03)
    np.testing.assert_allclose(r["B"][:, 0, 0] / (M * om), [0.3391, 0.2484, 0.1031], rtol=0.03)
    # a body symmetric fore and aft: no heave-pitch coupling
    assert np.all(np.abs(r["A"][:, 0, 2]) < 1e-3 * M)


@pytest.fixture(scope="module")
def s175():
    return HullShip("s175")


def test_committed_s175_tables_are_the_ones_in_use(s175):
    """The committed bem.nc matches the hull, loading and settings (its key), so no run re-solves it."""
    b = s175.bem()
    assert b.get("path", "").endswith("data/ships/s175/bem.nc")
    assert len(b["omega"]) == 30 and b["mesh"]["panels"] == 3658


def test_coarse_solve_agrees_with_the_committed_tables(s175):
    """A fresh solve on a coarser mesh (8 points per half-section, 32 sections: 1,334 panels) against the committed
    tables (3,658 panels) at three frequencies: A33, A44, A55 and B33 within 6 % (measured: 0.6, 4.5, 1.3, 1.0 %;
    the committed tables themselves differ from a 6,944-panel solve by 0.7 % (A33), 1.5 % (A44), 0.8 % (A55))."""
    ref = s175.bem()
    s = dict(s175.bem_settings()) | {"n_side": 8, "n_x": 32, "omega_min": 0.4, "omega_max": 0.8, "n_omega": 3}
    c = s175.bem(settings=s, cache=False)
    for M, i in (("A", 0), ("A", 1), ("A", 2), ("B", 0)):
        r = np.interp(c["omega"], ref["omega"], ref[M][:, i, i])
        np.testing.assert_allclose(c[M][:, i, i], r, rtol=0.06, err_msg=f"{M}{i + 3}{i + 3}")


def test_froude_krylov_equals_capytaines(s175):
    """prctl's linear Froude-Krylov integral (its own clipping and quadrature) against capytaine's on the same
    wetted surface: heave force and pitch moment within 0.5 % of their largest magnitude on the three frequencies
    (measured 0.1 %; near a zero of the force the relative difference grows)."""
    ref = s175.bem()
    from prctl.hull.geometry import Offsets as _O

    geo = s175.geometry
    assert isinstance(geo, _O)
    s = s175.bem_settings()
    lo, eq = s175.loading, s175.equilibrium
    H = Hydrostatics(geo.mesh(n_side=s["n_side"], n_x=s["n_x"]), mass=lo.mass, xG=lo.LCG, KG=lo.KG)
    om = ref["omega"][[3, 10, 18]]
    ours = H.linear_fk(Pose(eq.zG, 0.0, eq.theta), om**2 / 9.81)
    for i in (0, 2):
        theirs = ref["F_FK"][[3, 10, 18], i]
        assert np.all(np.abs(ours[:, i] - theirs) <= 5e-3 * np.abs(theirs).max())


def test_s175_natural_periods_against_mss_capytaine(s175):
    """MSS-Capytaine's published undamped natural periods 7.556 / 18.014 / 7.090 s (15,684 panels; potential damping
    only; vessels_capytaine/s175_mgf/README.md) within 2.5 % (measured −1.5, +0.2, +1.7 %: 3,658 panels, and prctl's
    own hydrostatics, C44 +0.7 %)."""
    p = s175.info()["natural_periods_s"]
    assert p["heave"] == pytest.approx(7.556, rel=0.025)
    assert p["roll"] == pytest.approx(18.014, rel=0.025)
    assert p["pitch"] == pytest.approx(7.090, rel=0.025)


# ------------------------------------------------------------------------------------------------- Ikeda
def _reference_case():
    """rolldecay-estimators' tests/test_simplified_ikeda.py: L/B 6, B/d 4, C_b 0.65, C_m 0.98, φ_a 10°, bilge keels
    0.025 B x 0.2 L, OG/d −0.2, ω̂ 0.6, L_pp 300 m."""
    L = 300.0
    B = L / 6
    d = B / 4
    h = IkedaInput(L=L, B=B, d=d, C_b=0.65, C_mid=0.98, OG=-0.2 * d, l_BK=0.2 * L, b_BK=0.025 * B)
    return h, 0.6 / np.sqrt(B / 2 / 9.81)


def test_simplified_ikeda_against_the_reference_implementation():
    """Published total B̂44 = 0.010156148773301035 (rolldecay-estimators, commit c74642c, test_simplified_ikeda.py)
    includes the formula's wave component B̂_W = 0.0034935358308644145 (that implementation's value for the same
    case), which prctl replaces by the BEM: friction + eddy + bilge keels must equal the rest, and each component
    the reference's (B̂_F 1.4879808625735649e-05, B̂_E 0.000995030188648203, B̂_BK 0.0056527), to 1e-9."""
    h, w = _reference_case()
    c = ikeda_components(h, w, 10.0)
    assert c["B_F"] + c["B_E"] + c["B_BK"] == pytest.approx(0.010156148773301035 - 0.0034935358308644145, abs=1e-12)
    assert c["B_F"] == pytest.approx(1.4879808625735649e-05, rel=1e-9)
    assert c["B_E"] == pytest.approx(0.000995030188648203, rel=1e-9)
    assert c["B_BK"] == pytest.approx(0.0056527, rel=1e-4)
    assert limits(h, w) == []


def test_ikeda_limits_and_linearisation():
    h, w = _reference_case()
    bad = IkedaInput(**{**h.__dict__, "C_b": 0.45})
    assert any(m.startswith("C_b = 0.45") for m in limits(bad, w))
    assert any(m.startswith("omega_hat") for m in limits(h, 3.0 * w))
    # a pure quadratic eddy term (no bilge keels, no speed): the fit is exact and its linear part is the friction's
    h0 = IkedaInput(**{**h.__dict__, "l_BK": 0.0, "b_BK": 0.0})
    e = equivalent_damping(h0, w)
    assert e["fit_residual"] < 1e-9
    nd = h.rho * h.L * h.B * h.d * h.C_b * h.B**2 * np.sqrt(2 * h.g / h.B)
    assert e["B44_viscous"] == pytest.approx(ikeda_components(h0, w, 10.0)["B_F"] * nd, rel=1e-9)
