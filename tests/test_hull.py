"""Hull geometry, hydrostatics and the Section 3 coefficients against truth prctl did not write.

Oracles: closed forms of a box barge (volume, KB, BM, GM, the wall-sided GZ formula, the roll moment heeled about G,
the Froude-Krylov heave force in a head wave), an independent quadrature (scipy) of the Froude-Krylov pitch
moment, the Wigley hull's analytic volume and waterplane, MSS-Capytaine's published S175 hydrostatics
(vessels_capytaine/s175_mgf/results/hydrostatics.json), symmetries of a conservative restoring field.
"""

import json

import numpy as np
import pytest
from scipy import integrate

from prctl.errors import DataError
from prctl.hull.coefficients import compute_coefficients
from prctl.hull.geometry import Mesh, Offsets, Section, read_mesh
from prctl.hull.hydrostatics import Hydrostatics, Pose, Wave
from prctl.hull.ship import HullShip

RHO, G = 1025.0, 9.81
RG = RHO * G
L, B, D, T, KG = 100.0, 20.0, 12.0, 6.0, 5.0


@pytest.fixture(scope="module")
def box():
    secs = [Section(x, [B / 2, B / 2], [0.0, D]) for x in np.linspace(-L / 2, L / 2, 41)]
    mesh = Offsets(sections=tuple(secs)).mesh(n_side=16)
    mesh.check_closed()
    H = Hydrostatics(mesh, mass=RHO * L * B * T, xG=0.0, KG=KG, rho=RHO, g=G)
    return H, H.equilibrium(5.0)


def test_box_volume_equilibrium_and_gm(box):
    H, eq = box
    # a box of plane faces is represented exactly: round-off only
    assert H.mesh.volume() == pytest.approx(L * B * D, rel=1e-12)
    assert eq.draught_mid_m == pytest.approx(T, abs=1e-9)
    vol, c = H.volume_and_centre(Pose(eq.zG))
    assert vol == pytest.approx(L * B * T, rel=1e-12)
    assert c[2] + KG == pytest.approx(T / 2, abs=1e-9)  # KB
    GM = T / 2 + B**2 / (12 * T) - KG
    # central difference over ±0.25 deg of a function with a cubic term: relative error < 2e-5
    assert H.gm(Pose(eq.zG)) == pytest.approx(GM, rel=2e-5)
    wp = H.waterplane(Pose(eq.zG))
    assert wp["A_wp"] == pytest.approx(L * B, rel=1e-9)


def test_box_gz_is_the_wall_sided_formula(box):
    """GZ = sin φ (GM + ½ BM tan²φ) at constant displacement until the deck edge immerses (31° here)."""
    H, eq = box
    heel = np.arange(0.0, 30.1, 2.5)
    gz = H.gz_curve(eq, heel)
    BM = B**2 / (12 * T)
    GM = T / 2 + BM - KG
    ph = np.radians(heel)
    np.testing.assert_allclose(gz, np.sin(ph) * (GM + 0.5 * BM * np.tan(ph) ** 2), atol=1e-8)


def _K_fixed_zG(ph):
    """Roll moment of the box heeled about G at G's equilibrium height (wall-sided about the heeled centreline
    waterline, whose draught is KG + (T - KG)/cos φ)."""
    Tp = KG + (T - KG) / np.cos(ph)
    BM = B**2 / (12 * Tp)
    return RG * L * B * Tp * np.sin(ph) * (Tp / 2 + BM - KG + 0.5 * BM * np.tan(ph) ** 2)


def test_box_roll_moment_exact_at_any_heel(box):
    H, eq = box
    for deg in (2.0, 8.0, 16.0, 25.0):
        ph = np.radians(deg)
        assert -H.generalized_forces(Pose(eq.zG, ph, 0.0))[1] == pytest.approx(_K_fixed_zG(ph), rel=1e-12)


@pytest.fixture(scope="module")
def box_coefficients(box):
    H, eq = box
    return compute_coefficients(H, eq.zG, eq.theta, [0.4, 0.6, 0.8], g=G)


