"""The hull model of a hull ship: its sections, equilibrium, Cummins radiation, viscous damping and diffraction.

:func:`hull_model` turns a :class:`~prctl.hull.ship.HullShip` into a :class:`prctl.model.hull_model.HullModel` (the
``"hull"`` model family, registered by :mod:`prctl.hull.ship`): the sections come from the ship's offsets with
the same resampling as its panel mesh (so the calm-water GZ is the mesh's), the radiation is the BEM table
identified as a state space (:func:`prctl.model.radiation.fit_radiation`), the viscous roll damping is Ikeda's (or the
ship.toml's measured values) as linear + quadratic damping at each speed, the diffraction the BEM's.
"""

from __future__ import annotations

import os

import casadi as ca
import numpy as np

from prctl.errors import DataError
from prctl.model.hull_model import HullModel, HullModelData
from prctl.model.radiation import fit_radiation
from prctl.model.wetted import HullSections, wetted_forces

from .geometry import Offsets, _resample

__all__ = ["hull_sections", "hull_model_data", "hull_model", "sway_yaw_neglect", "bem_linear_response"]


def hull_sections(hull) -> HullSections:
    """The hull's sections: its stations resampled to ``[geometry] n_side`` points per side (as its mesh), with
    the sides extended as its ship.toml says; offsets only (a panel mesh is not cut into sections yet)."""
    g = hull.geometry
    if not isinstance(g, Offsets):
        raise DataError(f"the hull model needs the hull as offsets (stations); ship {hull.ship.name!r} is a panel "
                        "mesh (use --model 3rd-order)")
    n_side = int(hull.ship.geometry.get("n_side", 24))
    rings = np.array([_resample(s, n_side) for s in g.sections])
    return HullSections.from_rings(g.x, rings, source=f"{hull.ship.geometry['file']} ({len(g.sections)} stations, "
                                                      f"{n_side} points per side, Simpson between stations)")


def _equilibrium(sec: HullSections, lo, rho, g, start, tables=None) -> tuple[float, float]:
    """(Z_G, θ) where the sections' heave force and pitch moment vanish (upright, calm water), by Newton (the forces
    from the sections' ``tables`` if given)."""
    q = ca.MX.sym("q", 2)
    Q = wetted_forces(sec, xG=lo.LCG, KG=lo.KG, mass=lo.mass, rho=rho, g=g, zG=q[0], phi=0.0, theta=q[1],
                      amplitude=[], k=[], phase=[], tables=tables)
    r = ca.vertcat(Q[0], Q[2])
    F = ca.Function("eq", [q], [r, ca.jacobian(r, q)])
    x = np.array(start, dtype=float)
    W = lo.mass * g
    for _ in range(50):
        rv, J = (np.array(v) for v in F(x))
        rv = rv.ravel()
        if abs(rv[0]) < 1e-10 * W and abs(rv[1]) < 1e-10 * W * 100:
            return float(x[0]), float(x[1])
        x = x - np.linalg.solve(J, rv)
    raise DataError("no calm-water equilibrium of the hull sections (Newton did not converge)")


def radiation_key(omega, A, B) -> str:
    """The key of a radiation fit: the BEM tables and the fitting code itself (a change of either refits)."""
    import hashlib
    from pathlib import Path

    from prctl.model import radiation

    h = hashlib.sha256()
    for a in (omega, A, B):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    h.update(Path(radiation.__file__).read_bytes())
    return h.hexdigest()[:20]


