"""A hull ship: its geometry, loading condition, hydrostatics, coefficients and the model built from them.

:func:`load_model` is the one entry point that turns a ship name or folder into a
:class:`~prctl.model.third_order.ShipModel`
(the paper's tables for ``container-2007``, the computed coefficient source for a hull ship); every command's
``--ship`` goes through it.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path

import numpy as np

from prctl._runtime.cache import cache_folder
from prctl.errors import ConditionError, DataError
from prctl.model.coefficients import COEFFICIENT_NAMES, CoefficientModel
from prctl.model.factors import apply_factors
from prctl.model.family import DEFAULT_FAMILY, family_builder, register_family
from prctl.model.ships import Ship, load_ship
from prctl.model.tables import load_ship_data
from prctl.model.third_order import ModelSource, ShipModel
from prctl.plant.actuators import actuator_spec
from prctl.seas.waves import BREAKING_STEEPNESS

from .coefficients import EXTRA_WAVE_TERMS, RESTORING_TERMS, HullCoefficients, compute_coefficients
from .geometry import Mesh, Offsets, read_geometry
from .hydrostatics import Equilibrium, Hydrostatics, Pose, Wave

__all__ = ["HullShip", "GMInWaves", "load_model", "write_bem", "paper_hybrid_model", "hull_cache_dir",
           "COEFFICIENTS_VERSION", "HULL_WAVE_NAMES", "check_draught", "draught_tolerance", "hull_model_ship"]

#: the coefficients of Tables 13-15 (hull-wave terms), which a hull provides
HULL_WAVE_NAMES = tuple(n for n in COEFFICIENT_NAMES if n.startswith(("Z_w", "K_w", "M_w")))

#: bump when the coefficient computation changes (invalidates cached coefficient sets)
COEFFICIENTS_VERSION = "hull-coefficients-5"
#: the roll radiation entries of the 3rd-order model's BEM source are taken at this fraction of ω_e: roll moves at
#: ω_e/2 in principal parametric resonance (:meth:`HullShip._bem_model_source`)
ROLL_FRACTION = 0.5
#: bump when the BEM set-up changes (invalidates cached and committed BEM tables)
BEM_VERSION = "bem-3"


def hull_cache_dir() -> Path:
    """Folder of cached coefficient sets: ``PRCTL_HULL_CACHE_DIR``, else the user cache ``prctl/hull``."""
    return cache_folder("PRCTL_HULL_CACHE_DIR", "hull")


def draught_tolerance(draught_m: float) -> float:
    """The largest difference [m] allowed between a ship.toml's stated ``draught_m`` and the mid draught its mass
    implies (the calm-water equilibrium of the hull): max(0.05 m, 1 % of the draught).

    The implied draught is that of the panel mesh, whose volume differs from the drawn hull's by a fraction of a
    per cent, and a stated draught is rounded (to 0.01-0.05 m); 1 % of the draught is about 1.2-1.5 % of the
    displacement (dV = A_wp dT, V = T A_wp C_b / C_wp), more than mesh and rounding give and less than any real
    change of loading. The floor of 0.05 m keeps small hulls from failing on the rounding of their draught alone.
    Beyond it the mass, the draught or the hull's scale is wrong, and the stated draught would otherwise be
    silently replaced by the implied one."""
    return max(0.05, 0.01 * float(draught_m))


def check_draught(ship: Ship, implied_m: float) -> None:
    """:class:`DataError` unless the ship.toml's ``draught_m`` agrees with the mid draught ``implied_m`` [m] of the
    hydrostatic equilibrium within :func:`draught_tolerance`."""
    stated = float(ship.loading["draught_m"])
    tol = draught_tolerance(stated)
    if abs(stated - implied_m) > tol:
        what = "mass" if "mass_kg" in ship.loading else "displacement"
        raise DataError(f"ship.toml [loading] draught_m = {stated:g} m contradicts the {implied_m:.3f} m its {what} "
                        f"implies (tolerance {tol:.3g} m): correct the {what} or the draught")


@dataclass(kw_only=True, frozen=True)
class _Loading:
    mass: float
    KG: float
    LCG: float
    I_x: float
    I_y: float
    draught: float


@dataclass(kw_only=True, frozen=True)
class GMInWaves:
    """GM_t as a head wave's crest moves along the hull (:meth:`HullShip.gm_in_waves`), with the wave and settings
    that produced it. Arrays per crest position: ``crest_x_m`` (hull frame, x forward) [m], ``GM_m`` [m],
    ``sinkage_m`` (downwards from the calm equilibrium) [m], ``trim_deg`` (bow up positive)."""

    ship: str
    wavelength_m: float
    height_m: float
    balanced: bool
    smith: bool
    wave: str
    crest_x_m: np.ndarray
    GM_m: np.ndarray
    sinkage_m: np.ndarray
    trim_deg: np.ndarray
    GM_calm_m: float

    @property
    def GM_mean_m(self) -> float:
        return float(np.mean(self.GM_m))

    @property
    def dGM_m(self) -> float:
        """Half the range of GM over the crest positions [m]."""
        return float(0.5 * (np.max(self.GM_m) - np.min(self.GM_m)))

    @property
    def dGM_over_GM(self) -> float:
        return self.dGM_m / self.GM_calm_m

    def summary(self) -> dict:
        """The scalars, for a summary.json (units in the names)."""
        return {"wavelength_m": self.wavelength_m, "height_m": self.height_m, "wave": self.wave,
                "balanced": self.balanced, "smith": self.smith, "GM_calm_m": self.GM_calm_m,
                "GM_mean_m": self.GM_mean_m, "dGM_m": self.dGM_m, "dGM_over_GM": self.dGM_over_GM}


class HullShip:
    """A ship defined by its hull (``kind = "hull"`` in ``ship.toml``).

    Everything is derived lazily and checked: the geometry (closed, reaching the deck edge or extended as the
    ship.toml says), the equilibrium (the hull must carry the mass), GM_t > 0.
    """

    def __init__(self, ship: Ship | str | Path, *, bem_settings: dict | None = None):
        self.ship = load_ship(ship)
        self._bem_settings = dict(bem_settings) if bem_settings is not None else None
        if self.ship.kind != "hull":
            raise DataError(f"ship {self.ship.name!r} is defined by the paper's tables, not by a hull")
        self.rho, self.g = self.ship.rho, self.ship.g
        self.notes: list[str] = []

    def require_bem(self) -> None:
        """A one-line :class:`DataError` unless the ship's radiation is a BEM's (what the hull model's Cummins
        radiation is fitted to)."""
        if not self.uses_bem:
            raise DataError(f"the hull model needs BEM radiation; ship {self.ship.name!r} has no [bem] (source = "
                            "\"bem\" in its [hydrodynamics])")

    # ------------------------------------------------------------------ geometry and loading
    @cached_property
    def geometry(self) -> Offsets | Mesh:
        geo = self.ship.geometry
        g = read_geometry(self.ship.geometry_file, scale=float(geo.get("scale", 1.0)),
                          offset=tuple(geo.get("offset_m", (0.0, 0.0, 0.0)))) \
            if self.ship.geometry_file.suffix.lower() not in (".mgf", ".csv") \
            else read_geometry(self.ship.geometry_file)
        D = float(self.ship.particulars["D_m"])
        if isinstance(g, Offsets):
            ext, flare = geo.get("extend_sides_to_m"), geo.get("extend_sides_flare_deg")
            if flare is not None and ext is None:
                raise DataError("ship.toml [geometry]: extend_sides_flare_deg needs extend_sides_to_m (the height the "
                                "flared sides reach)")
            if ext is not None:
                top = g.top
                g = g.extended(float(ext), flare_deg=float(flare or 0.0),
                               max_half_breadth=0.5 * float(self.ship.particulars["B_m"]))
                how = (f"flared outward at {float(flare):g} deg from the vertical (up to B/2; an assumption of "
                       "ship.toml, not the ship's lines)" if flare else "vertically")
                self.notes.append(f"hull sides extended {how} from z = {top:g} m to {float(ext):g} m above the "
                                  "keel (the offsets stop below the deck)")
            g.check_depth(D)
        else:
            top = float(g.bounds()[1][2] - g.bounds()[0][2])
            if top < D - 1e-6:
                raise DataError(f"the hull mesh reaches {top:g} m above the keel, below the deck edge D = {D:g} m")
        return g

    @cached_property
    def mesh(self) -> Mesh:
        g = self.geometry
        if isinstance(g, Mesh):
            return g
        geo = self.ship.geometry
        return g.mesh(n_side=int(geo.get("n_side", 24)), n_x=geo.get("n_x"))

    @cached_property
    def loading(self) -> _Loading:
        ld = self.ship.loading
        mass = float(ld["mass_kg"]) if "mass_kg" in ld else float(ld["displacement_m3"]) * self.rho
        draught = float(ld["draught_m"])
        LCG = float(ld["LCG_m"])
        lo_x, hi_x = (float(b[0]) for b in self.mesh.bounds())
        if not lo_x < LCG < hi_x:
            raise DataError(f"ship.toml [loading] LCG_m = {LCG:g} m lies outside the hull's length (x from "
                            f"{lo_x:.3f} to {hi_x:.3f} m in the frame of {self.ship.geometry['file']})")
        if "KG_m" in ld:
            KG = float(ld["KG_m"])
        else:  # GM_t given: KG = KB + BM - GM at the equilibrium (the upright equilibrium does not depend on KG)
            H = Hydrostatics(self.mesh, mass=mass, xG=LCG, KG=draught, rho=self.rho, g=self.g)
            eq = H.equilibrium(draught)
            gm0 = H.gm(Pose(eq.zG, 0.0, eq.theta))
            KG = draught + gm0 - float(ld["GM_t_m"])
        D = float(self.ship.particulars["D_m"])
        if not 0.0 < KG < D:  # KG_m itself is checked by load_ship; this is the KG a GM_t_m implies
            raise DataError(f"ship.toml [loading] GM_t_m = {float(ld['GM_t_m']):g} m puts G at KG = {KG:.3f} m, "
                            f"{'at or below the keel' if KG <= 0 else 'at or above the deck edge'}: KG must lie "
                            f"between 0 and [particulars] D_m = {D:g} m")
        I_x = float(ld["I_x_kg_m2"]) if "I_x_kg_m2" in ld else mass * float(ld["r_x_m"]) ** 2
        I_y = float(ld["I_y_kg_m2"]) if "I_y_kg_m2" in ld else mass * float(ld["r_y_m"]) ** 2
        fsc = float(ld.get("free_surface_m", 0.0))
        if self.ship.loading_name:
            self.notes.append(f"loading condition {self.ship.loading_name!r} (ship.toml [loadings."
                              f"{self.ship.loading_name}])")
        if fsc > 0:  # slack tanks: the virtual rise of G (GM_fluid = GM_solid - FSC; GZ less FSC sin(heel))
            if KG + fsc >= D:
                raise DataError(f"ship.toml [loading] KG + free_surface_m = {KG + fsc:.3f} m puts the virtual G at "
                                f"or above the deck edge D_m = {D:g} m")
            self.notes.append(f"free-surface correction {fsc:g} m: G raised virtually from KG {KG:.3f} m to "
                              f"{KG + fsc:.3f} m (GM and GZ are the fluid ones)")
            KG += fsc
        return _Loading(mass=mass, KG=KG, LCG=LCG, I_x=I_x, I_y=I_y, draught=draught)

    @cached_property
    def hydrostatics(self) -> Hydrostatics:
        lo = self.loading
        return Hydrostatics(self.mesh, mass=lo.mass, xG=lo.LCG, KG=lo.KG, rho=self.rho, g=self.g)

    @cached_property
    def equilibrium(self) -> Equilibrium:
        H = self.hydrostatics
        eq = H.equilibrium(self.loading.draught)
        check_draught(self.ship, eq.draught_mid_m)
        gm = H.gm(Pose(eq.zG, 0.0, eq.theta))
        if gm <= 0:
            raise DataError(f"the loading condition of {self.ship.name!r} has GM_t = {gm:.3f} m <= 0 (not upright-"
                            "stable): the model's roll restoring would be negative")
        return eq

    # ------------------------------------------------------------------ results
    def info(self) -> dict:
        """Particulars, hydrostatics at the calm-water equilibrium (matrices about G) and natural periods."""
        H, eq, lo = self.hydrostatics, self.equilibrium, self.loading
        if self.uses_bem:
            self.bem()  # first: its mesh is checked before any other work (a refused mesh is the only line)
        pose = Pose(eq.zG, 0.0, eq.theta)
        vol, cb = H.volume_and_centre(pose)
        wp = H.waterplane(pose)
        c = self.restoring()
        W = lo.mass * self.g
        hy = self.ship.hydrodynamics
        if self.uses_bem:
            b, rd = self.bem(), self.roll_damping()
            periods = {k: 2 * np.pi / w for k, w in self.natural_frequencies().items()}
            w0 = 2 * np.pi / periods["roll"]
            damping = {"B44_radiation": float(np.interp(w0, b["omega"], b["B"][:, 1, 1])),
                       "B44_viscous": float(rd["B44_viscous"][0]), "B44q": float(rd["B44q"][0]),
                       "B44": float(np.interp(w0, b["omega"], b["B"][:, 1, 1]) + rd["B44_viscous"][0]),
                       "at": f"omega_0 = {w0:.4f} rad/s, U = {rd['U'][0]:g} m/s", "source": rd["source"],
                       "ikeda_outside_limits": rd["outside_limits"], "method": rd["method"],
                       "accepted_outside_limits": rd["accepted"]}
            p_src = "undamped, uncoupled, with the BEM added mass at the natural frequency (solved consistently)"
        else:
            periods = {
                "heave": 2 * np.pi * np.sqrt((lo.mass + hy["A33"]) / c["Z_z"]),
                "roll": 2 * np.pi * np.sqrt((lo.I_x + hy["A44"]) / c["K_ph"]),
                "pitch": 2 * np.pi * np.sqrt((lo.I_y + hy["A55"]) / c["M_th"]),
            }
            damping = {"B44": hy["B44"], "B44q": hy["B44q"], "source": hy["source"]}
            p_src = f"undamped, uncoupled, with the added mass of ship.toml ({hy['source']})"
        return {
            "ship": self.ship.name,
            "geometry_file": self.ship.geometry["file"],
            "mesh_triangles": int(len(self.mesh.faces)),
            "L_pp_m": float(self.ship.particulars["L_pp_m"]), "B_m": float(self.ship.particulars["B_m"]),
            "D_m": float(self.ship.particulars["D_m"]),
            "mass_kg": lo.mass, "KG_m": lo.KG, "LCG_m": lo.LCG, "I_x_kg_m2": lo.I_x, "I_y_kg_m2": lo.I_y,
            "rho_kg_m3": self.rho, "g_m_s2": self.g,
            "draught_m": eq.draught_mid_m, "draught_aft_m": eq.draught_ap_m, "draught_fwd_m": eq.draught_fp_m,
            "trim_deg": float(np.degrees(eq.theta)),
            "volume_m3": vol, "waterplane_area_m2": wp["A_wp"], "x_f_m": float(wp["x_f"]),
            "LCB_m": float(cb[0] + lo.LCG), "KB_m": float(cb[2] + lo.KG),
            "GM_t_m": c["K_ph"] / W, "GM_L_m": c["M_th"] / W,
            "C33_N_m": c["Z_z"], "C44_N_m_rad": c["K_ph"], "C55_N_m_rad": c["M_th"], "C35_N": c["Z_th"],
            "natural_periods_s": periods,
            "natural_periods_source": p_src,
            "roll_damping": damping,
            "roll_restoring_polynomial_range_deg": self.cubic_roll_range(),
            "notes": list(self.notes),
        }

    def restoring(self) -> dict:
        """The body-motion restoring coefficients (Table 12 for this hull; calm water only)."""
        if "_restoring" not in self.__dict__:
            omega = self.omega_grid()  # the full set's cache entry has them (same method), else calm water only
            key = self._cache_key(omega, True)
            cached = self.__dict__.get("_coef_memo", {}).get(key) or self._stored_coefficients(key)
            if cached is not None:
                self._restoring = dict(cached.restoring)
            else:
                from prctl._runtime.cache import Ticker

                eq = self.equilibrium
                self._restoring = compute_coefficients(self.hydrostatics, eq.zG, eq.theta, None, g=self.g,
                                                       progress=Ticker("restoring coefficients",
                                                                       unit="poses of the hull")).restoring
        return self._restoring

    def cubic_roll_range(self, tol: float = 0.05, max_deg: float = 60.0, step_deg: float = 0.25) -> dict:
        """The roll angle [deg] up to which the model's restoring moment K_φ φ + K_φφφ φ³/6 (eqs. (31), (34) at the
        equilibrium heave and trim) stays within ``tol`` of the exact integral, and the same for the linear term."""
        from prctl._runtime.cache import Ticker

        H, eq, r = self.hydrostatics, self.equilibrium, self.restoring()
        out = {"tolerance": tol, "cubic_deg": max_deg, "linear_deg": max_deg}
        heels = np.arange(step_deg, max_deg + 1e-9, step_deg)
        tick = Ticker("cubic roll range", len(heels), "heel angles")
        for i, d in enumerate(heels):
            tick(i)
            ph = np.radians(d)
            exact = -H.generalized_forces(Pose(eq.zG, ph, eq.theta))[1]
            cubic = r["K_ph"] * ph + r["K_phphph"] * ph**3 / 6
            for key, model in (("cubic_deg", cubic), ("linear_deg", r["K_ph"] * ph)):
                if out[key] == max_deg and abs(model - exact) > tol * abs(exact):
                    out[key] = float(d - step_deg)
        tick(len(heels))
        return out

    def omega_grid(self) -> np.ndarray:
        gr = self.ship.grid
        return np.linspace(float(gr.get("omega_min", 0.2)), float(gr.get("omega_max", 1.6)), int(gr.get("n_omega", 40)))

    def _cache_key(self, omega: np.ndarray, smith: bool) -> str:
        import hashlib

        h = hashlib.sha256(self.ship.digest().encode() + COEFFICIENTS_VERSION.encode() + omega.tobytes()
                           + str(smith).encode())
        return h.hexdigest()[:24]

    def coefficients(self, omega=None, *, smith: bool = True, cache: bool = True) -> HullCoefficients:
        """Restoring and hull-wave coefficients on ``omega`` (default: the ship's grid), cached as NetCDF by a
        hash of the ship.toml, the hull file, the grid and the method's version."""
        omega = self.omega_grid() if omega is None else np.asarray(omega, dtype=float)
        memo = self.__dict__.setdefault("_coef_memo", {})
        key = self._cache_key(omega, smith)
        if key in memo:
            return memo[key]
        path = hull_cache_dir() / f"{self.ship.name}-{key}.nc"
        hc = self._stored_coefficients(key) if cache else None
        if hc is None:
            from prctl._runtime.cache import Ticker, notice

            eq = self.equilibrium
            notice(f"computing the restoring and hull-wave coefficients of {self.ship.name} once on {len(omega)} "
                   f"frequencies ({'cached afterwards in ' + str(path.parent) if cache else 'not cached'})")
            hc = compute_coefficients(self.hydrostatics, eq.zG, eq.theta, omega, g=self.g, smith=smith,
                                      progress=Ticker("coefficients", unit="poses of the hull", always_end=True))
            if cache:
                _write_cached(path, hc, self, key)
        memo[key] = hc
        return hc

    def _stored_coefficients(self, key: str) -> HullCoefficients | None:
        """The coefficients of ``key`` from the committed table (``[grid] coefficients_table``, when it is this
        ship's, grid's and method's: its key) or else from the hull cache; None if neither holds them."""
        tab = self.ship.grid.get("coefficients_table")
        hc = _read_cached(self.ship.folder / str(tab), key=key, remove_unreadable=False) if tab else None
        return hc if hc is not None else _read_cached(hull_cache_dir() / f"{self.ship.name}-{key}.nc")

    def write_coefficients_table(self, path=None) -> Path:
        """Write the coefficients on the ship's grid (Smith effect on) as the committed table of ``[grid]
        coefficients_table`` (default: that file in the ship's folder), with its key; returns the path."""
        tab = self.ship.grid.get("coefficients_table")
        if path is None and not tab:
            raise DataError(f"{self.ship.name}: no [grid] coefficients_table in its ship.toml")
        path = Path(path) if path is not None else self.ship.folder / str(tab)
        omega = self.omega_grid()
        hc = self.coefficients(omega, cache=False)
        _write_cached(path, hc, self, self._cache_key(omega, True))
        return path

    # ------------------------------------------------------------------ hydrodynamics (BEM + Ikeda)
    @property
    def uses_bem(self) -> bool:
        return self.ship.hydrodynamics.get("source") == "bem"

    def bem_settings(self) -> dict:
        if self._bem_settings is not None:
            return dict(self._bem_settings)
        b = self.ship.bem
        return {"n_side": int(b.get("n_side", 12)), "n_x": int(b.get("n_x", 4 * len(self.geometry.sections)
                                                                      if isinstance(self.geometry, Offsets) else 0)),
                "omega_min": float(b.get("omega_min", 0.2)), "omega_max": float(b.get("omega_max", 1.6)),
                "n_omega": int(b.get("n_omega", 30))}

    def _bem_key(self, settings: dict) -> str:
        import hashlib

        lo = self.loading
        h = hashlib.sha256(self.ship.geometry_file.read_bytes())
        h.update(json.dumps({"settings": settings, "mass": lo.mass, "KG": lo.KG, "LCG": lo.LCG, "rho": self.rho,
                             "g": self.g, "ext": self.ship.geometry.get("extend_sides_to_m"),
                             "version": BEM_VERSION}
                            | ({"flare": self.ship.geometry["extend_sides_flare_deg"]}
                               if self.ship.geometry.get("extend_sides_flare_deg") else {}),
                            sort_keys=True).encode())
        return h.hexdigest()[:24]

    def _bem_problem(self, s: dict):
        """(Hydrostatics of the BEM mesh, the calm-water equilibrium pose, the frequency grid [rad/s]) of settings
        ``s``: what :func:`prctl.hull.bem.solve_bem` and ``solve_bem_headings`` solve."""
        geo = self.geometry
        mesh = geo.mesh(n_side=s["n_side"], n_x=s["n_x"] or None, caps="ladder") if isinstance(geo, Offsets) \
            else self.mesh
        lo = self.loading
        H = Hydrostatics(mesh, mass=lo.mass, xG=lo.LCG, KG=lo.KG, rho=self.rho, g=self.g)
        eq = self.equilibrium
        return H, Pose(eq.zG, 0.0, eq.theta), np.linspace(s["omega_min"], s["omega_max"], s["n_omega"])

    def bem(self, *, settings: dict | None = None, cache: bool = True) -> dict:
        """Added mass, radiation damping and head-sea excitation of the hull by BEM (:mod:`prctl.hull.bem`) on the
        ``[bem]`` grid: from the ship's committed table (``[bem] table``) when its key matches the hull, loading and
        settings, else from the cache (NetCDF by the same key), else solved (minutes) and cached."""
        s = self.bem_settings() if settings is None else settings
        key = self._bem_key(s)
        memo = self.__dict__.setdefault("_bem_memo", {})
        if key in memo:
            return memo[key]
        tab = self.ship.bem.get("table")
        paths = ([self.ship.folder / str(tab)] if tab and settings is None and self._bem_settings is None else []) + \
            [hull_cache_dir() / f"{self.ship.name}-bem-{key}.nc"]
        res = None
        if cache:
            for p in paths:
                res = _read_bem(p, key)
                if res is not None:
                    break
        if res is None:
            from .bem import solve_bem

            res = solve_bem(*self._bem_problem(s), rho=self.rho, g=self.g,
                            title=_bem_title(self.ship.name, "BEM", paths[-1].parent if cache else None))
            res["key"], res["settings"] = key, s
            if cache:
                write_bem(paths[-1], res)
        memo[key] = res
        return res

    def heading_settings(self) -> dict:
        """The headings table's settings: the ``[bem]`` grid and ``[bem] headings_deg`` (default 0-180° by 15°)."""
        s = self.bem_settings()
        s["headings_deg"] = [float(v) for v in self.ship.bem.get("headings_deg", list(range(0, 181, 15)))]
        return s

    def bem_headings(self, *, cache: bool = True, progress=None) -> dict:
        """Radiation in sway, heave, roll, pitch and yaw and the excitation from every heading of
        :meth:`heading_settings` (:func:`prctl.hull.bem.solve_bem_headings`), for waves from any direction: from the
        ship's committed table (``[bem] headings_table``) when its key matches, else from the cache, else solved
        (about 10 s per frequency for the S175 on one core) and cached."""
        s = self.heading_settings()
        key = self._bem_key(s)
        memo = self.__dict__.setdefault("_bem_memo", {})
        if ("headings", key) in memo:
            return memo[("headings", key)]
        tab = self.ship.bem.get("headings_table")
        paths = ([self.ship.folder / str(tab)] if tab and self._bem_settings is None else []) + \
            [hull_cache_dir() / f"{self.ship.name}-bem-headings-{key}.nc"]
        res = None
        if cache:
            for p in paths:
                res = _read_bem_headings(p, key)
                if res is not None:
                    break
        if res is None:
            from .bem import solve_bem_headings

            res = solve_bem_headings(*self._bem_problem(s), np.radians(s["headings_deg"]), rho=self.rho, g=self.g,
                                     progress=progress, title=_bem_title(self.ship.name, "BEM headings table",
                                                                         paths[-1].parent if cache else None))
            res["key"], res["settings"] = key, s
            if cache:
                write_bem_headings(paths[-1], res)
        memo[("headings", key)] = res
        return res

    def ikeda_input(self):
        from .ikeda import IkedaInput

        eq, lo, hy = self.equilibrium, self.loading, self.ship.hydrodynamics
        L, B = float(self.ship.particulars["L_pp_m"]), float(self.ship.particulars["B_m"])
        d = eq.draught_mid_m
        vol, _ = self.hydrostatics.volume_and_centre(Pose(eq.zG, 0.0, eq.theta))
        cmid = float(hy["C_mid"]) if "C_mid" in hy else self._midship_coefficient(B, d)
        return IkedaInput(L=L, B=B, d=d, C_b=vol / (L * B * d), C_mid=cmid, OG=d - lo.KG,
                          l_BK=float(hy.get("bilge_keel_length_m", 0.0)),
                          b_BK=float(hy.get("bilge_keel_breadth_m", 0.0)),
                          rho=self.rho, g=self.g)

    def _midship_coefficient(self, B: float, d: float) -> float:
        g = self.geometry
        if not isinstance(g, Offsets):
            raise DataError("a mesh hull needs [hydrodynamics] C_mid (the midship section coefficient) for Ikeda")
        xm = 0.5 * (g.x[0] + g.x[-1])
        s = min(g.sections, key=lambda q: abs(q.x - xm))
        z = np.linspace(0.0, d, 400)
        y = np.interp(z, s.z, s.y)
        return float(2 * np.trapezoid(y, z) / (B * d))

    def natural_frequencies(self) -> dict:
        """Undamped, uncoupled natural frequencies [rad/s] of heave, roll and pitch with the BEM's added mass at the
        natural frequency: ω = sqrt(C / (m + A(ω))) by fixed-point iteration."""
        b, c, lo = self.bem(), self.restoring(), self.loading
        out = {}
        for name, i, m0, C in (("heave", 0, lo.mass, c["Z_z"]), ("roll", 1, lo.I_x, c["K_ph"]),
                               ("pitch", 2, lo.I_y, c["M_th"])):
            w = float(np.sqrt(C / m0))
            for _ in range(60):
                w = float(np.sqrt(C / (m0 + np.interp(w, b["omega"], b["A"][:, i, i]))))
            out[name] = w
        return out

    def roll_natural_frequency(self) -> float:
        """ω_0 = sqrt(K_φ / (I_x + A44(ω_0))) with the BEM's A44 [rad/s]."""
        return self.natural_frequencies()["roll"]

    def roll_damping(self, U_grid=None) -> dict:
        """Viscous roll damping of eq. (6) on a speed grid: measured values from ship.toml (which win), or Ikeda's
        simplified method at the roll natural frequency, equivalently linearised (:mod:`prctl.hull.ikeda`)."""
        from .ikeda import equivalent_damping

        gr, hy = self.ship.grid, self.ship.hydrodynamics
        U = np.linspace(float(gr.get("U_min_m_s", 0.0)), float(gr.get("U_max_m_s", 12.0)), 7) if U_grid is None \
            else np.asarray(U_grid, dtype=float)
        if hy.get("roll_damping", "ikeda") == "values" and self.uses_bem:
            return self._given_damping(U if U_grid is not None else None)
        h = self.ikeda_input()
        w0 = self.roll_natural_frequency()
        fits = [equivalent_damping(h, w0, float(u)) for u in U]
        rd = {"U": U, "B44_viscous": np.array([f["B44_viscous"] for f in fits]),
              "B44q": np.array([f["B44q"] for f in fits]), "omega": w0, "input": h,
              "source": "viscous: simplified Ikeda (Kawahara, Maekawa & Ikeda 2009; friction, eddy, bilge keels, "
                        f"lift) at omega_0 = {w0:.4f} rad/s, equivalently linearised over 2-20 deg; radiation: BEM",
              "fit_residual": max(f["fit_residual"] for f in fits), "outside_limits": fits[0]["outside_limits"],
              "method": "ikeda", "accepted": hy.get("accept_ikeda_outside_limits")}
        from .ikeda import damping_problems, equivalent_zeta

        b, lo = self.bem(), self.loading
        A44, B44r = (float(np.interp(w0, b["omega"], b[k][:, 1, 1])) for k in ("A", "B"))
        crit = 2.0 * np.sqrt(self.restoring()["K_ph"] * (lo.I_x + A44))
        zeta = equivalent_zeta(rd["B44_viscous"] + B44r, rd["B44q"], w0, crit)
        rd["zeta_eq_min"], rd["zeta_eq_U_m_s"] = float(np.min(zeta)), float(U[int(np.argmin(zeta))])
        pr = damping_problems(U, rd["B44_viscous"], rd["B44q"], B44_radiation=B44r, omega=w0, critical=crit)
        self._raise_damping(rd["outside_limits"] + pr["low"], pr["negative"])
        return rd

    def _given_damping(self, U_grid) -> dict:
        """``roll_damping = "values"``: the ship.toml's B44_viscous and B44q, constant or by speed
        (``roll_damping_U_m_s``: on its speeds, or interpolated linearly on ``U_grid``, clamped at its ends); with
        ``B44_includes_radiation`` the given linear value is the total (eq. (6): potential + viscous) and the BEM's
        radiation B44 at the roll natural frequency is subtracted (an error if that leaves it negative)."""
        hy, gr = self.ship.hydrodynamics, self.ship.grid
        by_u = hy.get("roll_damping_U_m_s")
        if by_u is not None:
            Ut = np.asarray(by_u, dtype=float)
            U = Ut if U_grid is None else np.asarray(U_grid, dtype=float)
            lin = np.interp(U, Ut, np.asarray(hy["B44_viscous"], dtype=float))
            quad = np.interp(U, Ut, np.asarray(hy["B44q"], dtype=float))
        else:
            U = np.linspace(float(gr.get("U_min_m_s", 0.0)), float(gr.get("U_max_m_s", 12.0)), 7) if U_grid is None \
                else np.asarray(U_grid, dtype=float)
            lin, quad = np.full(U.shape, float(hy["B44_viscous"])), np.full(U.shape, float(hy["B44q"]))
        source = str(hy["roll_damping_source"])
        # by speed: values from a source the ship.toml names (e.g. a paper's formula-based table), not a decay test
        out = {"U": U, "B44q": quad, "outside_limits": [], "method": "values" if by_u is not None else "measured",
               "accepted": None}
        if hy.get("B44_includes_radiation", False):
            w0 = self.roll_natural_frequency()
            b = self.bem()
            B44r = float(np.interp(w0, b["omega"], b["B"][:, 1, 1]))
            if np.any(lin - B44r < 0):
                raise DataError(f"ship.toml [hydrodynamics]: B44_viscous of {self.ship.name!r} ({np.min(lin):.4g} N m "
                                f"s) is below the BEM's radiation roll damping at omega_0 ({B44r:.4g}), although "
                                "B44_includes_radiation says it contains it")
            lin = lin - B44r
            out |= {"B44_radiation_at_omega_0": B44r, "omega": w0}
            source += (f"; the BEM's radiation B44 at omega_0 = {w0:.4f} rad/s ({B44r:.4g} N m s) subtracted from the "
                       "given linear value (it is the total), the radiation then by Cummins' equation")
        out |= {"B44_viscous": lin, "source": source}
        return out

    def _raise_damping(self, doubtful: list[str], negative: list[str]) -> None:
        """:class:`DataError` (one line) for Ikeda's damping outside its limits or below the plausibility floor
        (``doubtful``; unless ``[hydrodynamics] accept_ikeda_outside_limits`` gives the reason to use it anyway) or
        with a negative component (``negative``; always: the roll would gain energy)."""
        hy = self.ship.hydrodynamics
        measured = ("give measured roll damping instead ([hydrodynamics] roll_damping = \"values\" with B44_viscous "
                    "[N m s/rad], B44q [N m s2/rad2] and roll_damping_source; 'prctl roll-decay' fits them from a "
                    "decay record)")
        if negative:
            raise DataError(f"ship.toml [hydrodynamics]: Ikeda's simplified roll damping of {self.ship.name!r} has a "
                            f"negative component ({'; '.join(negative + doubtful)}): {measured}")
        if doubtful and not hy.get("accept_ikeda_outside_limits"):
            raise DataError(f"ship.toml [hydrodynamics]: Ikeda's simplified roll damping of {self.ship.name!r} is "
                            f"outside its validity ({'; '.join(doubtful)}): {measured}, or use it anyway with "
                            "accept_ikeda_outside_limits = \"<your reason>\"")

    def check_damping(self) -> None:
        """The roll damping checked before any BEM (:func:`prctl.app.cli.common.ship_check`): for Ikeda's method
        the limits known from the hull and loading alone (C_b, B/d, OG/d, C_mid, bilge keels) and the sign of
        every component at the undamped roll frequency without added mass sqrt(C44/I_x) (an upper bound of ω_0);
        :meth:`roll_damping` repeats the whole check at ω_0 once the BEM is known (ω̂ and the ζ floor need it).
        Measured values are checked when the ship.toml is read (:func:`prctl.model.ships.load_ship`)."""
        hy = self.ship.hydrodynamics
        if not self.uses_bem or hy.get("roll_damping", "ikeda") == "values":
            return
        from .ikeda import damping_problems, equivalent_damping, hull_limits

        h = self.ikeda_input()
        eq, lo = self.equilibrium, self.loading
        w_dry = float(np.sqrt(lo.mass * self.g * self.hydrostatics.gm(Pose(eq.zG, 0.0, eq.theta)) / lo.I_x))
        gr = self.ship.grid
        U = np.linspace(float(gr.get("U_min_m_s", 0.0)), float(gr.get("U_max_m_s", 12.0)), 7)
        fits = [equivalent_damping(h, w_dry, float(u)) for u in U]
        pr = damping_problems(U, [f["B44_viscous"] for f in fits], [f["B44q"] for f in fits])
        self._raise_damping(hull_limits(h), pr["negative"])

    def damping_summary(self) -> dict:
        """Which roll damping a result of this ship uses: ``method`` (``"ikeda"``, ``"measured"`` or
        ``"values"``), ``source``, ``outside_limits`` (Ikeda's violated limits), ``accepted`` (the ship.toml's reason
        for using Ikeda outside its validity, or None) and, for Ikeda, the lowest equivalent damping ratio on the
        speed grid at :data:`prctl.hull.ikeda.ZETA_AMPLITUDE_DEG` (``zeta_eq_min``)."""
        hy = self.ship.hydrodynamics
        if not self.uses_bem:
            return {"method": "values", "source": str(hy["source"]), "outside_limits": [], "accepted": None}
        rd = self.roll_damping()
        out = {k: rd[k] for k in ("method", "source", "outside_limits", "accepted")}
        if "zeta_eq_min" in rd:
            from .ikeda import ZETA_AMPLITUDE_DEG

            out |= {"zeta_eq_min": rd["zeta_eq_min"], "zeta_eq_at_deg": ZETA_AMPLITUDE_DEG,
                    "zeta_eq_min_U_m_s": rd["zeta_eq_U_m_s"]}
        return out

    def model_source(self, *, hydrodynamics: str | None = None) -> ModelSource:
        """The coefficient source of this ship; ``hydrodynamics="bem"`` forces the BEM + Ikeda path for a ship whose
        ship.toml gives values (e.g. to compare both)."""
        _ = self.equilibrium  # the loading condition checked (draught, GM_t) even when the coefficients are cached
        if self.uses_bem or hydrodynamics == "bem":
            return self._bem_model_source()
        hc = self.coefficients()
        hy = self.ship.hydrodynamics
        gr = self.ship.grid
        values = {n: np.full(hc.omega.shape, float(hy[n])) for n in COEFFICIENT_NAMES if n in hy}
        values.update(hc.wave)
        src = CoefficientModel.from_omega_grid(
            hc.omega, values, U_range=(float(gr.get("U_min_m_s", 0.0)), float(gr.get("U_max_m_s", 12.0))),
            centre=self._reference(),
            source=f"restoring and hull-wave coefficients and Froude-Krylov excitation (no diffraction) computed "
                   f"from the hull {self.ship.geometry['file']}; added mass and damping: {hy['source']}")
        lo = self.loading
        notes = tuple(self.notes) + ("excitation: Froude-Krylov only (no diffraction)",
                                     f"added mass and damping: {hy['source']}")
        return ModelSource(ship=self.ship.name, coefficients=src, rigid={"m": lo.mass, "I_x": lo.I_x, "I_y": lo.I_y},
                           restoring=dict(hc.restoring),
                           experiments=(), data=None, notes=notes, damping=self.damping_summary(),
                           actuators=actuator_spec(self.ship))

    def _reference(self):
        gr = self.ship.grid
        L = float(self.ship.particulars["L_pp_m"])
        om_ref = float(gr.get("reference_omega", np.sqrt(2 * np.pi * self.g / L)))  # lambda = L_pp
        U_mid = 0.5 * (float(gr.get("U_min_m_s", 0.0)) + float(gr.get("U_max_m_s", 12.0)))
        return om_ref, float(gr.get("reference_U_m_s", U_mid))

    def _bem_model_source(self, *, roll_fraction: float = ROLL_FRACTION,
                          speed_correction: str | None = "stf") -> ModelSource:
        """The 3rd-order model's coefficients of a ship with BEM radiation: hull-wave terms from the hull, the BEM's
        radiation and excitation, Ikeda's (or measured) roll damping.

        Radiation frequencies: heave and pitch move at ω_e, so their entries are taken there; roll moves at ω_e/2
        in principal parametric resonance (the Floquet multiplier −1: a period of two encounter periods), so A44 and
        B44 are taken at ``roll_fraction`` · ω_e (:data:`ROLL_FRACTION`). The choice is exact on the principal
        tongue, which is where the onset is; away from it (a forced roll at ω_e in beam-like seas, the second
        tongue at ω_e ≈ ω_0) the roll moves at other frequencies and the value is the principal tongue's. A fixed
        ω_0 was not chosen: across the tongue (tuning 1.8-2.4) the 2:1 response follows ω_e/2, not ω_0.
        Forward speed: ``speed_correction="stf"`` applies Salvesen, Tuck & Faltinsen (1970) to the heave-pitch
        entries (:data:`prctl.model.coefficients.STF_TERMS`); ``None`` keeps the zero-speed BEM at every speed (for
        comparison only)."""
        hc, b, rd = self.coefficients(), self.bem(), self.roll_damping()
        gr = self.ship.grid
        names = ("A33", "A35", "A44", "A53", "A55", "B33", "B35", "B44", "B53", "B55")
        idx = {"3": 0, "4": 1, "5": 2}
        enc = {}
        for n in names:
            M = b["A"] if n[0] == "A" else b["B"]
            enc[n] = M[:, idx[n[2]], idx[n[1]]]  # row: influenced (the equation), column: radiating
        F = b["F_FK"] + b["F_D"]
        om_vals = {n: (hc.omega, hc.wave[n]) for n in HULL_WAVE_NAMES}
        for n, i in (("F3", 0), ("F5", 2)):
            om_vals[n + "_re"], om_vals[n + "_im"] = (b["omega"], F[:, i].real), (b["omega"], F[:, i].imag)
        lo_om, hi_om = max(hc.omega[0], b["omega"][0]), min(hc.omega[-1], b["omega"][-1])
        roll_at = "omega_e" if roll_fraction == 1.0 else f"{roll_fraction:g} omega_e"
        speed = ("Salvesen-Tuck-Faltinsen (1970) speed terms in A35, A53, B35, B53, A55, B55" if speed_correction
                 else "no speed correction")
        src = CoefficientModel.from_hull_grids(
            om_vals, b["omega"], enc, rd["U"], {"B44": rd["B44_viscous"], "B44q": rd["B44q"]},
            U_range=(float(gr.get("U_min_m_s", 0.0)), float(gr.get("U_max_m_s", 12.0))), omega_range=(lo_om, hi_om),
            centre=self._reference(), g=self.g, roll_fraction=roll_fraction, speed_correction=speed_correction,
            source=f"restoring and hull-wave coefficients computed from the hull {self.ship.geometry['file']}; added "
                   f"mass and radiation damping (heave, pitch at omega_e, roll at {roll_at}; {speed}) and head-sea "
                   f"excitation (Froude-Krylov + diffraction, at omega) by BEM (capytaine "
                   f"{b.get('capytaine_version', '')}, {b['mesh']['panels']} panels); roll damping {rd['source']}")
        lo = self.loading
        if speed_correction == "stf":
            speed_note = ("forward speed: radiation of the zero-speed BEM with the Salvesen-Tuck-Faltinsen (1970) "
                          "speed terms (A35 - U B33/omega_e^2, A53 + U B33/omega_e^2, B35 + U A33, B53 - U A33, "
                          "A55 + U^2 A33/omega_e^2, B55 + U^2 B33/omega_e^2; no transom end terms), excitation at "
                          "omega "
                          "(zero-speed BEM)")
        else:
            speed_note = ("forward speed: zero-speed BEM radiation and excitation, no speed correction of the "
                          "coefficients")
        notes = tuple(self.notes) + (
            f"radiation frequencies: heave and pitch at omega_e, roll (A44, B44) at {roll_at} (the roll response "
            "frequency in principal parametric resonance)", speed_note)
        if rd["outside_limits"]:
            notes += ("Ikeda's simplified method used OUTSIDE its limits: " + "; ".join(rd["outside_limits"])
                      + f" (accepted in ship.toml: {rd['accepted']})",)
        return ModelSource(ship=self.ship.name, coefficients=src, rigid={"m": lo.mass, "I_x": lo.I_x, "I_y": lo.I_y},
                           restoring=dict(hc.restoring),
                           experiments=(), data=None, notes=notes, damping=self.damping_summary(),
                           actuators=actuator_spec(self.ship))

    def gz(self, heel_deg) -> np.ndarray:
        """GZ [m] at constant displacement with free sinkage and trim."""
        return self.hydrostatics.gz_curve(self.equilibrium, np.asarray(heel_deg, dtype=float))

    def gm_wave(self, wavelength_m: float | None = None, height_m: float | None = None) -> tuple[float, float]:
        """(λ, H) [m] of the GM-in-waves wave (default λ = L_pp, H = 0.0167 L_pp), checked: positive, finite and not
        breaking (:class:`ConditionError` otherwise)."""
        L = float(self.ship.particulars["L_pp_m"])
        lam = L if wavelength_m is None else float(wavelength_m)
        Hh = 0.0167 * L if height_m is None else float(height_m)
        if lam <= 0 or Hh < 0 or not np.isfinite(lam) or not np.isfinite(Hh):
            raise ConditionError(f"wave length and height must be positive and finite, got {lam}, {Hh}")
        if Hh / lam > BREAKING_STEEPNESS:
            raise ConditionError(f"a wave of H/lambda = {Hh / lam:.3f} > {BREAKING_STEEPNESS} breaks: outside any "
                                 "wave model")
        return lam, Hh

    def gm_in_waves(self, *, wavelength_m: float | None = None, height_m: float | None = None, n: int = 21,
                    balance: bool = True, smith: bool = False) -> GMInWaves:
        """GM_t as the crest moves along the hull (one wavelength, ``n`` positions), the ship balanced in sinkage
        and trim at each (``balance``); default wave λ = L_pp, H = 0.0167 L_pp (the wave of the IMO
        second-generation intact-stability level-1 check; not a regulatory verdict). The pressure is hydrostatic
        under the wave profile unless ``smith``."""
        lam, Hh = self.gm_wave(wavelength_m, height_m)
        H, eq, lo = self.hydrostatics, self.equilibrium, self.loading
        k = 2 * np.pi / lam
        gm0 = H.gm(Pose(eq.zG, 0.0, eq.theta))
        rows = []
        start = (eq.zG, eq.theta)
        for xc in np.linspace(0.0, lam, n, endpoint=False) + 0.5 * (H.x_aft + H.x_fwd):
            xc_rel = xc - lo.LCG  # crest position in the earth frame (X from G)
            wave = Wave(amplitude=0.5 * Hh, k=k, phase=-k * xc_rel, smith=smith)
            zG, th = H.balance(0.0, start, wave) if balance else start
            if balance:
                start = (zG, th)
            gm = H.gm(Pose(zG, 0.0, th), wave)
            rows.append((xc, gm, eq.zG - zG, float(np.degrees(th))))
        a = np.array(rows)
        return GMInWaves(
            ship=self.ship.name, wavelength_m=float(lam), height_m=float(Hh), balanced=bool(balance), smith=bool(smith),
            wave="IMO 2nd-generation level-1 wave (lambda = L_pp, H = 0.0167 L_pp)"
            if wavelength_m is None and height_m is None else "user wave",
            crest_x_m=a[:, 0], GM_m=a[:, 1], sinkage_m=a[:, 2], trim_deg=a[:, 3], GM_calm_m=float(gm0))


# ---------------------------------------------------------------------------------------------- cache
def _bem_title(name: str, what: str, where: Path | None) -> str:
    """The start of the line before a BEM solve (minutes; nothing is said when the solution comes from a table or
    the cache)."""
    keep = f"cached afterwards in {where}" if where is not None else "not cached"
    return f"solving the {what} of {name} once ({keep})"


def _write_cached(path: Path, hc: HullCoefficients, hs: HullShip, key: str = "") -> None:
    import xarray as xr

    path.parent.mkdir(parents=True, exist_ok=True)
    terms = list(RESTORING_TERMS)
    ds = xr.Dataset(
        {n: ("omega", np.asarray(v)) for n, v in hc.wave.items()}
        | {f"error_{n}": ("omega", np.asarray(v)) for n, v in hc.wave_error.items()}
        | {f"extra_{n}": ("omega", np.asarray(v)) for n, v in hc.extra.items()}
        | {"restoring": ("term", [hc.restoring[t] for t in terms]),
           "restoring_error": ("term", [hc.restoring_error[t] for t in terms])},
        coords={"omega": ("omega", hc.omega, {"units": "rad/s"}), "term": terms},
        attrs={"ship": hs.ship.name, "method": COEFFICIENTS_VERSION, "steps": json.dumps(list(hc.steps)),
               "smith": int(hc.smith), "geometry_file": str(hs.ship.geometry["file"]), "key": key},
    )
    tmp = path.with_suffix(f".tmp{os.getpid()}")
    ds.to_netcdf(tmp, engine="h5netcdf")
    os.replace(tmp, path)


def _load_netcdf(path: Path, *, remove_unreadable: bool):
    """The dataset at ``path`` loaded into memory, or None if there is none or it cannot be read (a cache entry
    that cannot be read is removed and recomputed; a committed table is left alone)."""
    if not path.is_file():
        return None
    import xarray as xr

    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            return ds.load()
    except Exception:  # noqa: BLE001 - any unreadable file is treated as absent
        if remove_unreadable:
            path.unlink(missing_ok=True)
        return None


def _read_cached(path: Path, *, key: str | None = None, remove_unreadable: bool = True) -> HullCoefficients | None:
    """The coefficients stored at ``path``, or None (no file, unreadable, or, with ``key``, another key's)."""
    ds = _load_netcdf(path, remove_unreadable=remove_unreadable)
    if ds is None or (key is not None and ds.attrs.get("key") != key):
        return None
    terms = [str(t) for t in ds["term"].values]
    wave = {n: ds[n].values for n in ds.data_vars if not n.startswith(("error_", "extra_", "restoring"))}
    err = {n[6:]: ds[n].values for n in ds.data_vars if n.startswith("error_")}
    extra = {n[6:]: ds[n].values for n in ds.data_vars if n.startswith("extra_")}
    if set(extra) != {f"{t}_{p}" for t in EXTRA_WAVE_TERMS for p in "cs"}:
        return None
    return HullCoefficients(restoring=dict(zip(terms, map(float, ds["restoring"].values), strict=True)),
                            restoring_error=dict(zip(terms, map(float, ds["restoring_error"].values), strict=True)),
                            omega=ds["omega"].values, wave=wave, wave_error=err, extra=extra,
                            steps=tuple(json.loads(ds.attrs["steps"])),
                            smith=bool(ds.attrs["smith"]))


def write_bem(path: Path, res: dict) -> None:
    """A BEM solution (:func:`prctl.hull.bem.solve_bem`) as NetCDF: added mass, radiation damping and the
    Froude-Krylov and diffraction forces over (omega, dof) [SI], capytaine's dimension names."""
    import xarray as xr

    path.parent.mkdir(parents=True, exist_ok=True)
    dof = ["heave", "roll", "pitch"]
    ds = xr.Dataset(
        {"added_mass": (("omega", "influenced_dof", "radiating_dof"), np.transpose(res["A"], (0, 2, 1))),
         "radiation_damping": (("omega", "influenced_dof", "radiating_dof"), np.transpose(res["B"], (0, 2, 1))),
         "froude_krylov_re": (("omega", "influenced_dof"), res["F_FK"].real),
         "froude_krylov_im": (("omega", "influenced_dof"), res["F_FK"].imag),
         "diffraction_re": (("omega", "influenced_dof"), res["F_D"].real),
         "diffraction_im": (("omega", "influenced_dof"), res["F_D"].imag)},
        coords={"omega": ("omega", res["omega"], {"units": "rad/s"}), "influenced_dof": dof, "radiating_dof": dof},
        attrs={"key": res["key"], "settings": json.dumps(res["settings"]), "mesh": json.dumps(res["mesh"]),
               "capytaine_version": res.get("capytaine_version", ""), "method": BEM_VERSION,
               "convention": "z down, roll starboard down, pitch bow up, about G; excitation per metre of wave "
                             "amplitude as Re[F exp(i psi)], zeta = Re[A exp(i(kX + psi))], head seas, phase at G",
               "units": "added mass kg, kg m, kg m2; damping kg/s, kg m/s, kg m2/s; force N/m, moment N m/m"},
    )
    tmp = path.with_suffix(f".tmp{os.getpid()}")
    ds.to_netcdf(tmp, engine="h5netcdf")
    os.replace(tmp, path)


def write_bem_headings(path: Path, res: dict) -> None:
    """A headings BEM solution (:func:`prctl.hull.bem.solve_bem_headings`) as NetCDF over (omega, heading, dof)."""
    import xarray as xr

    path.parent.mkdir(parents=True, exist_ok=True)
    dof = ["sway", "heave", "roll", "pitch", "yaw"]
    hd = np.degrees(res["headings"])
    ds = xr.Dataset(
        {"added_mass": (("omega", "influenced_dof", "radiating_dof"), np.transpose(res["A"], (0, 2, 1))),
         "radiation_damping": (("omega", "influenced_dof", "radiating_dof"), np.transpose(res["B"], (0, 2, 1))),
         "froude_krylov_re": (("omega", "heading", "influenced_dof"), res["F_FK"].real),
         "froude_krylov_im": (("omega", "heading", "influenced_dof"), res["F_FK"].imag),
         "diffraction_re": (("omega", "heading", "influenced_dof"), res["F_D"].real),
         "diffraction_im": (("omega", "heading", "influenced_dof"), res["F_D"].imag)},
        coords={"omega": ("omega", res["omega"], {"units": "rad/s"}),
                "heading": ("heading", hd, {"units": "deg", "long_name": "direction the waves travel, from the "
                                            "bow (180 head seas, 0 following, 90 from starboard)"}),
                "influenced_dof": dof, "radiating_dof": dof},
        attrs={"key": res["key"], "settings": json.dumps(res["settings"]), "mesh": json.dumps(res["mesh"]),
               "capytaine_version": res.get("capytaine_version", ""), "method": BEM_VERSION,
               "convention": "sway to port, heave down, roll starboard down, pitch bow up, yaw bow to port, about G; "
                             "excitation per metre of wave amplitude as Re[F exp(i psi)], zeta = Re[A exp(i(-k cos "
                             "chi X - k sin chi Y + psi))], phase at G",
               "units": "added mass kg, kg m, kg m2; damping kg/s, kg m/s, kg m2/s; force N/m, moment N m/m"},
    )
    tmp = path.with_suffix(f".tmp{os.getpid()}")
    ds.to_netcdf(tmp, engine="h5netcdf")
    os.replace(tmp, path)


def _read_bem_headings(path: Path, key: str) -> dict | None:
    ds = _load_netcdf(path, remove_unreadable=False)
    if ds is None or ds.attrs.get("key") != key:
        return None
    return {"omega": ds["omega"].values, "headings": np.radians(ds["heading"].values),
            "A": np.transpose(ds["added_mass"].values, (0, 2, 1)),
            "B": np.transpose(ds["radiation_damping"].values, (0, 2, 1)),
            "F_FK": ds["froude_krylov_re"].values + 1j * ds["froude_krylov_im"].values,
            "F_D": ds["diffraction_re"].values + 1j * ds["diffraction_im"].values,
            "mesh": json.loads(ds.attrs["mesh"]), "settings": json.loads(ds.attrs["settings"]), "key": key,
            "capytaine_version": ds.attrs.get("capytaine_version", ""), "path": str(path)}


def _read_bem(path: Path, key: str) -> dict | None:
    ds = _load_netcdf(path, remove_unreadable=False)
    if ds is None or ds.attrs.get("key") != key:
        return None
    A = np.transpose(ds["added_mass"].values, (0, 2, 1))
    B = np.transpose(ds["radiation_damping"].values, (0, 2, 1))
    return {"omega": ds["omega"].values, "A": A, "B": B,
            "F_FK": ds["froude_krylov_re"].values + 1j * ds["froude_krylov_im"].values,
            "F_D": ds["diffraction_re"].values + 1j * ds["diffraction_im"].values,
            "mesh": json.loads(ds.attrs["mesh"]), "settings": json.loads(ds.attrs["settings"]), "key": key,
            "capytaine_version": ds.attrs.get("capytaine_version", ""), "path": str(path)}


# ---------------------------------------------------------------------------------------------- models
def table16_phase_reference(hull: HullShip, data=None) -> float:
    """The longitudinal position x0 [m, from G] at which the paper's Table 16 phases are referenced, estimated by
    least squares: the hull's Froude-Krylov F3, F5 (phase at G) shifted by e^{i k x0} against Table 16's α3, α5
    at the experiments' wave frequencies (U = 5.4806 m/s arm). The paper does not state its reference."""
    data = data if data is not None else load_ship_data()
    hc = hull.coefficients()
    om_of = {round(e.omega_e_table, 4): e.omega for e in data.experiments}
    g = data.excitation.grid
    om = np.array([om_of[round(w, 4)] for w in g])
    k = om**2 / hull.g
    cost = np.zeros(4001)
    xs = np.linspace(-1.0, 1.0, cost.size) * float(hull.ship.particulars["L_pp_m"])
    for n in ("F3", "F5"):
        paper = data.excitation.column(n) * np.exp(1j * data.excitation.column("alpha" + n[1]))
        ours = np.interp(om, hc.omega, hc.wave[n + "_re"]) + 1j * np.interp(om, hc.omega, hc.wave[n + "_im"])
        cost += np.array([np.sum(np.angle(paper / (ours * np.exp(1j * k * x))) ** 2) for x in xs])
    return float(xs[int(np.argmin(cost))])


def paper_hybrid_model(hull: HullShip, *, data=None, x0: float | None = None) -> ShipModel:
    """The paper's model with a hull's restoring (Table 12) and hull-wave (Tables 13-15) coefficients, and the
    paper's inertia, added mass, damping and excitation (Tables 9-11, 16) kept: the honest comparison of a hull's
    Section 3 coefficients on the paper's 22 experiments (the hull is not the paper's). The hull-wave terms are
    moved to the phase reference of Table 16 (:func:`table16_phase_reference`), so that they keep their phase
    relative to the excitation (``x0`` [m from G]: that reference when already computed)."""
    data = data if data is not None else load_ship_data()
    paper = ModelSource.paper(data)
    hc = hull.coefficients()
    x0 = table16_phase_reference(hull, data) if x0 is None else float(x0)
    shift = np.exp(1j * hc.omega**2 / hull.g * x0)
    vals = {}
    for n in {m[:-2] for m in HULL_WAVE_NAMES}:
        c = (np.asarray(hc.wave[n + "_c"]) - 1j * np.asarray(hc.wave[n + "_s"])) * shift  # a − i b, moved to x0
        vals[n + "_c"], vals[n + "_s"] = c.real, -c.imag
    cm = paper.coefficients.with_omega_coefficients(
        hc.omega, vals,
        source=f"Tables 10, 11, 16 of the paper; Tables 12-15 computed from the hull {hull.ship.name} "
               f"({hull.ship.geometry['file']}), phases moved to x0 = {x0:.1f} m from G (Table 16's reference)")
    name = f"container-2007 with {hull.ship.name} restoring and hull-wave coefficients"
    notes = tuple(hull.notes) + ("restoring and hull-wave coefficients from the hull, the rest the paper's",)
    return ShipModel(source=ModelSource(ship=name, coefficients=cm, rigid=dict(paper.rigid),
                                        restoring=dict(hull.restoring()) | dict(hc.restoring),
                                        experiments=paper.experiments, data=data, notes=notes,
                                        damping=dict(paper.damping)))



def load_model(ship: str | Path | Ship | None = None, *, family: str = DEFAULT_FAMILY):
    """The model of a ship by name or folder (default: the paper's container ship, its tables) in model family
    ``family`` (:mod:`prctl.model.family`: ``"3rd-order"``, the paper's model with this ship's coefficients, or
    ``"hull"``, the large-roll model from the wetted hull)."""
    return family_builder(family)(ship)


def _third_order(ship: str | Path | Ship | None = None) -> ShipModel:
    s = load_ship(ship)
    if s.kind == "tables":
        data = load_ship_data(s.tables if s.tables and (s.tables / "table06_conditions.csv").is_file() else None)
        src = replace(ModelSource.paper(data, name=s.name), actuators=actuator_spec(s))
        if not s.factors:
            return ShipModel(source=src)
        note = ("the paper's coefficients times factors fitted to the 22 tank tests (prctl calibrate): "
                + ", ".join(f"{k} x {v:.4g}" for k, v in s.factors.items())
                + "; fitted within omega 0.4425-0.4893 rad/s, U 4.66-7.67 m/s, A_w 1.5-3.5 m")
        damping = dict(src.damping)
        if "B44" in s.factors:
            damping["source"] += f", B44 times the calibration factor {s.factors['B44']:.4g} (prctl calibrate)"
        return apply_factors(ShipModel(source=replace(src, notes=src.notes + (note,), damping=damping)), s.factors)
    return ShipModel(source=HullShip(s).model_source())


def hull_model_ship(ship: str | Path | Ship | None = None, *, bem: bool = False) -> HullShip:
    """The :class:`HullShip` of a ship defined by its hull (a :class:`DataError` for one defined by tables), with
    BEM radiation if ``bem`` (the hull model's radiation: a one-line error before any work otherwise); what else the
    hull model needs (offsets) is checked by :func:`prctl.hull.timedomain.hull_model_data` before its first
    computation."""
    s = load_ship(ship)
    if s.kind != "hull":
        raise DataError(f"the hull model needs a ship defined by its hull; {s.name!r} is defined by the paper's "
                        "tables (use the 3rd-order model, or a hull ship such as s175)")
    hs = HullShip(s)
    if bem:
        hs.require_bem()
    return hs


def _hull_family(ship: str | Path | Ship | None = None):
    from .timedomain import hull_model

    return hull_model(hull_model_ship(ship))


register_family(DEFAULT_FAMILY, _third_order)
register_family("hull", _hull_family)
