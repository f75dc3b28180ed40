"""Ships as data: a folder with a ``ship.toml``, loaded into a frozen :class:`Ship`.

Shipped ships live in ``data/ships/NAME/`` (``prctl.data``); a user's ship is any folder with a ``ship.toml``
(``--ship PATH``). Two kinds:

* ``kind = "tables"``: the paper's container ship, whose coefficients are the paper's Tables 9-16 (the default
  ship, ``container-2007``);
* ``kind = "hull"``: a hull geometry file and a loading condition; restoring and hull-wave coefficients are
  computed from the hull (:mod:`prctl.hull`), added mass and damping come from the file's
  ``[hydrodynamics]`` section (values with their source) until a BEM solution is available.

Every field is checked when the file is read (missing, non-finite, out of range: :class:`DataError`, naming the
field), before any computation. Lengths in metres, masses in kilograms, SI throughout; the field names carry the
unit.
"""

from __future__ import annotations

import hashlib
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from types import MappingProxyType

from prctl._runtime.schema import NUMBER, POSITIVE, Key, check_table, exactly_one
from prctl.errors import DataError, PrctlError

__all__ = ["Ship", "load_ship", "ship_names", "DEFAULT_SHIP", "HYDRO_COEFFICIENTS"]

DEFAULT_SHIP = "container-2007"

#: added mass and damping a hull ship's [hydrodynamics] must give (entries of A and B, eqs. (4)-(6))
HYDRO_COEFFICIENTS = ("A33", "A35", "A44", "A53", "A55", "B33", "B35", "B44", "B44q", "B53", "B55")


def _ships_root() -> Path:
    return Path(str(resources.files("prctl.data"))) / "ships"


def ship_names() -> tuple[str, ...]:
    """Names of the ships shipped with prctl."""
    root = _ships_root()
    return tuple(sorted(p.name for p in root.iterdir() if (p / "ship.toml").is_file())) if root.is_dir() else ()