def cached_radiation_fit(name: str, omega, A, B, *, committed=None):
    """:func:`prctl.model.radiation.fit_radiation` of the BEM tables, kept in the hull cache folder
    (``PRCTL_HULL_CACHE_DIR``, else the user cache's ``prctl/hull``, as :func:`prctl.hull.ship.hull_cache_dir`) under
    a key of the tables and of the fitting code itself (a change of
    either refits). The fit takes 0.4 s for the S175 and ~40 s for container-2007-hull's table (its irregular
    frequencies make entries refit with A(∞) jointly). ``committed``: a ship's committed fit (``[bem]
    radiation_table``, JSON of :func:`prctl.model.radiation.radiation_to_json`), used first when its key matches."""
    import pickle
    from pathlib import Path

    from prctl._runtime.cache import cache_folder
    from prctl.model import radiation

    key = radiation_key(omega, A, B)
    if committed is not None and Path(committed).is_file():
        fit, attrs = radiation.radiation_from_json(Path(committed).read_text())
        if attrs.get("key") == key:
            return fit
    path = cache_folder("PRCTL_HULL_CACHE_DIR", "hull") / f"{name}-radiation-{key}.pkl"
    if path.is_file():
        try:
            fit = pickle.loads(path.read_bytes())
            if isinstance(fit, radiation.RadiationModel):
                return fit
        except Exception:  # a damaged or foreign file: fit again and replace it
            pass
    fit = fit_radiation(omega, A, B)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_bytes(pickle.dumps(fit))
        os.replace(tmp, path)  # atomic: a concurrent reader sees the whole file or none
    except OSError:
        pass  # a read-only cache: the fit is still returned
    return fit


#: how the hull model's wetted-hull forces may be evaluated (:func:`hull_model_data`)
WETTED = ("exact", "tables")
#: the default: the exact clipping (the reference; the tables pass the hull-model tests too, see the study page)
DEFAULT_WETTED = "exact"


