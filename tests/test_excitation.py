"""The parametric excitation along an upright orbit (prctl.analysis.excitation, issue 29): the harmonics against a
synthetic signal, the 3rd-order stiffness against the model's own restoring (CasADi's derivative of
``ShipModel.restoring_expr``) and its first harmonic against the closed form from its coefficients, the exact
stiffness of the wetted-hull forces against a box's closed form (calm water) and against a central difference of the
mesh's pressure integral (``Hydrostatics.generalized_forces``, an independent discretisation) in a wave, and the
upright orbit of the paper's model against its linear frequency response."""

from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from prctl._runtime.cache import FunctionCache
from prctl.analysis.excitation import exact_roll_stiffness, harmonics, taylor_roll_stiffness, upright_orbit
from prctl.errors import ConditionError
from prctl.model.coefficients import COEFFICIENT_NAMES
from prctl.model.third_order import Condition, ShipModel
from prctl.model.wetted import HullSections

N = 32
PSI = 2 * np.pi * np.arange(N) / N


def test_harmonics_of_a_synthetic_signal():
    """3 + 2 cos(psi + 0.7) + 0.5 cos(2 psi): mean 3, c1 = 2 e^{0.7 i}, |c2| 0.5, to rounding; bad grids refused."""
    v = 3 + 2 * np.cos(PSI + 0.7) + 0.5 * np.cos(2 * PSI)
    H = harmonics(v, PSI + 4 * np.pi)
    assert H["mean"] == pytest.approx(3.0, abs=1e-12)
    assert H["first"] == pytest.approx(2 * np.exp(0.7j), abs=1e-12)
    assert H["second"] == pytest.approx(0.5, abs=1e-12)
    with pytest.raises(ConditionError):
        harmonics(v, np.linspace(0, 2 * np.pi, N))  # includes the end point: not one period
    with pytest.raises(ConditionError):
        harmonics(v[:3], PSI[:3])


@pytest.fixture(scope="module")
def paper():
    return ShipModel()


def test_taylor_stiffness_is_the_models_own_restoring(paper):
    """taylor_roll_stiffness equals dK/dphi at phi = 0 of the paper model's restoring_expr (its eqs. (31)-(35),
    the CasADi derivative of the model itself) at random (z, theta, psi): relative 1e-12."""
    c, _ = paper.parameters(Condition(omega=0.464, U=5.4806, A_w=2.5))
    s, q = ca.SX.sym("s", 3), ca.SX.sym("q", 2)
    nc = c.size - 2
    w = paper.wave_signals_expr(q[0], q[1], ca.DM(c[:nc]), 2.5)
    dK = ca.Function("dK", [s, q], [ca.jacobian(paper.restoring_expr(s, w)[1], s)[1]])
    k = dict(zip(COEFFICIENT_NAMES, c[:nc], strict=True))
    rng = np.random.default_rng(3)
    for z, th, ps in zip(rng.uniform(-1, 1, 5), rng.uniform(-0.03, 0.03, 5), rng.uniform(0, 2 * np.pi, 5),
                         strict=True):
        ref = float(dK([z, 0.0, th], [np.cos(ps), np.sin(ps)]))
        ours = float(taylor_roll_stiffness(paper.restoring, k["K_wph_c"], k["K_wph_s"], 2.5, z, th, ps))
        assert ours == pytest.approx(ref, rel=1e-12)


def test_taylor_first_harmonic_is_the_closed_form(paper):
    """On an orbit z = Re[zh e^{i psi}], theta = Re[th e^{i psi}] the stiffness's first harmonic is
    K_zphi zh + K_phitheta th + A_w (K_wph_c - i K_wph_s) (the quadratic terms give only the mean and the second
    harmonic) and its mean K_phi + (K_zzphi |zh|^2 + K_thth phi |th|^2) / 4 + K_zphth Re(zh conj th) / 2: to 1e-9."""
    r = dict(paper.restoring) | {"K_zphth": 3.0e8}
    zh, th, A, c, s = 0.6 * np.exp(-2.5j), 0.025 * np.exp(0.8j), 2.5, 1.2e8, -1.5e8
    z = (zh * np.exp(1j * PSI)).real
    t = (th * np.exp(1j * PSI)).real
    H = harmonics(taylor_roll_stiffness(r, c, s, A, z, t, PSI), PSI)
    first = r["K_zph"] * zh + r["K_phth"] * th + A * (c - 1j * s)
    mean = r["K_ph"] + (r["K_zzph"] * abs(zh) ** 2 + r["K_ththph"] * abs(th) ** 2) / 4 + r["K_zphth"] * (
        zh * np.conj(th)).real / 2
    assert H["first"] == pytest.approx(first, rel=1e-9)
    assert H["mean"] == pytest.approx(mean, rel=1e-9)


def _box(L=100.0, B=20.0, D=12.0, KG=6.0, T=5.0, rho=1025.0, g=9.81):
    ring = np.array([[0.0, 0.0], [B / 2, 0.0], [B / 2, D]])
    sec = HullSections.from_rings(np.array([-L / 2, L / 2]), np.array([ring, ring]))
    mass = rho * L * B * T
    data = SimpleNamespace(sections=sec, xG=0.0, KG=KG, mass=mass, rho=rho, g=g, zG_eq=KG - T, theta_eq=0.0)
    return SimpleNamespace(data=data, functions=FunctionCache())


