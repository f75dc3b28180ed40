"""``prctl ship info|coefficients|gz|gm-waves``: a hull ship's particulars, hydrostatics and coefficients as files.

The numbers come from :mod:`prctl.hull`; this module writes them (JSON, CSV that start with their header row and
carry what they are, their units and notes in a sidecar JSON of the same stem, NetCDF, figures) and nothing else.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from prctl._runtime.formats import save_figure
from prctl.errors import PrctlError
from prctl.hull.coefficients import EXTRA_WAVE_TERMS, RESTORING_TERMS
from prctl.hull.ship import HullShip
from prctl.seas.waves import encounter_frequency

__all__ = ["write_ship", "check_ship_options"]

_UNITS = {0: "N", 1: "N m", 2: "N m"}
#: the BEM of a hull compared with the paper's Tables 10, 11, 16 (covers the experiments' omega and omega_e)
BEM_COMPARE = {"n_side": 12, "n_x": 61, "omega_min": 0.4, "omega_max": 0.7, "n_omega": 7}
_VAR_UNITS = {0: "m", 1: "rad", 2: "rad"}
#: the actions of ``prctl ship`` that draw a figure (``--format``)
FIGURE_ACTIONS = ("gz", "gm-waves")


def _unit(out_i: int, e: tuple[int, int, int]) -> str:
    den = " ".join(f"{_VAR_UNITS[i]}^{p}" if p > 1 else _VAR_UNITS[i] for i, p in enumerate(e) if p)
    return f"{_UNITS[out_i]}/({den})" if den else _UNITS[out_i]


def _provenance(hs: HullShip, what: str) -> dict:
    """The provenance of a CSV (its sidecar JSON, :func:`_write_table`): what, ship, hull file, method, notes."""
    return {"ship": hs.ship.name, "what": f"{what} of ship {hs.ship.name} computed by prctl from the hull "
                                          f"{hs.ship.geometry['file']}",
            "geometry_file": hs.ship.geometry["file"],
            "method": "prctl.hull (exact pressure integration over the clipped hull mesh; "
                      "see prctl/hull/coefficients.py)",
            "notes": list(hs.notes)}


def _write_table(path: Path, lines: list[str], meta: dict) -> None:
    """``lines`` (the header row first, then the data rows) as the CSV ``path``; ``meta`` (what the table is, its
    units, notes) as the sidecar ``path`` with suffix ``.json`` (``gm_waves.csv`` -> ``gm_waves.json``)."""
    path.write_text("\n".join(lines) + "\n")
    path.with_suffix(".json").write_text(json.dumps({"csv": path.name, **meta}, indent=2, default=_json_default))


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.floating | np.integer):
        return o.item()
    raise TypeError(type(o))


def check_ship_options(hs: HullShip, action: str, *, omega=None, U=None, heel_max_deg: float = 60.0,
                       heel_step_deg: float = 1.0, wavelength_m=None, height_m=None, extrapolate: bool = False,
                       formats: tuple = ("png",)) -> None:
    """Every option of a ``prctl ship`` action checked, before any output or computation (:class:`PrctlError`)."""
    if action not in FIGURE_ACTIONS and tuple(formats) != ("png",):
        raise PrctlError(f"--format applies to the figures of {' and '.join(FIGURE_ACTIONS)}; 'prctl ship {action}' "
                         "writes none")
    if action in ("gz", "loadings") and (heel_step_deg > heel_max_deg or heel_max_deg > 89.0):
        raise PrctlError("--heel-step-deg must not exceed --heel-max-deg, and --heel-max-deg must be < 90")
    if action == "gm-waves":
        hs.gm_wave(wavelength_m, height_m)
    if action == "bem" and not hs.uses_bem:
        raise PrctlError(f"ship {hs.ship.name!r} takes its added mass and damping from ship.toml, not a BEM")
    if action == "coefficients":
        if omega is not None and np.any(np.asarray(omega, dtype=float) <= 0):
            raise PrctlError("--omega must be positive")
        gr = hs.ship.grid
        U0, U1 = float(gr.get("U_min_m_s", 0.0)), float(gr.get("U_max_m_s", 12.0))
        bad = [u for u in (U or []) if not U0 - 1e-12 <= u <= U1 + 1e-12]
        if bad and not extrapolate:
            raise PrctlError(f"--U {bad[0]:g} m/s is outside the speeds the ship's added mass and damping are "
                             f"declared for [{U0:g}, {U1:g}] m/s; --extrapolate to write them anyway (flagged)")


def write_ship(hs: HullShip, action: str, out: Path, *, omega=None, U=None, heel_max_deg: float = 60.0,
               heel_step_deg: float = 1.0, wavelength_m=None, height_m=None, n_crest: int = 21,
               extrapolate: bool = False, formats: tuple = ("png",)) -> str:
    """Write one ``prctl ship`` action into ``out``; returns the one-line summary (options checked first,
    :func:`check_ship_options`); the figures of ``gz`` and ``gm-waves`` in each of ``formats`` (png, svg, pdf)."""
    check_ship_options(hs, action, omega=omega, U=U, heel_max_deg=heel_max_deg, heel_step_deg=heel_step_deg,
                       wavelength_m=wavelength_m, height_m=height_m, extrapolate=extrapolate, formats=formats)
    from matplotlib.figure import Figure

    if action == "info":
        from prctl.model.third_order import damping_line

        info = hs.info()
        info["damping"] = hs.damping_summary()
        (out / "hydrostatics.json").write_text(json.dumps(info, indent=2, default=_json_default))
        return (f"{hs.ship.name}: volume {info['volume_m3']:.1f} m3, draught {info['draught_m']:.3f} m, GM_t "
                f"{info['GM_t_m']:.3f} m, roll period {info['natural_periods_s']['roll']:.2f} s -> "
                f"{out / 'hydrostatics.json'}\n{damping_line(info['damping'])}")
    if action == "gz":
        heel = np.arange(0.0, heel_max_deg + 1e-9, heel_step_deg)
        gz = hs.gz(heel)
        # gz.csv starts with its header row; what the comment lines said is in the sidecar gz.json
        lines = ["heel_deg,GZ_m"] + [f"{h:.6g},{v:.6g}" for h, v in zip(heel, gz, strict=True)]
        (out / "gz.csv").write_text("\n".join(lines) + "\n")
        meta = {"ship": hs.ship.name, "what": "GZ curve (constant displacement, free sinkage and trim)",
                "geometry_file": hs.ship.geometry["file"],
                "method": "prctl.hull (exact pressure integration over the clipped hull mesh; see "
                          "prctl/hull/coefficients.py)",
                "columns": {"heel_deg": "angle of heel [deg]", "GZ_m": "righting lever GZ [m]"},
                "heel_range_deg": [float(heel[0]), float(heel[-1])], "heel_step_deg": float(heel_step_deg),
                "notes": list(hs.notes)}
        (out / "gz.json").write_text(json.dumps(meta, indent=2, default=_json_default))
        is_lines = _write_is_code(hs, out, heel, gz, heel_step_deg)
        fig = Figure(figsize=(6, 4))
        ax = fig.subplots()
        ax.plot(heel, gz, "b-")
        ax.set_xlabel("heel [deg]")
        ax.set_ylabel("GZ [m]")
        ax.set_title(f"{hs.ship.name}: GZ")
        ax.grid(True, alpha=0.3)
        save_figure(fig, out / "gz.png", formats=formats, dpi=110, bbox_inches="tight")
        i = int(np.argmax(gz))
        return "\n".join([f"{hs.ship.name}: GZ max {gz[i]:.3f} m at {heel[i]:g} deg -> {out / 'gz.csv'}"] + is_lines)
    if action == "gm-waves":
        r = hs.gm_in_waves(wavelength_m=wavelength_m, height_m=height_m, n=n_crest)
        meta = _provenance(hs, f"GM_t in a head wave of length {r.wavelength_m:g} m and height "
                               f"{r.height_m:g} m ({r.wave}), balanced in sinkage and trim at each crest "
                               "position")
        meta["columns"] = {"crest_x_m": "crest position in the hull frame (x forward) [m]",
                           "GM_m": "transverse metacentric height GM_t [m]",
                           "sinkage_m": "sinkage downwards from the calm equilibrium [m]",
                           "trim_deg": "trim, bow up positive [deg]"}
        lines = ["crest_x_m,GM_m,sinkage_m,trim_deg"]
        lines += [f"{a:.6g},{b:.6g},{c:.6g},{d:.6g}"
                  for a, b, c, d in zip(r.crest_x_m, r.GM_m, r.sinkage_m, r.trim_deg, strict=True)]
        _write_table(out / "gm_waves.csv", lines, meta)
        summary = r.summary()
        summary["ship"] = hs.ship.name
        summary["notes"] = list(hs.notes) + ["a physical quantity, not a regulatory verdict"]
        (out / "summary.json").write_text(json.dumps(summary, indent=2, default=_json_default))
        fig = Figure(figsize=(6, 4))
        ax = fig.subplots()
        ax.plot(r.crest_x_m, r.GM_m, "b-o", ms=3)
        ax.axhline(r.GM_calm_m, color="k", lw=0.8, ls="--", label="calm water")
        ax.set_xlabel("crest position x [m]")
        ax.set_ylabel("GM_t [m]")
        ax.set_title(f"{hs.ship.name}: GM in waves (λ = {r.wavelength_m:g} m, H = {r.height_m:.3g} m)")
        ax.legend()
        ax.grid(True, alpha=0.3)
        save_figure(fig, out / "gm_waves.png", formats=formats, dpi=110, bbox_inches="tight")
        return (f"{hs.ship.name}: GM in waves {r.GM_mean_m:.3f} +- {r.dGM_m:.3f} m (dGM/GM = "
                f"{r.dGM_over_GM:.3f}) -> {out / 'gm_waves.csv'}")
    if action == "loadings":
        return _write_loadings(hs, out, heel_max_deg, heel_step_deg)
    if action == "coefficients":
        return _write_coefficients(hs, out, omega, U, extrapolate)
    if action == "compare-paper":
        return _write_compare_paper(hs, out)
    if action == "bem":
        from prctl.hull.ship import write_bem

        res = hs.bem()
        write_bem(out / "bem.nc", res)
        m = res["mesh"]
        return (f"{hs.ship.name}: BEM on {len(res['omega'])} frequencies, {m['panels']} panels (+{m['lid_panels']} "
                f"lid), largest panel radius {m['max_panel_radius_m']:.2f} m -> {out / 'bem.nc'}")
    raise PrctlError(f"unknown ship action {action!r}")


def _write_is_code(hs: HullShip, out: Path, heel: np.ndarray, gz: np.ndarray, heel_step_deg: float) -> list[str]:
    """``ship gz``'s ``is_code.json``: the IMO 2008 IS Code Part A 2.2 criteria on the GZ curve (the downflooding
    angle: the loading condition's ``downflooding_angle_deg``, if given); returns the lines to print, one per
    criterion."""
    doc, res, gm0 = is_code_of(hs, heel, gz)
    doc["heel_step_deg"] = float(heel_step_deg)
    if res is None:  # a curve too short for the criteria: the GZ files are still written
        (out / "is_code.json").write_text(json.dumps(doc, indent=2, default=_json_default))
        return [f"IS Code 2008 Part A 2.2: not evaluated ({doc['notes'][0][len('not evaluated: '):]}) -> "
                f"{out / 'is_code.json'}"]
    (out / "is_code.json").write_text(json.dumps(doc, indent=2, default=_json_default))
    verdict = {True: "pass", False: "FAIL", None: "not judged"}[res.passed]
    return res.lines() + [f"IS Code 2008 Part A 2.2 (GM0 {gm0:.3f} m, heel 0-{heel[-1]:g} deg): {verdict} -> "
                          f"{out / 'is_code.json'}"]


def _write_loadings(hs: HullShip, out: Path, heel_max_deg: float, heel_step_deg: float) -> str:
    """``prctl ship loadings``: the IS Code 2008 Part A 2.2 criteria of every loading condition of the ship (its
    [loading] as "default" and each [loadings.NAME]), each on its own GZ curve (constant displacement, free sinkage
    and trim): ``loadings.csv`` (one row per loading and criterion, header first), ``loadings.json`` (each
    loading's is_code document, as ``prctl ship gz`` writes it)."""
    from prctl._runtime.formats import write_csv
    from prctl.model.ships import load_ship

    base = hs.ship.folder
    heel = np.arange(0.0, heel_max_deg + 1e-9, heel_step_deg)
    docs, rows, lines = {}, [], []
    for name in ("default", *hs.ship.loadings):
        h = HullShip(load_ship(base if name == "default" else f"{base}@{name}"))
        _ = h.equilibrium  # every loading's checks (the mass it floats at, GM > 0) before its curve
        doc, res, gm0 = is_code_of(h, heel, h.gz(heel))
        docs[name] = doc
        lc = doc["loading_condition"]
        verdict = {True: "pass", False: "FAIL", None: "not judged"}[None if res is None else res.passed]
        lines.append(f"  {name}: draught {lc['draught_m']:.3f} m, KG {lc['KG_m']:.3f} m (free surface "
                     f"{lc['free_surface_m']:g} m), GM0 {gm0:.3f} m: {verdict}")
        for c in doc["criteria"]:
            rows.append({"loading": name, "criterion": c["name"], "clause": c["clause"], "value": c["value"],
                         "required": c["required"], "unit": c["unit"], "pass": c["pass"],
                         "draught_m": lc["draught_m"], "KG_m": lc["KG_m"], "GM0_m": gm0})
    cols = ["loading", "criterion", "clause", "value", "required", "unit", "pass", "draught_m", "KG_m", "GM0_m"]
    write_csv(out / "loadings.csv", rows, cols, float_fmt=".6g")
    (out / "loadings.json").write_text(json.dumps({"ship": hs.ship.folder.name, "heel_step_deg": heel_step_deg,
                                                   "loadings": docs}, indent=2, default=_json_default))
    return "\n".join([f"{hs.ship.name}: IS Code 2008 Part A 2.2 per loading condition -> {out / 'loadings.csv'}",
                      *lines])


def is_code_of(hs: HullShip, heel: np.ndarray, gz: np.ndarray):
    """(the is_code.json document, the :class:`~prctl.hull.is_code.ISCodeResult` or None if the curve is too short,
    GM0 [m]) of the loading condition of ``hs`` with its GZ curve ``gz`` [m] at ``heel`` [deg]."""
    from prctl.hull.hydrostatics import Pose
    from prctl.hull.is_code import evaluate

    eq, lo = hs.equilibrium, hs.loading
    gm0 = hs.hydrostatics.gm(Pose(eq.zG, 0.0, eq.theta))
    ld = hs.ship.loading
    fsc = float(ld.get("free_surface_m", 0.0))
    tf = ld.get("downflooding_angle_deg")
    doc = {"ship": hs.ship.name,
           "loading_condition": {"name": hs.ship.loading_name or "default", "mass_kg": lo.mass, "KG_m": lo.KG,
                                 "free_surface_m": fsc, "LCG_m": lo.LCG, "draught_m": eq.draught_mid_m,
                                 "trim_deg": float(np.degrees(eq.theta)),
                                 "ship_toml": dict(ld)},
           "GM0_m": gm0,
           "GM0_source": "calm-water roll stiffness of the exact pressure integral at the equilibrium "
                         "(Hydrostatics.gm; the GM_t of prctl ship info); "
                         + (f"fluid GM: G raised virtually by the free-surface correction {fsc:g} m" if fsc
                            else "no free-surface correction (none given)"),
           "theta_f_deg": None if tf is None else float(tf), "heel_range_deg": [float(heel[0]), float(heel[-1])],
           "gz_file": "gz.csv"}
    try:
        res = evaluate(heel, gz, gm0, theta_f_deg=None if tf is None else float(tf))
    except PrctlError as e:
        doc.update({"criteria": [], "pass": None, "notes": [f"not evaluated: {e}"]})
        return doc, None, gm0
    doc.update(res.to_dict())
    doc["notes"] = doc["notes"] + ["GZ at constant displacement with free sinkage and trim (prctl.hull)"] + \
        list(hs.notes)
    return doc, res, gm0


def _write_coefficients(hs: HullShip, out: Path, omega, U, extrapolate: bool) -> str:
    import xarray as xr

    gr = hs.ship.grid
    lo, hi = float(gr.get("omega_min", 0.2)), float(gr.get("omega_max", 1.6))
    U0, U1 = float(gr.get("U_min_m_s", 0.0)), float(gr.get("U_max_m_s", 12.0))
    omega = hs.omega_grid() if omega is None else np.asarray(omega, dtype=float)
    U = np.array([float(gr.get("reference_U_m_s", 0.5 * (U0 + U1)))] if U is None else U, dtype=float)
    hc = hs.coefficients(omega if not np.array_equal(omega, hs.omega_grid()) else None)
    head = _provenance(hs, "coefficients")
    outside = [o for o in omega if o < lo or o > hi]
    if outside:
        head["notes"].append(f"{len(outside)} frequencies lie outside the ship's grid [{lo}, {hi}] rad/s (computed "
                             "directly, not interpolated)")
    # Table 12
    rows = ["symbol,value,unit,error"]
    for n, (i, e) in RESTORING_TERMS.items():
        rows.append(f"{n},{hc.restoring[n]:.6e},{_unit(i, e)},{hc.restoring_error[n]:.3e}")
    _write_table(out / "table12_restoring_motion.csv", rows,
                 head | {"description": "Table 12 layout: body-motion restoring coefficients of eqs. (31)-(34) about "
                                        "the equilibrium (derivatives of -Q; error = |fit(h) - fit(2h)|)"})

    def table(name, cols, units, title):
        lines = ["omega," + ",".join(cols)]
        for j, o in enumerate(hc.omega):
            lines.append(f"{o:.6g}," + ",".join(f"{hc.wave[c][j]:.6e}" for c in cols))
        _write_table(out / name, lines, head | {"description": title,
                                                "units": {"omega": "rad/s"} | dict(zip(cols, units, strict=True))})

    table("table13_heave_wave.csv", ["Z_wz_c", "Z_wz_s", "Z_wth_c", "Z_wth_s", "Z_wphph_c", "Z_wphph_s"],
          ["N/m^2"] * 2 + ["N/(m rad)"] * 2 + ["N/(m rad^2)"] * 2,
          "Table 13 layout: heave hull-wave coefficients (Taylor coefficients; multiply A_w cos/sin(omega_e t))")
    table("table14_roll_wave.csv", ["K_wph_c", "K_wph_s"], ["N m/(m rad)"] * 2,
          "Table 14 layout: roll hull-wave coefficients K_zeta_phi (c, s)")
    table("table15_pitch_wave.csv", ["M_wz_c", "M_wz_s", "M_wth_c", "M_wth_s", "M_wphph_c", "M_wphph_s"],
          ["N/m"] * 2 + ["N m/(m rad)"] * 2 + ["N m/(m rad^2)"] * 2,
          "Table 15 layout: pitch hull-wave coefficients")
    # Table 16 (magnitude, phase) per (omega, U) with omega_e
    F3 = hc.wave["F3_re"] + 1j * hc.wave["F3_im"]
    F5 = hc.wave["F5_re"] + 1j * hc.wave["F5_im"]
    lines = ["omega,U_m_s,omega_e,F3,alpha3,F5,alpha5"]
    for uu in U:
        for j, o in enumerate(hc.omega):
            lines.append(f"{o:.6g},{uu:.6g},{float(encounter_frequency(o, uu)):.6g},{abs(F3[j]):.6e},"
                         f"{np.angle(F3[j]):.6f},{abs(F5[j]):.6e},{np.angle(F5[j]):.6f}")
    _write_table(out / "table16_excitation.csv", lines,
                 head | {"description": "Table 16 layout: Froude-Krylov heave force and pitch moment per metre of wave "
                                        "amplitude, NO diffraction (eqs. (20)-(21)); phase at G's longitudinal "
                                        "position",
                         "units": {"omega": "rad/s", "U_m_s": "m/s", "omega_e": "rad/s", "F3": "N/m",
                                   "alpha3": "rad", "F5": "N m/m", "alpha5": "rad"}})
    lines = ["omega," + ",".join(f"{n}_{p}" for n in EXTRA_WAVE_TERMS for p in "cs")]
    for j, o in enumerate(hc.omega):
        lines.append(f"{o:.6g}," + ",".join(f"{hc.extra[f'{n}_{p}'][j]:.6e}" for n in EXTRA_WAVE_TERMS for p in "cs"))
    _write_table(out / "extra_wave_terms.csv", lines,
                 head | {"description": "terms of eqs. (28)-(29), (35) that the paper's model does not carry "
                                        "(computed, not used)"})
    # NetCDF over (omega, U): the coefficients do not depend on U; omega_e does
    we = np.array([[float(encounter_frequency(o, uu)) for uu in U] for o in hc.omega])
    ds = xr.Dataset({n: (("omega", "U"), np.repeat(np.asarray(v)[:, None], len(U), axis=1))
                     for n, v in hc.wave.items()},
                    coords={"omega": ("omega", hc.omega, {"units": "rad/s"}), "U": ("U", U, {"units": "m/s"}),
                            "omega_e": (("omega", "U"), we, {"units": "rad/s"})},
                    attrs={"ship": hs.ship.name, "notes": "; ".join(hs.notes), "excitation": "Froude-Krylov only"})
    for n, v in hc.restoring.items():
        ds.attrs[f"restoring_{n}"] = v
    ds.to_netcdf(out / "coefficients.nc", engine="h5netcdf")
    return f"{hs.ship.name}: Tables 12-16 at {len(hc.omega)} frequencies x {len(U)} speeds -> {out}"


def _write_compare_paper(hs: HullShip, out: Path) -> str:
    """The hull's Tables 12-15 beside the paper's (ratio per coefficient and frequency) and the 22 experiments run
    with the hull's restoring and hull-wave coefficients, the paper's Tables 9-11 and 16 kept, beside the paper's
    model and the tank: what a hull that is *not* the paper's gives (stated in every file's sidecar JSON)."""
    from prctl.analysis.validation import run_validation
    from prctl.hull.ship import HULL_WAVE_NAMES, paper_hybrid_model, table16_phase_reference
    from prctl.model.tables import load_ship_data
    from prctl.model.third_order import ShipModel

    data = load_ship_data()
    paper = ShipModel()
    x0 = table16_phase_reference(hs, data)
    hybrid = paper_hybrid_model(hs, data=data, x0=x0)
    head = _provenance(hs, "comparison with the paper's tables")
    head["caution"] = "the hull is NOT the paper's (whose lines are not published): a hull with its particulars"
    lines = ["symbol,paper,hull,ratio"]
    for n, v in data.restoring.items():
        h = hybrid.restoring.get(n, 0.0)
        lines.append(f"{n},{v:.6e},{h:.6e},{h / v:.4g}")
    _write_table(out / "table12_ratios.csv", lines, head)
    lines = ["omega,coefficient,paper_magnitude,hull_magnitude,magnitude_ratio,phase_difference_deg"]
    for om in data.roll_wave.grid:
        U0 = paper.coefficients.centre[1]
        cp, ch = paper.coefficients.as_dict(om, U0), hybrid.coefficients.as_dict(om, U0)
        for n in sorted({m[:-2] for m in HULL_WAVE_NAMES}):
            a = cp[n + "_c"] - 1j * cp[n + "_s"]
            b = ch[n + "_c"] - 1j * ch[n + "_s"]
            lines.append(f"{om:.4f},{n},{abs(a):.6e},{abs(b):.6e},{abs(b) / abs(a):.4g},"
                         f"{np.degrees(np.angle(b / a)):.1f}")
    _write_table(out / "tables13_15_ratios.csv", lines,
                 head | {"description": f"hull-wave pairs as complex a - i b; the hull's moved to Table 16's phase "
                                        f"reference x0 = {x0:.1f} m from G (estimated from the Froude-Krylov phases; "
                                        "the paper states none)"})
    rp = run_validation(paper, adaptive=False)
    rh = run_validation(hybrid, adaptive=False)
    # the hull's complete model: its own BEM (radiation at omega_e, excitation at omega) and Ikeda roll damping, on
    # a grid that covers the experiments (omega 0.44-0.49, omega_e 0.55-0.64 rad/s)
    from prctl.hull.ship import HullShip as _HS

    full = _HS(hs.ship, bem_settings=BEM_COMPARE)
    from dataclasses import replace as _replace

    fsrc = full.model_source(hydrodynamics="bem")  # the tank tests' conditions attached, to run them
    fm = ShipModel(source=_replace(fsrc, ship=f"{hs.ship.name} (complete hull model)",
                                   experiments=tuple(data.experiments), data=data))
    rf = run_validation(fm, adaptive=False)
    b = full.bem()
    lines = ["omega_e,omega,U_m_s,coefficient,paper,hull,ratio"]
    seen = set()
    for e in data.experiments:
        if (e.omega, e.U) in seen:
            continue
        seen.add((e.omega, e.U))
        cp, ch = paper.coefficients.as_dict(e.omega, e.U), fm.coefficients.as_dict(e.omega, e.U)
        for n in ("A33", "A35", "A44", "A55", "B33", "B35", "B44", "B44q", "B55"):
            lines.append(f"{e.omega_e_table:.4f},{e.omega:g},{e.U:g},{n},{cp[n]:.6e},{ch[n]:.6e},{ch[n] / cp[n]:.4g}")
        kk = e.omega**2 / hs.g
        for n in ("F3", "F5"):
            a = cp[n + "_re"] + 1j * cp[n + "_im"]
            bb = (ch[n + "_re"] + 1j * ch[n + "_im"]) * np.exp(1j * kk * x0)
            lines.append(f"{e.omega_e_table:.4f},{e.omega:g},{e.U:g},|{n}|,{abs(a):.6e},{abs(bb):.6e},"
                         f"{abs(bb) / abs(a):.4g}")
            lines.append(f"{e.omega_e_table:.4f},{e.omega:g},{e.U:g},alpha{n[1]}_minus_paper_deg,0,"
                         f"{np.degrees(np.angle(bb / a)):.1f},")
    _write_table(out / "tables10_11_16_ratios.csv", lines,
                 head | {"description": f"the hull's BEM ({b['mesh']['panels']} panels, omega "
                                        f"{BEM_COMPARE['omega_min']}-{BEM_COMPARE['omega_max']} rad/s) beside Tables "
                                        "10, 11, 16 at their 17 rows; B44 = radiation + Ikeda linear; excitation "
                                        "phases moved to Table 16's reference"})
    lines = ["exp,A_w_m,omega_rad_s,U_m_s,max_roll_tank_deg,max_roll_paper_model_deg,max_roll_hull_deg,"
             "max_roll_hull_complete_deg,resonant_tank,resonant_paper_model,resonant_hull,"
             "resonant_hull_complete"]
    for a, h, f in zip(rp.rows, rh.rows, rf.rows, strict=True):
        lines.append(f"{a.exp},{a.A_w:g},{a.omega:g},{a.U:g},{a.max_roll_exp_deg:.4g},{a.max_roll_deg:.4g},"
                     f"{h.max_roll_deg:.4g},{f.max_roll_deg:.4g},{a.resonance_exp},{a.resonance},{h.resonance},"
                     f"{f.resonance}")
    _write_table(out / "validation_22.csv", lines, head)

    def err(r):
        res = [x for x in r.rows if x.resonance_exp]
        return float(np.mean([abs(x.error_pct) for x in res]))

    summary = {"ship": hs.ship.name, "model": hybrid.ship, "phase_reference_x0_m": x0,
               "paper_model": {"confusion": rp.confusion, "mean_abs_error_resonant_pct": err(rp)},
               "hull_model": {"confusion": rh.confusion, "mean_abs_error_resonant_pct": err(rh),
                              "what": "the hull's Tables 12-15, the paper's Tables 9-11 and 16"},
               "hull_complete_model": {"confusion": rf.confusion, "mean_abs_error_resonant_pct": err(rf),
                                       "what": "the hull's Tables 12-15, its BEM added mass, damping and excitation, "
                                               "Ikeda roll damping; inertia of ship.toml (Table 9)",
                                       "ship_notes": list(fm.source.notes), "bem_panels": b["mesh"]["panels"]},
               "roll_restoring_polynomial_range_deg": hs.cubic_roll_range(),
               "notes": list(hybrid.source.notes) + ["the hull is not the paper's; Tables 9-11 and 16 are the paper's"]}
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=_json_default))
    c, cf = rh.confusion, rf.confusion
    return (f"{hs.ship.name}: with its Tables 12-15 the 22 experiments give {c['true_positive']} TP, "
            f"{c['false_positive']} FP, {c['true_negative']} TN, {c['false_negative']} FN; with its complete model "
            f"(BEM, Ikeda) {cf['true_positive']} TP, {cf['false_positive']} FP, {cf['true_negative']} TN, "
            f"{cf['false_negative']} FN (the paper's model: {rp.confusion['true_positive']} TP, "
            f"{rp.confusion['false_positive']} FP) -> {out}")