def test_box_restoring_coefficients(box_coefficients):
    c, err = box_coefficients.restoring, box_coefficients.restoring_error
    V, A = L * B * T, L * B
    GM = T / 2 + B**2 / (12 * T) - KG
    # linear terms (eq. (22)); the fit is exact to round-off for the box's polynomial restoring in z and θ
    assert c["Z_z"] == pytest.approx(RG * A, rel=1e-5)
    assert c["K_ph"] == pytest.approx(RG * V * GM, rel=1e-4)
    assert c["M_th"] == pytest.approx(RG * (B * L**3 / 12 + V * (T / 2 - KG)), rel=1e-4)
    assert abs(c["Z_th"]) < 1e-3 * RG * A and abs(c["Z_zz"]) < 1e-3 * RG * A  # symmetric, wall-sided
    # d(K_φ)/dz at fixed G: ρ g A (T − KG) (the slab added at the waterline, moments about G)
    assert c["K_zph"] == pytest.approx(RG * A * (T - KG), rel=1e-3)
    # a conservative field: ∂²Z/∂φ² = ∂²K/∂z∂φ, ∂²Z/∂θ² = ∂²M/∂z∂θ (within the fits' stated errors)
    assert abs(c["Z_phph"] - c["K_zph"]) <= 3 * (err["Z_phph"] + err["K_zph"]) + 1e-6 * abs(c["K_zph"])
    assert abs(c["Z_thth"] - c["M_zth"]) <= 3 * (err["Z_thth"] + err["M_zth"]) + 1e-6 * abs(c["M_zth"])
    # K_φφφ against the closed form's third derivative (finite difference of an analytic function, 1e-4)
    h = 0.02
    d3 = (_K_fixed_zG(2 * h) - 2 * _K_fixed_zG(h) + 2 * _K_fixed_zG(-h) - _K_fixed_zG(-2 * h)) / (2 * h**3)
    assert abs(c["K_phphph"] - d3) <= err["K_phphph"] + 1e-3 * abs(d3)


def test_box_froude_krylov_excitation_closed_form(box_coefficients):
    """Heave: only the bottom carries vertical pressure, F = −ρ g B e^{−kT} 2 sin(kL/2)/k (heave down
    positive); the pitch moment against scipy's quadrature of the bottom and end-wall pressures."""
    hc = box_coefficients
    k = hc.omega**2 / G
    F3 = -RG * B * np.exp(-k * T) * 2 * np.sin(k * L / 2) / k
    np.testing.assert_allclose(hc.wave["F3_re"], F3, rtol=1e-6)
    np.testing.assert_allclose(hc.wave["F3_im"], 0.0, atol=1e-6 * np.abs(F3).max())
    zG = KG - T  # G's height above the water
    for j, kk in enumerate(k):
        # Q_θ = ∫ x dF_Z over the bottom + the end walls' horizontal force × lever (Z − Z_G), complex amplitude
        cx = integrate.quad(lambda x, kk=kk: x * np.cos(kk * x), -L / 2, L / 2)[0]
        sx = integrate.quad(lambda x, kk=kk: x * np.sin(kk * x), -L / 2, L / 2)[0]
        bottom = RG * B * np.exp(-kk * T) * (cx + 1j * sx)

        def wall(xe, kk=kk):  # moment about G (−M_y) of the pressure on the end wall at x = xe, normal ±x
            lev = integrate.quad(lambda Z: (Z - zG) * np.exp(kk * Z), -T, 0.0)[0]
            return RG * B * np.exp(1j * kk * xe) * lev

        Q5 = bottom + wall(L / 2) - wall(-L / 2)
        assert hc.wave["F5_re"][j] + 1j * hc.wave["F5_im"][j] == pytest.approx(Q5, rel=1e-6)


def test_box_roll_wave_coefficient_without_decay(box):
    """K_ζφ with the pressure's decay off = ρ g B (T − KG) ∫ ζ dx: the local-draught change of the roll stiffness."""
    H, eq = box
    hc = compute_coefficients(H, eq.zG, eq.theta, [0.4, 0.6], g=G, smith=False)
    k = hc.omega**2 / G
    np.testing.assert_allclose(hc.wave["K_wph_c"], RG * B * (T - KG) * 2 * np.sin(k * L / 2) / k, rtol=1e-4)


def test_wigley_volume_and_waterplane():
    """Wigley hull y = (B/2)(1 − ξ²)(1 − (d/T)²), d the depth below the waterline: ∇ = 4/9 L B T, A_wp = 2/3 L B.
    Piecewise-linear sections and stations converge as O(h²): 80 stations x 40 points give < 0.2 %."""
    Lw, Bw, Tw = 100.0, 10.0, 6.25
    secs = []
    for x in np.linspace(-Lw / 2, Lw / 2, 81):
        z = np.linspace(0.0, Tw, 41)
        y = Bw / 2 * (1 - (2 * x / Lw) ** 2) * (1 - ((Tw - z) / Tw) ** 2)
        secs.append(Section(x, y, z))
    off = Offsets(sections=tuple(secs)).extended(1.5 * Tw)
    mesh = off.mesh(n_side=48, n_x=81)
    mesh.check_closed(merge=False)  # the end sections have zero breadth: closed by index
    V = 4 / 9 * Lw * Bw * Tw
    H = Hydrostatics(mesh, mass=RHO * V, xG=0.0, KG=Tw)
    pose = Pose(0.0)  # G at the waterline: keel at −T
    vol, _ = H.volume_and_centre(pose)
    assert vol == pytest.approx(V, rel=2e-3)
    assert H.waterplane(pose)["A_wp"] == pytest.approx(2 / 3 * Lw * Bw, rel=2e-3)