def hull_model_data(hull, *, wetted: str | None = None, deta_m: float | None = None,
                    dphi_deg: float | None = None) -> HullModelData:
    """The data of the hull model of ``hull`` (a :class:`~prctl.hull.ship.HullShip`); a ship without offsets or
    without BEM radiation is a :class:`DataError` before any computation.

    ``wetted``: ``"exact"`` (the default and the reference: every section polygon clipped in closed form at every
    right-hand side) or ``"tables"`` (each section's wetted integrals from cubic B-spline tables over immersion and
    heel, :mod:`prctl.model.sectional_tables`, on a grid of ``deta_m`` [m] and ``dphi_deg`` [deg], built once and
    cached by content hash; about 3x faster, the S175's GZ within 0.03 % of the exact sections). The choice and
    the grid are stated in the model's notes (every result's ``ship_notes``). None (each): the ship.toml's
    ``[hull_model]`` (``wetted``, ``tables_deta_m``, ``tables_dphi_deg``), else :data:`DEFAULT_WETTED` and the tables'
    defaults."""
    from prctl.model import sectional_tables as st

    hm = hull.ship.hull_model
    wetted = hm.get("wetted", DEFAULT_WETTED) if wetted is None else wetted
    if wetted == "tables":
        deta_m = hm.get("tables_deta_m") if deta_m is None else deta_m
        dphi_deg = hm.get("tables_dphi_deg") if dphi_deg is None else dphi_deg
    elif hm.get("tables_deta_m") is not None or hm.get("tables_dphi_deg") is not None:
        raise DataError(f"ship.toml [hull_model] of {hull.ship.name!r}: tables_deta_m and tables_dphi_deg set the "
                        "sectional tables' grid: they need wetted = \"tables\"")

    if wetted not in WETTED:
        raise DataError(f"wetted must be one of {', '.join(WETTED)}, got {wetted!r}")
    if wetted == "exact" and (deta_m is not None or dphi_deg is not None):
        raise DataError("deta_m and dphi_deg set the sectional tables' grid: they need wetted = \"tables\"")
    if not hull.uses_bem:
        raise DataError(f"the hull model needs BEM radiation; ship {hull.ship.name!r} takes its added mass and damping "
                        f"from {hull.ship.hydrodynamics.get('source', 'values')!r} (give [hydrodynamics] source = "
                        "\"bem\" and a [bem] section in its ship.toml)")
    sec = hull_sections(hull)
    lo = hull.loading
    eq = hull.equilibrium
    tables = None
    if wetted == "tables":
        tables = st.cached_section_tables(sec, deta_m=st.DEFAULT_DETA_M if deta_m is None else deta_m,
                                          dphi_deg=st.DEFAULT_DPHI_DEG if dphi_deg is None else dphi_deg,
                                          name=hull.ship.name)
    zG, th = _equilibrium(sec, lo, hull.rho, hull.g, (eq.zG, eq.theta), tables)
    b = hull.bem()
    A = np.transpose(b["A"], (0, 2, 1))  # [omega, influenced, radiating]
    B = np.transpose(b["B"], (0, 2, 1))
    tab = hull.ship.bem.get("radiation_table")
    rad = cached_radiation_fit(hull.ship.name, b["omega"], A, B,
                               committed=None if not tab else hull.ship.folder / str(tab))
    Ar, Br, Cr, A_inf = rad.matrices()
    # A(∞) of a body at zero speed is symmetric; the fit's A35/A53 differ by the tail assumption beyond the grid
    # (measured 9.3e7 against 9.7e7 kg m for the S175): their mean keeps the inertia symmetric and the restoring
    # conservative (a free roll keeps its energy)
    asym = abs(A_inf[0, 2] - A_inf[2, 0]) / max(abs(A_inf[0, 2]), abs(A_inf[2, 0]), 1e-30)
    A_inf = 0.5 * (A_inf + A_inf.T)
    starts = np.cumsum([0] + [e.order for e in rad.entries])
    k33 = [k for k, e in enumerate(rad.entries) if (e.i, e.j) == (0, 0)]
    if not k33:
        raise DataError(f"the radiation fit of {hull.ship.name!r} has no heave entry 33: no forward-speed terms")
    heave_block = (int(starts[k33[0]]), int(starts[k33[0] + 1]))
    rd = hull.roll_damping()
    notes = list(hull.notes)
    headings = diff_h = fk_h = None
    if hull.ship.bem.get("headings_table"):
        bh = hull.bem_headings()
        headings = np.asarray(bh["headings"], dtype=float)
        if not (np.all(np.diff(headings) > 0) and headings[0] <= 1e-9 and headings[-1] >= np.pi - 1e-9):
            raise DataError(f"the BEM headings table of {hull.ship.name!r} must cover 0-180 deg in increasing order")
        if not np.allclose(bh["omega"], b["omega"]):
            raise DataError(f"the BEM headings table of {hull.ship.name!r} has another frequency grid than its BEM")
        diff_h = np.asarray(bh["F_D"][:, :, 1:4])
        fk_h = np.asarray(bh["F_FK"][:, :, 1:4])
        notes += [f"waves from any heading: BEM headings table {np.degrees(headings[0]):g}-"
                  f"{np.degrees(headings[-1]):g} deg by {np.degrees(headings[1] - headings[0]):g} deg, diffraction "
                  "interpolated linearly in heading",
                  "oblique seas: the surface across each section as its tangent plane; the small-amplitude "
                  "Froude-Krylov force corrected to the mesh's (BEM) linear one; along the hull (head and following "
                  "seas) the sections' pressure as it is",
                  "3-DOF in every heading: sway and yaw and their coupling with roll are left out"]
    errs = ", ".join(f"{k}: order {rad.order[k]}, A {100 * v['A']:.1f} %, B {100 * v['B']:.1f} %"
                     for k, v in rad.fit_error.items())
    notes += [
        "hull model: restoring and Froude-Krylov forces from the instantaneous wetted hull (sections, Smith effect)",
        "wetted-hull forces: " + ("exact (every section polygon clipped in closed form)" if tables is None else
                                  tables.describe() + " (wetted = tables; the exact clipping is the reference)"),
        f"radiation by Cummins' equation from the BEM on {b['omega'][0]:.3g}-{b['omega'][-1]:.3g} rad/s ({errs}; "
        f"passive: {rad.passivity.is_passive if rad.passivity else 'unchecked'})",
        "radiation at forward speed: Salvesen-Tuck-Faltinsen (1970) speed terms of A35, A53, B35, B53, A55, B55 "
        "applied to the fitted zero-speed heave kernel at every frequency (U A33(inf) gyroscopic coupling after Perez "
        "& Fossen, U K33 memory, U^2 Munk term; no transom terms); heave, roll and the excitation at zero speed",
        f"A(inf) heave-pitch coupling symmetrised (the fitted A35, A53 differed by {100 * asym:.1f} %)",
        f"diffraction from the BEM on {b['omega'][0]:.3g}-{b['omega'][-1]:.3g} rad/s, beyond it decaying as "
        "e^(-k T) above and as omega^2 below",
        f"viscous roll damping: {rd['source']} as B44 phi_dot + B44q |phi_dot| phi_dot",
    ]
    if rd.get("outside_limits"):
        notes.append("Ikeda's simplified method used OUTSIDE its limits: " + "; ".join(rd["outside_limits"]))
    if np.any(np.asarray(rd["B44q"]) < 0) or np.any(np.asarray(rd["B44_viscous"]) < 0):
        raise DataError(f"the viscous roll damping of {hull.ship.name!r} has a negative component (B44 "
                        f"{np.min(rd['B44_viscous']):.3g}, B44q {np.min(rd['B44q']):.3g}): give measured damping")
    return HullModelData(
        ship=hull.ship.name, sections=sec, mass=lo.mass, I_x=lo.I_x, I_y=lo.I_y, xG=lo.LCG, KG=lo.KG,
        zG_eq=zG, theta_eq=th, rho=hull.rho, g=hull.g, A_inf=A_inf, Ar=Ar, Br=Br, Cr=Cr,
        damping_U=np.asarray(rd["U"], dtype=float), B44_viscous=np.asarray(rd["B44_viscous"], dtype=float),
        B44q=np.asarray(rd["B44q"], dtype=float), omega_bem=np.asarray(b["omega"], dtype=float),
        diffraction=np.asarray(b["F_D"]), A44_bem=A[:, 1, 1].copy(), draught_m=float(lo.draught),
        headings=headings, diffraction_headings=diff_h, froude_krylov_headings=fk_h, heave_block=heave_block,
        tables=tables, notes=tuple(notes),
        provenance={"radiation_order": rad.order, "radiation_fit_error": rad.fit_error,
                    "mesh_equilibrium": {"zG_m": eq.zG, "theta_rad": eq.theta},
                    "sections_equilibrium": {"zG_m": zG, "theta_rad": th},
                    "wetted": wetted if tables is None else {"method": wetted, "deta_m": tables.deta,
                                                             "dphi_deg": float(np.degrees(tables.dphi)),
                                                             "coefficients": int(tables.coef.size),
                                                             "build_s": tables.build_s, "key": tables.key},
                    "damping": hull.damping_summary()},
    )


