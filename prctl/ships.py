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
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from types import MappingProxyType

from .errors import DataError, PrctlError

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


@dataclass(frozen=True)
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
        ``mass_kg`` or ``displacement_m3``; ``KG_m`` or ``GM_t_m``; ``LCG_m`` (hull-frame x); ``r_x_m`` or
        ``I_x_kg_m2``; ``r_y_m`` or ``I_y_kg_m2``; ``draught_m`` (nominal, the equilibrium's first guess).
    environment : mapping
        ``rho_kg_m3``, ``g_m_s2``.
    hydrodynamics : mapping
        ``source`` (text) and the values of :data:`HYDRO_COEFFICIENTS` [SI]; ``excitation`` =
        ``"froude-krylov"`` (computed, no diffraction).
    grid : mapping
        ``omega_min``, ``omega_max`` [rad/s], ``n_omega``; ``U_min_m_s``, ``U_max_m_s`` (the speeds the
        hydrodynamic values are declared valid for); ``reference_omega``, ``reference_U_m_s`` (the default
        condition, e.g. λ = L_pp at the service speed).
    provenance : mapping
        Source and licence of each group of numbers.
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

    @property
    def factors(self) -> dict[str, float]:
        """The ``[calibration]`` factors of a tables ship (:data:`prctl.factors.FACTOR_GROUPS`; empty if none)."""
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
        """SHA-256 of the ship.toml and the geometry file (the key of computed coefficients)."""
        h = hashlib.sha256((self.folder / "ship.toml").read_bytes())
        if self.kind == "hull":
            h.update(self.geometry_file.read_bytes())
        return h.hexdigest()


def _num(section: str, d: dict, key: str, *, required: bool = True, positive: bool = False,
         default: float | None = None) -> float | None:
    if key not in d:
        if required:
            raise DataError(f"ship.toml: [{section}] {key} is missing")
        return default
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise DataError(f"ship.toml: [{section}] {key} must be a finite number, got {v!r}")
    if positive and v <= 0:
        raise DataError(f"ship.toml: [{section}] {key} must be positive, got {v!r}")
    return float(v)


def _validate_hull(name: str, doc: dict) -> None:
    for sec in ("particulars", "geometry", "loading", "hydrodynamics"):
        if not isinstance(doc.get(sec), dict):
            raise DataError(f"ship.toml of {name}: section [{sec}] is missing")
    p, geo, ld, hy = doc["particulars"], doc["geometry"], doc["loading"], doc["hydrodynamics"]
    for k in ("L_pp_m", "B_m", "D_m"):
        _num("particulars", p, k, positive=True)
    if not isinstance(geo.get("file"), str) or not geo["file"].strip():
        raise DataError("ship.toml: [geometry] file (the hull geometry file) is missing")
    _num("geometry", geo, "extend_sides_to_m", required=False, positive=True)
    if ("mass_kg" in ld) == ("displacement_m3" in ld):
        raise DataError("ship.toml: [loading] needs exactly one of mass_kg or displacement_m3")
    _num("loading", ld, "mass_kg" if "mass_kg" in ld else "displacement_m3", positive=True)
    if ("KG_m" in ld) == ("GM_t_m" in ld):
        raise DataError("ship.toml: [loading] needs exactly one of KG_m or GM_t_m")
    if "GM_t_m" in ld and _num("loading", ld, "GM_t_m") <= 0:
        raise DataError(f"ship.toml: [loading] GM_t_m must be positive (an upright ship), got {ld['GM_t_m']!r}")
    _num("loading", ld, "KG_m", required=False)
    _num("loading", ld, "LCG_m")
    _num("loading", ld, "draught_m", positive=True)
    for r, i in (("r_x_m", "I_x_kg_m2"), ("r_y_m", "I_y_kg_m2")):
        if (r in ld) == (i in ld):
            raise DataError(f"ship.toml: [loading] needs exactly one of {r} or {i}")
        _num("loading", ld, r if r in ld else i, positive=True)
    if not isinstance(hy.get("source"), str) or not hy["source"].strip():
        raise DataError("ship.toml: [hydrodynamics] source (where the added mass and damping come from) is missing")
    if hy["source"] == "bem":
        rd = hy.get("roll_damping", "ikeda")
        if rd not in ("ikeda", "values"):
            raise DataError(f"ship.toml: [hydrodynamics] roll_damping must be 'ikeda' or 'values', got {rd!r}")
        if rd == "values":  # measured (roll decay): they win over Ikeda and are named as the source
            for k in ("B44_viscous", "B44q"):
                _num("hydrodynamics", hy, k)
            if not isinstance(hy.get("roll_damping_source"), str):
                raise DataError("ship.toml: [hydrodynamics] roll_damping_source (where B44_viscous, B44q come "
                                "from) is missing")
        for k in ("bilge_keel_length_m", "bilge_keel_breadth_m"):
            _num("hydrodynamics", hy, k, required=False)
        bem = doc.get("bem", {})
        if not isinstance(bem, dict):
            raise DataError("ship.toml: [bem] must be a table")
        for k in ("omega_min", "omega_max"):
            _num("bem", bem, k, required=False, positive=True)
        for k in ("n_side", "n_x", "n_omega"):
            v = bem.get(k, 8)
            if isinstance(v, bool) or not isinstance(v, int) or v < 4:
                raise DataError(f"ship.toml: [bem] {k} must be an integer >= 4, got {v!r}")
    else:
        for k in HYDRO_COEFFICIENTS:
            _num("hydrodynamics", hy, k)
        if hy.get("excitation", "froude-krylov") != "froude-krylov":
            raise DataError("ship.toml: [hydrodynamics] excitation must be 'froude-krylov' (computed from the hull)")
    env = doc.get("environment", {})
    for k in ("rho_kg_m3", "g_m_s2"):
        _num("environment", env, k, required=False, positive=True)
    grid = doc.get("grid", {})
    lo = _num("grid", grid, "omega_min", required=False, positive=True, default=0.2)
    hi = _num("grid", grid, "omega_max", required=False, positive=True, default=1.6)
    if hi <= lo:
        raise DataError(f"ship.toml: [grid] omega_max ({hi}) must exceed omega_min ({lo})")
    n = grid.get("n_omega", 40)
    if isinstance(n, bool) or not isinstance(n, int) or n < 4:
        raise DataError(f"ship.toml: [grid] n_omega must be an integer >= 4, got {n!r}")
    u0 = _num("grid", grid, "U_min_m_s", required=False, default=0.0)
    u1 = _num("grid", grid, "U_max_m_s", required=False, positive=True, default=12.0)
    if u0 < 0 or u1 <= u0:
        raise DataError(f"ship.toml: [grid] speeds need 0 <= U_min_m_s < U_max_m_s, got {u0}, {u1}")
    for k in ("reference_omega", "reference_U_m_s"):
        _num("grid", grid, k, required=False)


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
    name = doc.get("name")
    if not isinstance(name, str) or not name.strip():
        raise DataError(f"{folder / 'ship.toml'}: 'name' is missing")
    kind = doc.get("kind")
    if kind not in ("tables", "hull"):
        raise DataError(f"{folder / 'ship.toml'}: kind must be 'tables' or 'hull', got {kind!r}")
    tables = None
    calibration = {}
    if kind == "tables":
        tables = (folder / str(doc.get("tables", "../.."))).resolve()
        calibration = dict(doc.get("calibration") or {})
        if calibration:
            from .factors import check_factors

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
    return Ship(name=name, kind=kind, folder=folder.resolve(), particulars=_freeze(doc.get("particulars")),
                geometry=_freeze(doc.get("geometry")), loading=_freeze(doc.get("loading")),
                environment=_freeze(doc.get("environment")), hydrodynamics=_freeze(doc.get("hydrodynamics")),
                grid=_freeze(doc.get("grid")), provenance=_freeze(doc.get("provenance")), bem=_freeze(doc.get("bem")),
                description=str(doc.get("description", "")), tables=tables,
                calibration=_freeze(calibration))