def test_stl_mesh_roundtrip(tmp_path, box):
    import meshio

    H, _ = box
    m = H.mesh
    p = tmp_path / "box.stl"
    meshio.write_points_cells(p, m.vertices, [("triangle", m.faces)])
    back = read_mesh(p)
    assert back.volume() == pytest.approx(m.volume(), rel=1e-6)


def test_open_mesh_is_refused(box):
    H, _ = box
    m = H.mesh
    with pytest.raises(DataError, match="not a closed"):
        Mesh(vertices=m.vertices, faces=m.faces[:-3]).check_closed()


def test_unordered_sections_are_refused():
    with pytest.raises(DataError, match="not ordered from the keel up"):
        Section(0.0, [1.0, 2.0], [3.0, 1.0])
    with pytest.raises(DataError, match="aft to forward"):
        Offsets(sections=(Section(1.0, [1, 1], [0, 1]), Section(0.0, [1, 1], [0, 1]), Section(2.0, [1, 1], [0, 1])))


# ------------------------------------------------------------------------------------------------- S175
@pytest.fixture(scope="module")
def s175():
    return HullShip("s175")


def test_s175_against_mss_capytaine(s175):
    """MSS-Capytaine's published hydrostatics (T = 9.5 m, ρ = 1025 kg/m³, about the CG), each within 1 %.

    prctl floats the given mass freely (24,609,620 kg; MSS-Capytaine clips at T = 9.5 m, where its displaced mass
    is 0.15 % lower), so the volume is compared with that tolerance too."""
    i = s175.info()
    ref = {"volume_m3": 23973.245, "waterplane_area_m2": 3150.859, "GM_t_m": 0.979997, "C33_N_m": 31682679.5,
           "C44_N_m_rad": 236235138.9, "C55_N_m_rad": 49554845462.0, "C35_N": 137492288.5}
    for k, v in ref.items():
        assert i[k] == pytest.approx(v, rel=0.01), k
    assert i["x_f_m"] == pytest.approx(-6.887, abs=0.05)
    assert i["draught_m"] == pytest.approx(9.5, abs=0.02)
    assert any("extended" in n for n in i["notes"])


def test_gm_in_waves_matches_the_roll_wave_coefficient(s175):
    """K_ζφ computed with the decay off (a derivative of the linear Froude-Krylov force) against ρ g ∇ ΔGM of the
    exact clipped integral in a small wave at the equilibrium pose (H = 0.5 m, unbalanced): the same amplitude
    within 5 % (the wave's 2nd-order terms and the clipping of the wave surface); with the decay on the ratio is the
    Smith factor, < 1."""
    L = 175.0
    k = 2 * np.pi / L
    om = np.sqrt(G * k)
    r = s175.gm_in_waves(wavelength_m=L, height_m=0.5, n=16, balance=False)
    dgm_exact = r.dGM_m
    hc0 = s175.coefficients([om], smith=False, cache=False)
    W = s175.loading.mass * G
    dgm_coef = 0.25 * np.hypot(hc0.wave["K_wph_c"][0], hc0.wave["K_wph_s"][0]) / W
    assert dgm_coef == pytest.approx(dgm_exact, rel=0.05)
    hc1 = s175.coefficients([om], cache=False)
    smith = np.hypot(hc1.wave["K_wph_c"][0], hc1.wave["K_wph_s"][0]) / np.hypot(hc0.wave["K_wph_c"][0],
                                                                                  hc0.wave["K_wph_s"][0])
    assert 0.3 < smith < 1.0


def test_wave_pressure_vanishes_for_zero_amplitude(s175):
    H, eq = s175.hydrostatics, s175.equilibrium
    p = Pose(eq.zG, 0.1, eq.theta)
    np.testing.assert_allclose(H.generalized_forces(p, Wave(amplitude=0.0, k=0.1)), H.generalized_forces(p), rtol=1e-12)