def _along_omega(grid, values, omega):
    """``values`` (n_grid, ...) linearly interpolated at ``omega`` along the first axis (exact at grid points)."""
    grid = np.asarray(grid, float)
    k = np.clip(np.searchsorted(grid, omega, side="right") - 1, 0, grid.size - 2)
    t = (omega - grid[k]) / (grid[k + 1] - grid[k])
    t = t.reshape((-1,) + (1,) * (values.ndim - 1))
    out = (1 - t) * values[k] + t * values[k + 1]
    return np.where(t == 0, values[k], out)


def bem_linear_response(hull, model: HullModel, omega, dofs, *, U: float = 0.0) -> np.ndarray:
    """The BEM's linear zero-speed response per metre of wave amplitude of the rigid-body system of ``dofs``
    (indices into :data:`prctl.hull.bem.HEADING_DOFS`: 0 sway, 1 heave, 2 roll, 3 pitch, 4 yaw) at wave
    frequencies ``omega`` [rad/s] (A, B and the excitation interpolated linearly on the headings table) from every
    heading of the table: (n_ω, n_χ, len(dofs)) complex [m, rad per m]. Mass and inertia the model's (yaw inertia
    taken as the pitch inertia: not in ship.toml), restoring the sections' calm-water stiffness, roll damping the
    BEM's radiation + the viscous linear part at speed U."""
    bh = hull.bem_headings()
    d = model.data
    om = np.atleast_1d(np.asarray(omega, float))
    M5 = np.diag([d.mass, d.mass, d.I_x, d.I_y, d.I_y])
    C5 = np.zeros((5, 5))
    C5[1:4, 1:4] = model.stiffness()
    B44v, _, _ = model.damping_at(U)
    A = _along_omega(bh["omega"], bh["A"], om)
    B = _along_omega(bh["omega"], bh["B"], om)
    F = _along_omega(bh["omega"], bh["F_FK"] + bh["F_D"], om)  # (n, n_chi, 5)
    ix = np.ix_(list(dofs), list(dofs))
    out = []
    for i, w in enumerate(om):
        Bi = B[i].T.copy()  # [influenced, radiating]
        Bi[2, 2] += B44v
        H5 = -w**2 * (M5 + A[i].T) + 1j * w * Bi + C5
        out.append(np.linalg.solve(H5[ix], F[i][:, list(dofs)].T).T)
    return np.array(out)