@dataclass(kw_only=True, frozen=True)
class Ship:
    """A ship definition (``ship.toml``).

    Attributes
    ----------
    name : str
    kind : str
        ``"tables"`` (the paper's coefficient tables) or ``"hull"`` (computed from a hull).
    folder : Path
        The folder of the ``ship.toml`` (relative paths in it are relative to this folder).
    particulars : mapping
        ``L_pp_m``, ``B_m``, ``D_m`` (depth to the deck edge) and others, as given.
    geometry : mapping
        ``file`` (path), ``extend_sides_to_m`` (optional), ``n_side``, ``n_x`` (mesh resolution), mesh
        ``scale``/``offset_m`` for panel meshes.
    loading : mapping
        The loading condition in use: ``[loading]``, or ``[loadings.NAME]`` for a ship given as ``NAME@LOADING``
        (its name then carries the ``@LOADING``). ``mass_kg`` or ``displacement_m3``; ``KG_m`` or ``GM_t_m``;
        ``LCG_m`` (hull-frame x); ``r_x_m`` or ``I_x_kg_m2``; ``r_y_m`` or ``I_y_kg_m2``; ``draught_m`` (the
        equilibrium's first guess; it must agree with the draught the mass implies,
        :func:`prctl.hull.ship.draught_tolerance`); ``free_surface_m`` (the virtual rise of G of slack tanks);
        ``downflooding_angle_deg``.
    environment : mapping
        ``rho_kg_m3``, ``g_m_s2``.
    hydrodynamics : mapping
        ``source`` (text) and the values of :data:`HYDRO_COEFFICIENTS` [SI]; ``excitation`` =
        ``"froude-krylov"`` (computed, no diffraction). With ``source = "bem"`` the roll damping is Ikeda's
        (``roll_damping = "ikeda"``: an error outside its limits, with a negative component or below
        :data:`prctl.hull.ikeda.ZETA_FLOOR`, unless ``accept_ikeda_outside_limits`` gives the reason to use it) or
        measured (``roll_damping = "values"``: ``B44_viscous``, ``B44q`` >= 0 and ``roll_damping_source``).
    grid : mapping
        ``omega_min``, ``omega_max`` [rad/s], ``n_omega``; ``U_min_m_s``, ``U_max_m_s`` (the speeds the
        hydrodynamic values are declared valid for); ``reference_omega``, ``reference_U_m_s`` (the default
        condition, e.g. λ = L_pp at the service speed).
    provenance : mapping
        Source and licence of each group of numbers.
    hull_model : mapping
        The ``[hull_model]`` table: how the large-roll hull model evaluates its wetted-hull forces (``wetted``:
        ``"exact"`` or ``"tables"``, the tables' grid).
    actuators : mapping
        The ``[actuators]`` table (:data:`ACTUATORS_SCHEMA`): speed range and acceleration, heading dynamics and
        the U-tank's size; what is not given is scaled from the ship (:func:`prctl.plant.actuators.actuator_spec`).
    loading_name : str
        The named loading condition in use ("" for ``[loading]``).
    loadings : tuple of str
        The names of the ship's further loading conditions (``[loadings.NAME]``).
    """

    name: str
    kind: str
    folder: Path
    particulars: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    geometry: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    loading: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    environment: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    hydrodynamics: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    grid: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    provenance: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    description: str = ""
    tables: Path | None = None
    bem: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    calibration: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    actuators: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    hull_model: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    loading_name: str = ""
    loadings: tuple = ()

    @property
    def factors(self) -> dict[str, float]:
        """The ``[calibration]`` factors of a tables ship (:data:`prctl.model.factors.FACTOR_GROUPS`; empty if none)."""
        return dict(self.calibration.get("factors", {}))

    @property
    def bootstrap_file(self) -> Path | None:
        """The bootstrap replicates of the calibration (``[calibration] bootstrap``), if any."""
        b = self.calibration.get("bootstrap")
        return (self.folder / str(b)).resolve() if b else None

    @property
    def is_paper(self) -> bool:
        return self.kind == "tables"

    @property
    def geometry_file(self) -> Path:
        return (self.folder / str(self.geometry["file"])).resolve()

    @property
    def rho(self) -> float:
        return float(self.environment.get("rho_kg_m3", 1025.0))

    @property
    def g(self) -> float:
        return float(self.environment.get("g_m_s2", 9.81))

    def digest(self) -> str:
        """SHA-256 of the ship.toml, the geometry file and the loading condition in use (the key of computed
        coefficients; the default loading's as before named loadings existed)."""
        h = hashlib.sha256((self.folder / "ship.toml").read_bytes())
        if self.kind == "hull":
            h.update(self.geometry_file.read_bytes())
        if self.loading_name:
            h.update(b"@" + self.loading_name.encode())
        return h.hexdigest()


def _where(section: str) -> str:
    return f"ship.toml: [{section}]"