# ------------------------------------------------------------------------------------------------- bad input
def _ship_dir(tmp_path, **edits):
    import shutil

    from prctl.model.ships import load_ship

    src = load_ship("s175").folder
    d = tmp_path / "myship"
    shutil.copytree(src, d)
    text = (d / "ship.toml").read_text()
    for old, new in edits.items():
        text = text.replace(old, new)
    (d / "ship.toml").write_text(text)
    return d


@pytest.mark.parametrize("edit, msg", [
    ({"mass_kg = 24609620.0": ""}, "exactly one of mass_kg or displacement_m3"),
    ({"KG_m = 9.55": "KG_m = nan"}, "finite number"),
    ({'source = "bem"': 'source = "typed values"'}, r"\[hydrodynamics\] A33 is missing"),
    ({"n_side = 14": "n_side = 2"}, r"\[bem\]: n_side must be >= 4"),
    ({"omega_max = 1.8\nn_omega = 30": "omega_max = 3.0\nn_omega = 30"}, "too coarse"),
    ({"mass_kg = 24609620.0": "mass_kg = 2.0e9"}, "cannot float"),
    ({"KG_m = 9.55": "KG_m = 12.0"}, "GM_t"),
    ({"extend_sides_to_m = 15.4": ""}, "below the deck edge"),
])
def test_bad_ship_is_one_line_exit_2(tmp_path, run_cli, edit, msg):
    d = _ship_dir(tmp_path, **edit)
    rc, err = run_cli(["ship", "info", "--ship", str(d), "--out", str(tmp_path / "o")])
    assert rc == 2
    assert err.startswith("prctl: error:") and err.count("\n") == 1
    import re

    assert re.search(msg, err), err


def test_unknown_ship_and_steep_wave(tmp_path, run_cli):
    rc, err = run_cli(["simulate", "--ship", "nosuchship", "--omega", "0.5", "--U", "3", "--A-w", "1",
                       "--out", str(tmp_path)])
    assert rc == 2 and "unknown ship" in err
    rc, err = run_cli(["ship", "gm-waves", "--ship", "s175", "--wavelength-m", "50", "--height-m", "10",
                       "--out", str(tmp_path / "g")])
    assert rc == 2 and "breaks" in err
    rc, err = run_cli(["validate", "--ship", "s175", "--out", str(tmp_path / "v")])
    assert rc == 2 and "tank experiments" in err


def test_ship_commands_write_their_files(tmp_path, run_cli):
    o = tmp_path / "info"
    assert run_cli(["ship", "info", "--ship", "s175", "--out", str(o)])[0] == 0
    h = json.loads((o / "hydrostatics.json").read_text())
    for k in ("volume_m3", "waterplane_area_m2", "x_f_m", "KB_m", "GM_t_m", "GM_L_m", "C33_N_m", "C44_N_m_rad",
              "C55_N_m_rad", "C35_N", "draught_m", "KG_m"):
        assert np.isfinite(h[k]), k
    o = tmp_path / "gz"
    assert run_cli(["ship", "gz", "--ship", "s175", "--out", str(o)])[0] == 0
    rows = [r for r in (o / "gz.csv").read_text().splitlines() if r and not r.startswith("#")]
    assert rows[0] == "heel_deg,GZ_m" and len(rows) == 62
    gz = np.array([[float(v) for v in r.split(",")] for r in rows[1:]])
    # the slope at the origin is GM_t (within the 1-degree secant's curvature error)
    assert (gz[1, 1] / np.radians(1.0)) == pytest.approx(h["GM_t_m"], rel=0.02)
    o = tmp_path / "gmw"
    assert run_cli(["ship", "gm-waves", "--ship", "s175", "--out", str(o)])[0] == 0
    s = json.loads((o / "summary.json").read_text())
    assert 0 < s["dGM_over_GM"] < 1 and s["dGM_m"] > 0
    rows = [r for r in (o / "gm_waves.csv").read_text().splitlines() if r and not r.startswith("#")]
    assert rows[0] == "crest_x_m,GM_m,sinkage_m,trim_deg" and len(rows) >= 12


