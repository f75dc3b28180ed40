"""The ship as an FMU: fmpy (its own CVODE) against prctl's CVODES on the experiments, the model description
validated by fmpy, the data's range as the parameters' min/max, and the refused options."""

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")

from prctl.simulation.simulator import simulate  # noqa: E402


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    from prctl.app.cli import main

    p = tmp_path_factory.mktemp("fmu") / "ship.fmu"
    assert main(["export-fmu", "--out", str(p)]) == 0
    return p


def test_fmu_validates_and_declares_units_and_range(fmu, model):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    v = {x.name: x for x in md.modelVariables}
    r = model.coefficients.range
    assert (float(v["omega"].min), float(v["omega"].max)) == (r.omega_min, r.omega_max)
    assert (float(v["U"].min), float(v["U"].max)) == (r.U_min, r.U_max)
    for n, u in (("z", "m"), ("phi", "rad"), ("theta", "rad"), ("z_dot", "m/s"), ("phi_dot", "rad/s"),
                 ("omega", "rad/s"), ("U", "m/s"), ("A_w", "m"), ("chi", "rad"), ("K_u", "N.m")):
        assert v[n].unit == u, n
    assert v["K_u"].causality == "input" and v["phi"].causality == "output"


@pytest.mark.parametrize("exp", [1172, 1174, 1173])
def test_fmu_equals_prctl(fmu, model, exp):
    """The roll series of fmpy's CVODE on the FMU against prctl's CVODES, both at rtol 1e-10, within 1e-3 of its
    peak over 1000 s (the interface of the issue: start values omega, U, A_w, z, phi)."""
    c = model.condition(exp)
    res = fmpy.simulate_fmu(str(fmu), start_values={"omega": c.omega, "U": c.U, "A_w": c.A_w, "z": c.z0,
                                                    "phi": c.phi0}, stop_time=1000.0, output=["phi", "extrapolated"],
                            relative_tolerance=1e-10, output_interval=1.0)
    ref = simulate(model, c, t_final=1000.0, h=1.0, method="cvodes", rtol=1e-10, atol=1e-12)
    phi = np.interp(ref.time, res["time"], res["phi"])
    assert np.abs(phi - ref.phi).max() <= 1e-3 * np.abs(ref.phi).max()
    assert np.all(res["extrapolated"] == 0.0)


def test_refused_options(tmp_path, run_cli):
    rc, err = run_cli(["export-fmu", "--fmi", "2", "--out", str(tmp_path / "a.fmu")])
    assert rc == 2 and "FMI 2 is not available" in err
    rc, err = run_cli(["export-fmu", "--kind", "co-simulation", "--out", str(tmp_path / "a.fmu")])
    assert rc == 2 and "model-exchange FMUs only" in err
    rc, err = run_cli(["export-fmu", "--out", str(tmp_path / "a.zip")])
    assert rc == 2 and ".fmu" in err
    rc, err = run_cli(["export-fmu", "--ship", "nosuchship", "--out", str(tmp_path / "a.fmu")])
    assert rc == 2 and "unknown ship" in err
    assert not list(tmp_path.iterdir())  # nothing half-written


def test_utank_fmu_equals_prctls_plant(tmp_path, model):
    """The ship with the active U-tank (states tau, tau_dot; input u_pump) as an FMU against prctl's plant
    (ControlledShip 'utank') integrated by CVODES, pump off, from a 5-degree roll at experiment 1172's wave: the roll
    series within 1e-3 of its peak over 400 s (both rtol 1e-10)."""
    import casadi as ca

    from prctl.app.cli import main
    from prctl.plant.actuated_ship import ControlledShip

    p = tmp_path / "utank.fmu"
    assert main(["export-fmu", "--actuator", "utank", "--out", str(p)]) == 0
    pl = ControlledShip(model, "utank")
    c = model.condition(1172)
    x0 = pl.initial_state(c)
    x0[1] = np.radians(5.0)
    xs, ps = ca.MX.sym("x", pl.nx), ca.MX.sym("p", pl.np)
    integ = ca.integrator("I", "cvodes", {"x": xs, "p": ps, "ode": pl.f(xs, ca.DM.zeros(pl.nu), ps)}, 0.0,
                          np.arange(1.0, 401.0), {"reltol": 1e-10, "abstol": 1e-12})
    phi = np.concatenate([[x0[1]], np.array(integ(x0=x0, p=pl.parameters(c))["xf"])[1]])
    r = fmpy.simulate_fmu(str(p), start_values={"omega": c.omega, "U": c.U, "A_w": c.A_w, "z": c.z0,
                                                "phi": float(x0[1])}, stop_time=400.0, output=["phi", "tau"],
                          relative_tolerance=1e-10, output_interval=1.0)
    fphi = np.interp(np.arange(0.0, 401.0), r["time"], r["phi"])
    assert np.abs(fphi - phi).max() <= 1e-3 * np.abs(phi).max()
    assert np.abs(r["tau"]).max() > 0  # the tank fluid moves