INT4 = Key(kind="integer", minimum=4)  # mesh and grid sizes
#: the schema of a hull ship's tables (``particulars`` and ``provenance`` are open: informational keys allowed)
HULL_SCHEMA: dict[str, dict[str, Key]] = {
    "particulars": {"L_pp_m": Key(kind="number", positive=True, required=True),
                    "B_m": Key(kind="number", positive=True, required=True),
                    "D_m": Key(kind="number", positive=True, required=True), "T_m": POSITIVE},
    "geometry": {"file": Key(kind="string", required=True), "extend_sides_to_m": POSITIVE,
                 "extend_sides_flare_deg": Key(kind="number", minimum=0.0), "n_side": INT4,
                 "n_x": INT4, "scale": POSITIVE, "offset_m": Key(kind="list")},
    "loading": {"mass_kg": POSITIVE, "displacement_m3": POSITIVE, "KG_m": NUMBER, "GM_t_m": POSITIVE,
                "free_surface_m": Key(kind="number", minimum=0.0), "downflooding_angle_deg": POSITIVE,
                "LCG_m": Key(kind="number", required=True), "draught_m": Key(kind="number", positive=True,
                                                                             required=True),
                "r_x_m": POSITIVE, "I_x_kg_m2": POSITIVE, "r_y_m": POSITIVE, "I_y_kg_m2": POSITIVE},
    "hydrodynamics": {"source": Key(kind="string", required=True),
                      "roll_damping": Key(kind="string", choices=("ikeda", "values")),
                      "roll_damping_source": Key(kind="string"), "B44_viscous": Key(kind="numbers"),
                      "roll_damping_U_m_s": Key(kind="numbers", minimum=0.0),
                      "B44_includes_radiation": Key(kind="boolean"), "C_mid": POSITIVE,
                      "accept_ikeda_outside_limits": Key(kind="string"),
                      "bilge_keel_length_m": NUMBER, "bilge_keel_breadth_m": NUMBER,
                      "excitation": Key(kind="string", choices=("froude-krylov",)),
                      **dict.fromkeys(HYDRO_COEFFICIENTS, NUMBER), "B44q": Key(kind="numbers")},
    "bem": {"omega_min": POSITIVE, "omega_max": POSITIVE, "n_side": INT4, "n_x": INT4, "n_omega": INT4,
            "table": Key(kind="string"), "headings_table": Key(kind="string"),
            "radiation_table": Key(kind="string"), "headings_deg": Key(kind="list")},
    "environment": {"rho_kg_m3": POSITIVE, "g_m_s2": POSITIVE},
    "hull_model": {"wetted": Key(kind="string", choices=("exact", "tables")), "tables_deta_m": POSITIVE,
                   "tables_dphi_deg": POSITIVE},
    "grid": {"omega_min": POSITIVE, "omega_max": POSITIVE, "n_omega": INT4,
             "U_min_m_s": Key(kind="number", minimum=0.0), "U_max_m_s": POSITIVE, "reference_omega": NUMBER,
             "reference_U_m_s": NUMBER, "coefficients_table": Key(kind="string")},
}
NON_NEG = Key(kind="number", minimum=0.0)
#: a ship's [actuators] (any kind of ship; every key optional, defaults in :func:`prctl.plant.actuators.actuator_spec`)
ACTUATORS_SCHEMA: dict[str, Key] = {
    # speed: surge as a first-order lag U' = (U_c - U)/T_U, -deceleration <= U' <= acceleration
    "speed_min_m_s": NON_NEG, "speed_max_m_s": POSITIVE, "order_min_m_s": NON_NEG, "order_max_m_s": POSITIVE,
    "acceleration_m_s2": POSITIVE, "deceleration_m_s2": POSITIVE, "speed_time_constant_s": POSITIVE,
    # heading: first-order Nomoto model, full rudder gives turn_rate_max
    "turn_rate_max_rad_s": POSITIVE, "yaw_time_constant_s": POSITIVE, "rudder_max_deg": POSITIVE,
    "rudder_rate_deg_s": POSITIVE, "heading_offset_max_deg": POSITIVE,
    # U-tank (its duct height is always chosen to tune it to the ship's roll natural frequency)
    "tank": Key(kind="string", choices=("scaled", "container-2007")), "tank_reason": Key(kind="string"),
    "tank_reservoir_spacing_m": POSITIVE, "tank_reservoir_width_m": POSITIVE, "tank_length_m": POSITIVE,
    "tank_fluid_height_m": POSITIVE, "tank_duct_depth_m": NUMBER, "tank_angle_max_deg": POSITIVE,
    "tank_damping_ratio": POSITIVE, "tank_pump_power_max_W": POSITIVE, "tank_rise_time_s": POSITIVE,
}
#: the top level of a ship.toml
TOP_SCHEMA = {"name": Key(kind="string", required=True), "kind": Key(kind="string", required=True,
                                                                      choices=("tables", "hull")),
              "description": Key(kind="string"), "tables": Key(kind="string"), "provenance": Key(kind="table"),
              "calibration": Key(kind="table"), "actuators": Key(kind="table"), "loadings": Key(kind="table"),
              **{k: Key(kind="table") for k in HULL_SCHEMA}}
#: a tables ship's [calibration] (written by ``prctl calibrate``; only ``factors`` and ``bootstrap`` are read)
CALIBRATION_SCHEMA = {"factors": Key(kind="table", required=True), "bootstrap": Key(kind="string"),
                      "objective": NUMBER, "settings": Key(kind="string"),
                      "in_sample_mean_abs_error_pct": NUMBER, "loo_mean_abs_error_pct": NUMBER,
                      "loo_false_positives": Key(kind="integer"), "loo_false_negatives": Key(kind="integer")}