def test_hull_ship_model_runs_and_names_its_ship(tmp_path, run_cli):
    """A hull ship through the whole model: a regular-wave run and a small Floquet chart with no clamping
    (outside the paper's table range), every summary naming the ship."""
    o = tmp_path / "sim"
    rc, _ = run_cli(["simulate", "--ship", "s175", "--omega", "0.5935", "--U", "3", "--A-w", "2",
                     "--t-final", "200", "--out", str(o)])
    assert rc == 0
    s = json.loads((o / "summary.json").read_text())
    assert s["ship"] == "s175" and not s["extrapolated"]
    o = tmp_path / "chart"
    rc, _ = run_cli(["chart", "--ship", "s175", "--sweep", "omega", "--fixed", "3", "--tuning-min", "1.6",
                     "--tuning-max", "2.4", "--n-tuning", "5", "--A-max", "2", "--n-amp", "3", "--no-amplitude",
                     "--quiet", "--out", str(o)])
    assert rc == 0
    c = json.loads((o / "chart.json").read_text())
    assert c["ship"] == "s175" and not c["extrapolated"]


# ------------------------------------------------------------------------------------------------- fitted hull
def test_fitted_container_hull_has_the_papers_particulars():
    """The fitted hull reproduces Table 1's displacement and Table 12's A_wp = Z_z/(ρg) and x_f − x_G = −Z_θ/Z_z
    (its own integrals, 1e-6), and the committed offsets are what make_offsets.py writes (no hand edits)."""
    from prctl.hull.fit import fit_container_hull
    from prctl.hull.geometry import read_offsets_csv
    from prctl.model.ships import load_ship

    off, rep = fit_container_hull(L=281.0, B=32.26, T=11.75, D=24.0, volume=76468.0, A_wp=7.9882e7 / RG,
                                  xf_minus_lcb=-7.6622e8 / 7.9882e7, dA_dz=3.0014e6 / RG, lcb=-2.81)
    assert rep["volume_m3"] == pytest.approx(76468.0, rel=1e-6)
    assert rep["A_wp_m2"] == pytest.approx(7.9882e7 / RG, rel=1e-6)
    assert rep["x_f_m"] - rep["LCB_m"] == pytest.approx(-7.6622e8 / 7.9882e7, abs=1e-4)
    committed = read_offsets_csv(load_ship("container-2007-hull").geometry_file)
    assert len(committed.sections) == len(off.sections)
    for a, b in zip(committed.sections, off.sections, strict=True):
        np.testing.assert_allclose(a.y, b.y, atol=1e-4)  # the CSV keeps 4 decimals
        np.testing.assert_allclose(a.z, b.z, atol=1e-4)


def test_with_omega_coefficients_replaces_only_the_given_terms(model):
    from prctl.model.coefficients import COEFFICIENT_NAMES

    cm = model.coefficients
    om = np.linspace(0.3, 0.7, 9)
    new = cm.with_omega_coefficients(om, {"K_wph_c": 2 * om, "K_wph_s": np.zeros_like(om)}, source="test")
    a, b = cm.as_dict(0.46, 6.0), new.as_dict(0.46, 6.0)
    for n in COEFFICIENT_NAMES:
        if n in ("K_wph_c", "K_wph_s"):
            continue
        assert a[n] == b[n], n
    assert b["K_wph_c"] == pytest.approx(0.92, rel=1e-12) and b["K_wph_s"] == 0.0
    assert cm.source != "test" and new.source == "test"


def test_committed_coefficient_tables_are_current(monkeypatch):
    """Every ship that commits its coefficients ([grid] coefficients_table) holds the table of its present ship.toml,
    hull file, grid and method (its key), and the coefficients come from it without computing; its roll stiffness
    equals an independent central difference (±0.5°) of the pressure integral at the calm-water pose (0.1 %: the
    difference's truncation, (0.5°)² K_φφφ/K_φ/6 ~ 1e-5, and the table's stencil fit)."""
    import xarray as xr

    import prctl.hull.ship as hs
    from prctl.hull.hydrostatics import Pose
    from prctl.model.ships import load_ship, ship_names

    committed = [n for n in ship_names() if load_ship(n).grid.get("coefficients_table")]
    assert "s175" in committed
    monkeypatch.setattr(hs, "compute_coefficients", lambda *a, **k: pytest.fail("computed, not read"))
    for name in committed:
        ship = hs.HullShip(name)
        with xr.open_dataset(ship.ship.folder / ship.ship.grid["coefficients_table"], engine="h5netcdf") as ds:
            assert ds.attrs["key"] == ship._cache_key(ship.omega_grid(), True), f"{name}: regenerate its table"
        hc = ship.coefficients()
        eq, d = ship.equilibrium, np.radians(0.5)
        K = [ship.hydrostatics.generalized_forces(Pose(eq.zG, s * d, eq.theta))[1] for s in (1, -1)]
        assert hc.restoring["K_ph"] == pytest.approx(-(K[0] - K[1]) / (2 * d), rel=1e-3)