def sway_yaw_neglect(hull, model: HullModel | None = None, *, U: float = 0.0) -> dict:
    """The linear measure of the hull model's 3-DOF neglect of sway and yaw: the zero-speed roll response per metre
    of wave amplitude of the BEM's heave-roll-pitch system (the hull model's dofs) against its sway-heave-roll-
    pitch-yaw system (A24, A26, A46, B's and the sway and yaw excitation included), with the same mass, restoring
    and roll damping (:func:`bem_linear_response`), at every frequency and heading of the headings table.

    Returns a dict: ``omega_rad_s``, ``headings_deg``, ``ratio`` (|φ_3dof| / |φ_5dof|, (n_ω, n_χ); NaN in head and
    following seas, where neither system has a linear roll response), ``at_omega_0`` (per heading, interpolated at
    the hull model's ω_0), the same with sway added to the 3 dofs (``ratio_with_sway``, ``at_omega_0_with_sway``:
    how much of the neglect is sway's) and ``assumptions`` (yaw inertia I_z = I_y among them)."""
    model = model if model is not None else hull_model(hull)
    bh = hull.bem_headings()
    om = np.asarray(bh["omega"], float)
    roll5 = np.abs(bem_linear_response(hull, model, om, (0, 1, 2, 3, 4), U=U)[..., 2])
    ratio = np.abs(bem_linear_response(hull, model, om, (1, 2, 3), U=U)[..., 1]) / roll5
    ratio4 = np.abs(bem_linear_response(hull, model, om, (0, 1, 2, 3), U=U)[..., 2]) / roll5
    along = np.abs(np.sin(bh["headings"])) < 1e-12  # no linear roll excitation along the hull: no ratio
    ratio[:, along] = ratio4[:, along] = np.nan
    w0 = model.roll_natural_frequency()
    at0 = [float(np.interp(w0, om, ratio[:, j])) for j in range(ratio.shape[1])]
    at0_4 = [float(np.interp(w0, om, ratio4[:, j])) for j in range(ratio.shape[1])]
    return {"omega_rad_s": om, "headings_deg": np.degrees(bh["headings"]), "ratio": ratio, "omega_0_rad_s": w0,
            "at_omega_0": at0, "ratio_with_sway": ratio4, "at_omega_0_with_sway": at0_4, "U_m_s": float(U),
            "assumptions": ["zero-speed BEM", "yaw inertia I_z = I_y", "roll damping: BEM radiation + viscous "
                            "linear part at U (the quadratic part left out)"]}


def hull_model(hull, *, wetted: str | None = None, **grid) -> HullModel:
    """The hull model of a :class:`~prctl.hull.ship.HullShip` (``wetted`` and the tables' grid as
    :func:`hull_model_data`)."""
    return HullModel(hull_model_data(hull, wetted=wetted, **grid))


def write_radiation_table(hull, path=None):
    """Write the Cummins fit of ``hull``'s BEM tables (:class:`~prctl.hull.ship.HullShip`) as the committed table of
    its ``[bem] radiation_table`` (default: that file in the ship's folder), with its key; returns the path."""
    from pathlib import Path

    from prctl.model.radiation import fit_radiation, radiation_to_json

    tab = hull.ship.bem.get("radiation_table")
    if path is None and not tab:
        raise DataError(f"{hull.ship.name}: no [bem] radiation_table in its ship.toml")
    path = Path(path) if path is not None else hull.ship.folder / str(tab)
    b = hull.bem()
    A, B = np.transpose(b["A"], (0, 2, 1)), np.transpose(b["B"], (0, 2, 1))
    fit = fit_radiation(b["omega"], A, B)
    path.write_text(radiation_to_json(fit, key=radiation_key(b["omega"], A, B), ship=hull.ship.name,
                                      bem_key=b["key"], written_by="prctl.hull.timedomain.write_radiation_table"))
    return path