def _validate_hull(name: str, doc: dict) -> None:
    for sec in ("particulars", "geometry", "loading", "hydrodynamics"):
        if sec not in doc:
            raise DataError(f"ship.toml of {name}: section [{sec}] is missing")
    for sec, schema in HULL_SCHEMA.items():
        check_table(doc.get(sec, {}), schema, _where(sec), open_table=sec == "particulars", error=DataError)
    ld, hy = doc["loading"], doc["hydrodynamics"]
    _check_loading_table(doc, ld, _where("loading"), "ship.toml [loading]")
    for lname, table in (doc.get("loadings") or {}).items():
        where = f"ship.toml [loadings.{lname}]"
        if not isinstance(table, dict):
            raise DataError(f"ship.toml [loadings]: {lname!r} must be a table [loadings.{lname}] with the keys of "
                            "[loading]")
        if not lname.replace("-", "").replace("_", "").isalnum():
            raise DataError(f"{where}: a loading condition's name is letters, digits, '-' and '_' only")
        check_table(table, HULL_SCHEMA["loading"], where, error=DataError)
        _check_loading_table(doc, table, where)
    if hy["source"] == "bem":
        if hy.get("roll_damping", "ikeda") == "values":  # measured (roll decay): they win over Ikeda, named
            for k in ("B44_viscous", "B44q", "roll_damping_source"):
                if k not in hy:
                    raise DataError(f"{_where('hydrodynamics')} {k} is missing (roll_damping = 'values' needs "
                                    "B44_viscous, B44q and roll_damping_source)")
    else:
        for k in HYDRO_COEFFICIENTS:
            if k not in hy:
                raise DataError(f"{_where('hydrodynamics')} {k} is missing")
        if isinstance(hy["B44q"], list):
            raise DataError(f"{_where('hydrodynamics')} B44q must be a number unless source = 'bem'")
    _check_damping_values(hy)
    grid = doc.get("grid", {})
    lo, hi = grid.get("omega_min", 0.2), grid.get("omega_max", 1.6)
    if hi <= lo:
        raise DataError(f"{_where('grid')} omega_max ({hi}) must exceed omega_min ({lo})")
    u0, u1 = grid.get("U_min_m_s", 0.0), grid.get("U_max_m_s", 12.0)
    if u1 <= u0:
        raise DataError(f"{_where('grid')} speeds need 0 <= U_min_m_s < U_max_m_s, got {u0}, {u1}")


def _check_damping_values(hy: dict) -> None:
    """Roll damping given as values (measured, or a hull ship's [hydrodynamics] values) must not be negative (the
    roll would gain energy), and an acceptance of Ikeda's method outside its limits must give its reason. Values by
    speed (``roll_damping_U_m_s``, strictly increasing) need ``B44_viscous`` and ``B44q`` as lists of its length;
    without it they are numbers."""
    keys = ("B44_viscous", "B44q") if hy.get("source") == "bem" else ("B44", "B44q")
    values = hy.get("source") == "bem" and hy.get("roll_damping", "ikeda") == "values"
    by_u = hy.get("roll_damping_U_m_s")
    if by_u is not None:
        increasing = isinstance(by_u, list) and all(b > a for a, b in zip(by_u[:-1], by_u[1:], strict=True))
        if not values or not increasing or len(by_u) < 2:
            raise DataError(f"{_where('hydrodynamics')} roll_damping_U_m_s needs source = 'bem', roll_damping = "
                            "'values' and at least two strictly increasing speeds")
    for k in keys:
        if k not in hy:
            continue
        v = hy[k]
        if isinstance(v, list) and (by_u is None or len(v) != len(by_u)):
            raise DataError(f"{_where('hydrodynamics')} {k} is a list: it needs roll_damping_U_m_s of the same length "
                            f"(got {len(v)} values, {'no speeds' if by_u is None else f'{len(by_u)} speeds'})")
        if by_u is not None and not isinstance(v, list):
            raise DataError(f"{_where('hydrodynamics')} {k} must be a list of {len(by_u)} values, one per "
                            "roll_damping_U_m_s")
    if "B44_includes_radiation" in hy and not values:
        raise DataError(f"{_where('hydrodynamics')} B44_includes_radiation applies to roll_damping = 'values' with "
                        "source = 'bem' only")
    if hy.get("source") != "bem" or values:
        for k in keys:
            if k in hy and min(hy[k] if isinstance(hy[k], list) else [hy[k]]) < 0:
                shown = f"{hy[k]:g}" if not isinstance(hy[k], list) else str(hy[k])
                raise DataError(f"{_where('hydrodynamics')} {k} = {shown} is negative: roll damping must be >= 0 "
                                "(the roll would gain energy)")
    if "accept_ikeda_outside_limits" in hy and not str(hy["accept_ikeda_outside_limits"]).strip():
        raise DataError(f"{_where('hydrodynamics')} accept_ikeda_outside_limits must state the reason for using "
                        "Ikeda's simplified method outside its limits (a non-empty text)")