def test_exact_stiffness_of_a_box_in_calm_water():
    """A wall-sided box (L 100, B 20, D 12 m, KG 6 m, T 5 m) at heave offsets z: -dQ_phi/dphi = rho g L (B^3/12 +
    B d (d/2 - KG)), d = T + z (metacentric height times displacement, exact for a wall-sided section while neither
    deck nor bilge meets the water): relative 1e-9."""
    box = _box()
    d = box.data
    z = np.array([-1.0, 0.0, 0.5, 2.0])
    ours = exact_roll_stiffness(box, z, np.zeros_like(z), np.zeros_like(z), A_w=0.0, k=0.01)
    dd = 5.0 + z
    ref = d.rho * d.g * 100.0 * (20.0**3 / 12 + 20.0 * dd * (dd / 2 - d.KG))
    np.testing.assert_allclose(ours, ref, rtol=1e-9)


def test_exact_stiffness_in_a_wave_is_the_mesh_pressure_derivative():
    """The S175's sections in a wave lambda = L_pp, A = 3 m with the Smith effect, at a heaved and trimmed pose, crest
    and trough amidships: -dQ_phi/dphi at phi = 0 against a central difference (+-1 deg) of the mesh's pressure
    integral (Hydrostatics.generalized_forces, triangles clipped at the surface: another discretisation; the forces
    agree within 1 %, tests/test_hull_model.py). Measured: <= 0.1 % (calm 2.55e8, crest 2.69e8, trough 3.60e8 N m/rad:
    the wave's effect is 6-40 times the tolerance); tolerance 0.5 % (the sections take the Smith decay at each
    section's centroid; the difference's cubic truncation over 1 deg: ~0.04 %)."""
    from prctl.hull.hydrostatics import Pose, Wave
    from prctl.hull.ship import HullShip
    from prctl.hull.timedomain import _equilibrium, hull_sections

    hull = HullShip("s175")
    lo, eq, H = hull.loading, hull.equilibrium, hull.hydrostatics
    sec = hull_sections(hull)
    zG, th0 = _equilibrium(sec, lo, hull.rho, hull.g, (eq.zG, eq.theta))
    model = SimpleNamespace(data=SimpleNamespace(sections=sec, xG=lo.LCG, KG=lo.KG, mass=lo.mass, rho=hull.rho,
                                                 g=hull.g, zG_eq=zG, theta_eq=th0), functions=FunctionCache())
    k = 2 * np.pi / 175.0
    dphi = np.radians(1.0)
    for phase in (0.0, np.pi):
        z, th = 0.3, -0.004
        ours = float(exact_roll_stiffness(model, z, th, phase, A_w=3.0, k=k))
        wave = Wave(amplitude=3.0, k=k, phase=phase, smith=True)
        q = [H.generalized_forces(Pose(zG - z, sg * dphi, th0 + th), wave)[1] for sg in (1, -1)]
        ref = -(q[0] - q[1]) / (2 * dphi)
        assert ours == pytest.approx(ref, rel=0.005)


def test_upright_orbit_of_the_paper_model_is_its_linear_response(paper):
    """The paper's model at A_w = 0.05 m (the heave-pitch quadratic terms then ~1e-3 of the linear ones): the orbit's
    first harmonic of z and theta against the linear solution of eq. (2), [-w^2 (M + A) + i w B + C] s = F, with the
    model's own matrices at the condition: measured 1e-4; tolerance 0.2 % (RK4 at 32 steps per period: phase error
    ~ (h w)^4 / 120 ~ 1e-5; the rest is the hull-wave products and the quadratic terms, ~A_w k ~ 1e-3)."""
    cond = Condition(omega=0.464, U=5.4806, A_w=0.05)
    o = upright_orbit(paper, cond, per_period=32, periods=20)
    assert o["roll_max"] == 0.0
    c, _ = paper.parameters(cond)
    k = dict(zip(COEFFICIENT_NAMES, c, strict=False))
    r, m = paper.restoring, paper.rigid
    w = cond.omega_e
    M = np.array([[m["m"] + k["A33"], k["A35"]], [k["A53"], m["I_y"] + k["A55"]]])
    Bm = np.array([[k["B33"], k["B35"]], [k["B53"], k["B55"]]])
    C = np.array([[r["Z_z"], r["Z_th"]], [r["M_z"], r["M_th"]]])
    F = cond.A_w * np.array([k["F3_re"] + 1j * k["F3_im"], k["F5_re"] + 1j * k["F5_im"]])
    s = np.linalg.solve(-w**2 * M + 1j * w * Bm + C, F)
    zh = harmonics(o["z"], o["psi"])["first"]
    thh = harmonics(o["theta"], o["psi"])["first"]
    assert zh == pytest.approx(s[0], rel=2e-3)
    assert thh == pytest.approx(s[1], rel=2e-3)
