"""The paper's tables, loaded from the text files in ``data/`` into frozen dataclasses.

Every number of the model comes from these files; nothing is typed into the code. The files carry their
units and provenance (table number) in ``#`` comment lines; ``data/README.md`` records how each entry was
reconciled with Tables 2-5 and eqs. (31)-(35) of Holden et al. (2007).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from types import MappingProxyType

import numpy as np

from prctl.errors import DataError, PrctlError, UnknownExperimentError

__all__ = [
    "Experiment",
    "FrequencyTable",
    "ShipData",
    "load_ship_data",
]

_FILES = {
    "particulars": "table01_main_particulars.csv",
    "conditions": "table06_conditions.csv",
    "initial": "table07_initial_conditions.csv",
    "experimental": "table08_experimental.csv",
    "rigid": "table09_rigid_body.csv",
    "added_mass": "table10_added_mass.csv",
    "damping": "table11_damping.csv",
    "restoring": "table12_restoring_motion.csv",
    "heave_wave": "table13_heave_wave.csv",
    "roll_wave": "table14_roll_wave.csv",
    "pitch_wave": "table15_pitch_wave.csv",
    "excitation": "table16_excitation.csv",
}


@dataclass(kw_only=True, frozen=True)
class Experiment:
    """One tank experiment of Tables 6-8 (full scale, head seas).

    Attributes
    ----------
    exp : int
        Experiment number (1172-1193).
    U : float
        Ship speed [m/s].
    omega : float
        Wave frequency [rad/s].
    A_w : float
        Wave amplitude [m].
    omega_e_table : float
        Encounter frequency as printed in Table 6 [rad/s].
    z0, phi0 : float
        Initial heave [m] and roll [rad] of Table 7; all other initial states are zero.
    tuning_table : float
        omega_e/omega_0 as printed in Table 8 [-].
    max_roll_exp_deg : float
        Largest measured roll angle in the tank [deg] (Table 8).
    """

    exp: int
    U: float
    omega: float
    A_w: float
    omega_e_table: float
    z0: float
    phi0: float
    tuning_table: float
    max_roll_exp_deg: float


@dataclass(kw_only=True, frozen=True)
class FrequencyTable:
    """A coefficient table with one row per frequency (Tables 10, 11, 13-16).

    Attributes
    ----------
    table : int
        Table number in the paper.
    key : str
        Name of the row key, ``"omega"`` (wave frequency) or ``"omega_e"`` (encounter frequency).
    grid : numpy.ndarray
        Row keys [rad/s], shape (n,).
    columns : tuple of str
        Coefficient names.
    values : numpy.ndarray
        Shape (n, len(columns)), SI units as given in the file header.
    """

    table: int
    key: str
    grid: np.ndarray
    columns: tuple[str, ...]
    values: np.ndarray

    def column(self, name: str) -> np.ndarray:
        try:
            return self.values[:, self.columns.index(name)]
        except ValueError:
            raise DataError(f"table {self.table} has no column {name!r}") from None


@dataclass(kw_only=True, frozen=True)
class ShipData:
    """All tabulated data of the container ship (Tables 1, 6-16)."""

    particulars: Mapping[str, float]
    rigid: Mapping[str, float]
    restoring: Mapping[str, float]
    added_mass: FrequencyTable
    damping: FrequencyTable
    heave_wave: FrequencyTable
    roll_wave: FrequencyTable
    pitch_wave: FrequencyTable
    excitation: FrequencyTable
    experiments: tuple[Experiment, ...]
    source: str

    def experiment(self, exp: int | str) -> Experiment:
        """Return experiment ``exp`` of Table 6, or raise :class:`UnknownExperimentError`."""
        try:
            key = int(exp)
        except (TypeError, ValueError):
            raise UnknownExperimentError(f"experiment id must be an integer, got {exp!r}") from None
        for e in self.experiments:
            if e.exp == key:
                return e
        ids = ", ".join(str(e.exp) for e in self.experiments)
        raise UnknownExperimentError(f"unknown experiment {key}; known ids: {ids}")

    def replace_restoring(self, **values: float) -> ShipData:
        """Copy with some Table 12 coefficients replaced (for studies and tests)."""
        unknown = set(values) - set(self.restoring)
        if unknown:
            raise DataError(f"unknown restoring coefficients: {sorted(unknown)}")
        new = dict(self.restoring)
        new.update({k: float(v) for k, v in values.items()})
        return _replace(self, restoring=MappingProxyType(new))


def _replace(obj, **changes):
    import dataclasses

    return dataclasses.replace(obj, **changes)


def read_toml(path: str | Path, what: str) -> dict:
    """A TOML file as a dict, or :class:`PrctlError` naming the ``what`` (e.g. "study file")."""
    import tomllib

    try:
        return tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise PrctlError(f"{what} {path} not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise PrctlError(f"malformed {what} {path}: {exc}") from None


def _read_rows(text: str, name: str) -> tuple[list[str], list[list[str]]]:
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise DataError(f"{name}: no header line")
    reader = csv.reader(io.StringIO("\n".join(lines)))
    rows = list(reader)
    header = [h.strip() for h in rows[0]]
    body = []
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise DataError(f"{name}: data row {i} has {len(row)} fields, header has {len(header)}")
        body.append([c.strip() for c in row])
    if not body:
        raise DataError(f"{name}: no data rows")
    return header, body


def _float(s: str, name: str, what: str) -> float:
    try:
        v = float(s)
    except ValueError:
        raise DataError(f"{name}: {what}: {s!r} is not a number") from None
    if not math.isfinite(v):
        raise DataError(f"{name}: {what}: {s!r} is not finite")
    return v


def _symbol_table(text: str, name: str) -> dict[str, float]:
    header, body = _read_rows(text, name)
    if header[:2] != ["symbol", "value"]:
        raise DataError(f"{name}: expected columns 'symbol,value,...', got {header}")
    out: dict[str, float] = {}
    for row in body:
        if row[0] in out:
            raise DataError(f"{name}: symbol {row[0]!r} given twice")
        out[row[0]] = _float(row[1], name, row[0])
    return out


def _frequency_table(text: str, name: str, table: int) -> FrequencyTable:
    header, body = _read_rows(text, name)
    key = header[0]
    if key not in ("omega", "omega_e"):
        raise DataError(f"{name}: first column must be omega or omega_e, got {key!r}")
    vals = np.array(
        [[_float(c, name, f"row {i + 2} column {header[j]}") for j, c in enumerate(r)] for i, r in enumerate(body)]
    )
    grid = vals[:, 0].copy()
    if np.any(np.diff(grid) <= 0):
        raise DataError(f"{name}: {key} must be strictly increasing")
    values = vals[:, 1:].copy()
    grid.setflags(write=False)
    values.setflags(write=False)
    return FrequencyTable(table=table, key=key, grid=grid, columns=tuple(header[1:]), values=values)


def _keyed(text: str, name: str) -> dict[int, dict[str, float]]:
    header, body = _read_rows(text, name)
    if header[0] != "exp":
        raise DataError(f"{name}: first column must be 'exp'")
    out: dict[int, dict[str, float]] = {}
    for row in body:
        try:
            exp = int(row[0])
        except ValueError:
            raise DataError(f"{name}: experiment id {row[0]!r} is not an integer") from None
        if exp in out:
            raise DataError(f"{name}: experiment {exp} listed twice")
        out[exp] = {h: _float(c, name, f"{exp}/{h}") for h, c in zip(header[1:], row[1:], strict=True)}
    return out


def _read_text(directory: Path | None, fname: str) -> str:
    try:
        if directory is None:
            return resources.files("prctl.data").joinpath(fname).read_text(encoding="utf-8")
        return (Path(directory) / fname).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DataError(f"data file {fname} not found in {directory or 'prctl.data'}") from None


def _build(directory: Path | None) -> ShipData:
    t = {k: _read_text(directory, f) for k, f in _FILES.items()}
    cond = _keyed(t["conditions"], _FILES["conditions"])
    init = _keyed(t["initial"], _FILES["initial"])
    expt = _keyed(t["experimental"], _FILES["experimental"])
    if not (set(cond) == set(init) == set(expt)):
        raise DataError("Tables 6, 7 and 8 do not list the same experiments")
    exps = []
    for k in sorted(cond):
        c, i, e = cond[k], init[k], expt[k]
        if abs(c["A_w"] - e["A_w"]) > 1e-12 or abs(c["omega"] - e["omega"]) > 1e-12:
            raise DataError(f"experiment {k}: Tables 6 and 8 disagree on A_w or omega")
        exps.append(
            Experiment(
                exp=k,
                U=c["U"],
                omega=c["omega"],
                A_w=c["A_w"],
                omega_e_table=c["omega_e"],
                z0=i["z0"],
                phi0=i["phi0"],
                tuning_table=e["tuning"],
                max_roll_exp_deg=e["max_roll_exp_deg"],
            )
        )
    return ShipData(
        particulars=MappingProxyType(_symbol_table(t["particulars"], _FILES["particulars"])),
        rigid=MappingProxyType(_symbol_table(t["rigid"], _FILES["rigid"])),
        restoring=MappingProxyType(_symbol_table(t["restoring"], _FILES["restoring"])),
        added_mass=_frequency_table(t["added_mass"], _FILES["added_mass"], 10),
        damping=_frequency_table(t["damping"], _FILES["damping"], 11),
        heave_wave=_frequency_table(t["heave_wave"], _FILES["heave_wave"], 13),
        roll_wave=_frequency_table(t["roll_wave"], _FILES["roll_wave"], 14),
        pitch_wave=_frequency_table(t["pitch_wave"], _FILES["pitch_wave"], 15),
        excitation=_frequency_table(t["excitation"], _FILES["excitation"], 16),
        experiments=tuple(exps),
        source=str(directory or "prctl.data"),
    )


def load_ship_data(directory: str | Path | None = None) -> ShipData:
    """Load the container-ship tables.

    Parameters
    ----------
    directory : path, optional
        A folder with the same files as ``data/``; by default the copy shipped with prctl.

    Raises
    ------
    DataError
        If a file is missing, malformed, or the tables disagree.
    """
    return _build(None if directory is None else Path(directory).resolve())