def _check_loading_table(doc: dict, ld: dict, where: str, physics_where: str | None = None) -> None:
    for pair in (("mass_kg", "displacement_m3"), ("KG_m", "GM_t_m"), ("r_x_m", "I_x_kg_m2"),
                 ("r_y_m", "I_y_kg_m2")):
        exactly_one(ld, pair, where, error=DataError)
    _check_loading(doc, ld, physics_where or where)


def _check_loading(doc: dict, ld: dict | None = None, where: str = "ship.toml [loading]") -> None:
    """The physical impossibilities of a hull ship's loading condition ``ld`` (default its [loading]) that need
    no hull (keys, types, positivity and finiteness are the schema's): G inside the hull's depth (with the
    free-surface correction's virtual rise), the draught below the deck edge, plausible radii of gyration. The
    checks that need the hull's hydrostatics (LCG within the hull's length, the stated draught against the one the
    mass implies) are :meth:`prctl.hull.HullShip.loading` and ``equilibrium``."""
    ld = doc["loading"] if ld is None else ld
    pa = doc["particulars"]
    D, B, L = float(pa["D_m"]), float(pa["B_m"]), float(pa["L_pp_m"])
    if "KG_m" in ld and not 0.0 < ld["KG_m"] < D:
        side = "at or below the keel" if ld["KG_m"] <= 0 else "at or above the deck edge"
        raise DataError(f"{where} KG_m = {ld['KG_m']:g} m puts G {side}: KG_m must lie between 0 and "
                        f"[particulars] D_m = {D:g} m")
    if "KG_m" in ld and ld["KG_m"] + float(ld.get("free_surface_m", 0.0)) >= D:
        raise DataError(f"{where} KG_m + free_surface_m = {ld['KG_m'] + ld['free_surface_m']:g} m puts the virtual "
                        f"G at or above the deck edge D_m = {D:g} m")
    if ld["draught_m"] >= D:
        raise DataError(f"{where} draught_m = {ld['draught_m']:g} m is at or above the deck edge [particulars] "
                        f"D_m = {D:g} m: the hull would be submerged")
    rho = float(doc.get("environment", {}).get("rho_kg_m3", 1025.0))
    mass = float(ld["mass_kg"]) if "mass_kg" in ld else float(ld["displacement_m3"]) * rho
    # a radius of gyration about G beyond the breadth (roll; ships have about 0.35-0.45 B) or the length (pitch;
    # about 0.25 L_pp) would put the mass outside the hull: a typo or a wrong unit, not a loading condition
    for r, inertia, limit, lname, typical in (("r_x_m", "I_x_kg_m2", B, "B_m", "0.35-0.45 B"),
                                              ("r_y_m", "I_y_kg_m2", L, "L_pp_m", "0.25 L_pp")):
        if r in ld:
            value, what = float(ld[r]), f"{r} = {ld[r]:g} m"
        else:
            value = (float(ld[inertia]) / mass) ** 0.5
            what = f"{inertia} = {ld[inertia]:g} kg m2 (radius of gyration {value:.4g} m with this mass)"
        if value > limit:
            raise DataError(f"{where} {what} exceeds [particulars] {lname} = {limit:g} m: implausible for a ship "
                            f"(typically {typical}); check the value and its unit")