def _rk4(f, x, h):
    k1 = f(x)
    k2 = f(x + h / 2 * k1)
    k3 = f(x + h / 2 * k2)
    k4 = f(x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def test_closed_loop_through_the_fmu_equals_prctls(fmu, model):
    """A state-feedback roll-moment controller (ideal tank, u = −K[φ, φ̇] saturated at its maximum, held for
    Ts = 2 s; labelled state feedback: it reads the state) stepping the FMU in fmpy (FMI 3 calls: set states and
    input, get derivatives; RK4, h = 0.5 s) against the same loop on prctl's plant ('tank', the same RK4): the roll
    series equal to 1e-9 of their peak over 600 s of experiment 1172, and the controller keeps the roll small."""
    from ctypes import POINTER, c_double

    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Model

    from prctl.plant.actuated_ship import ControlledShip

    c = model.condition(1172)
    pl = ControlledShip(model, "tank")
    umax = pl.input_scale()[0]
    w0 = model.roll_natural_frequency()
    K = np.array([0.5, 2.0 / w0]) * umax / np.radians(5.0)  # full moment at 5 deg (or 5 deg/ω0 rad/s)

    def law(x):
        return float(np.clip(-(K[0] * x[1] + K[1] * x[4]), -umax, umax))

    p = pl.parameters(c)
    x = pl.initial_state(c)
    ref = [x[1]]
    for _ in range(300):
        u = law(x)
        for _ in range(4):
            x = _rk4(lambda s, u=u: np.array(pl.f(s, [u], p)).ravel(), x, 0.5)
        ref.append(x[1])
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    m = FMU3Model(guid=md.instantiationToken, unzipDirectory=extract(str(fmu)),
                  modelIdentifier=md.modelExchange.modelIdentifier, instanceName="loop")
    m.instantiate()
    m.setFloat64([vr[k] for k in ("omega", "U", "A_w", "z", "phi")], [c.omega, c.U, c.A_w, c.z0, c.phi0])
    m.enterInitializationMode()
    m.exitInitializationMode()
    m.enterContinuousTimeMode()
    n = md.numberOfContinuousStates
    buf = np.zeros(n)
    m.getContinuousStates(buf.ctypes.data_as(POINTER(c_double)), n)

    def deriv(s, u):
        s = np.ascontiguousarray(s, dtype=float)
        m.setContinuousStates(s.ctypes.data_as(POINTER(c_double)), n)
        m.setFloat64([vr["K_u"]], [u])
        d = np.zeros(n)
        m.getContinuousStateDerivatives(d.ctypes.data_as(POINTER(c_double)), n)
        return d

    x = buf.copy()
    got = [x[1]]
    for _ in range(300):
        u = law(x)
        for _ in range(4):
            x = _rk4(lambda s, u=u: deriv(s, u), x, 0.5)
        got.append(x[1])
    m.terminate()
    m.freeInstance()
    ref, got = np.array(ref), np.array(got)
    assert np.abs(got - ref).max() <= 1e-9 * np.abs(ref).max()
    assert np.degrees(np.abs(ref).max()) < 1.0  # controlled (uncontrolled 1172 grows to 15 deg)