def _freeze(d) -> MappingProxyType:
    return MappingProxyType(dict(d or {}))


def load_ship(ship: str | Path | Ship | None = None) -> Ship:
    """The ship named ``ship`` (one of :func:`ship_names`), or the folder / ``ship.toml`` at that path.

    Raises
    ------
    DataError
        Unknown name, unreadable or invalid ``ship.toml`` (the field is named).
    """
    if isinstance(ship, Ship):
        return ship
    ship = DEFAULT_SHIP if ship is None else str(ship)
    loading_name = ""
    if "@" in ship and not Path(ship).exists():  # NAME@LOADING: a named loading condition of that ship
        ship, loading_name = ship.rsplit("@", 1)
        if not loading_name:
            raise DataError(f"ship {ship + '@'!r}: name the loading condition after '@' (NAME@LOADING)")
    p = Path(ship)
    if p.suffix == ".toml" and p.is_file():
        folder = p.parent
    elif p.is_dir() and (p / "ship.toml").is_file():
        folder = p
    elif (_ships_root() / ship / "ship.toml").is_file() and "/" not in ship:
        folder = _ships_root() / ship
    else:
        raise DataError(f"unknown ship {ship!r}: not one of {', '.join(ship_names())} "
                        "and not a folder with a ship.toml")
    try:
        doc = tomllib.loads((folder / "ship.toml").read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise DataError(f"cannot read {folder / 'ship.toml'}: {exc}") from None
    check_table(doc, TOP_SCHEMA, str(folder / "ship.toml"), error=DataError)
    name, kind = doc["name"], doc["kind"]
    tables = None
    calibration = {}
    if kind == "tables":
        tables = (folder / str(doc.get("tables", "../.."))).resolve()
        calibration = dict(doc.get("calibration") or {})
        if calibration:
            check_table(calibration, CALIBRATION_SCHEMA, f"{folder / 'ship.toml'} [calibration]", error=DataError)
            from prctl.model.factors import check_factors

            try:
                calibration["factors"] = check_factors(calibration.get("factors") or {},
                                                       where=f"{folder / 'ship.toml'} [calibration]")
            except PrctlError as exc:
                raise DataError(str(exc)) from None
            if not calibration["factors"]:
                raise DataError(f"{folder / 'ship.toml'}: [calibration] has no factors")
            b = calibration.get("bootstrap")
            if b is not None and not (folder / str(b)).is_file():
                raise DataError(f"{folder / 'ship.toml'}: [calibration] bootstrap file {b!r} not found")
    else:
        _validate_hull(name, doc)
    check_table(doc.get("actuators", {}), ACTUATORS_SCHEMA, _where("actuators"), error=DataError)
    loadings = dict(doc.get("loadings") or {})
    if kind == "tables" and (loadings or loading_name):
        raise DataError(f"{name}: loading conditions are a hull ship's ([loadings]); the paper's ship has its "
                        "tables' one")
    loading = doc.get("loading")
    if loading_name:
        if loading_name not in loadings:
            raise DataError(f"ship {name!r} has no loading condition {loading_name!r}; its named ones: "
                            f"{', '.join(loadings) or 'none'} (ship.toml [loadings.NAME]; the default is [loading])")
        loading, name = loadings[loading_name], f"{name}@{loading_name}"
    ship = Ship(name=name, kind=kind, folder=folder.resolve(), particulars=_freeze(doc.get("particulars")),
                geometry=_freeze(doc.get("geometry")), loading=_freeze(loading), loading_name=loading_name,
                loadings=tuple(loadings),
                environment=_freeze(doc.get("environment")), hydrodynamics=_freeze(doc.get("hydrodynamics")),
                grid=_freeze(doc.get("grid")), provenance=_freeze(doc.get("provenance")), bem=_freeze(doc.get("bem")),
                description=str(doc.get("description", "")), tables=tables,
                calibration=_freeze(calibration), actuators=_freeze(doc.get("actuators")),
                hull_model=_freeze(doc.get("hull_model")))
    return ship
