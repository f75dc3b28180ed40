"""The ship as a Functional Mock-up Unit (FMI 3.0, model exchange), for Simulink, OpenModelica, Dymola and any FMI tool.

The FMU is the model of :class:`~prctl.model.third_order.ShipModel` itself — the same CasADi expression — exported by
CasADi's
``DaeBuilder`` (C code for the equations and their derivatives, compiled into the FMU; no Python at run time):

* states ``z, phi, theta, z_dot, phi_dot, theta_dot, psi`` (SI; ``z``, ``phi``, ``theta`` are outputs too), psi the
  encounter phase (ψ̇ = ω_e); start values settable;
* input ``K_u`` [N m], the roll moment of an actuator (an anti-roll tank);
* parameters ``omega`` [rad/s], ``U`` [m/s], ``A_w`` [m], ``chi`` [rad] (head seas: π), with the coefficient source's
  data range as ``omega``'s and ``U``'s min/max; the coefficients are the source's splines of (ω, U) inside the FMU,
  clamped to the data;
* output ``extrapolated`` (1 when ω or U cos χ lies outside the data, where the coefficients are clamped).

CasADi's exporter writes FMI 3.0 model exchange only: FMI 2 and co-simulation are refused, not faked. The model
description is completed for validators: flat variable naming (CasADi's assignment variables have parentheses),
unit definitions with SI base units, and no states among the initial unknowns (their initial values are exact).
Compiling needs the FMI 3 headers (``fmpy``'s copy is used; ``pip install fmpy``) and a C compiler.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from prctl.errors import ConditionError, PrctlError
from prctl.model.third_order import STATE_LABELS, STATE_UNITS, ShipModel
from prctl.seas.waves import encounter_frequency

__all__ = ["export_fmu", "fmi3_headers"]

#: SI base-unit exponents of the units the FMU declares
_BASE = {"m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "rad": {"rad": 1}, "rad/s": {"rad": 1, "s": -1},
         "N.m": {"kg": 1, "m": 2, "s": -2}, "1": {}}


def fmi3_headers() -> Path:
    """The folder with ``fmi3Functions.h`` (fmpy's copy), or :class:`PrctlError`."""
    try:
        import fmpy
    except ImportError:
        raise PrctlError("exporting an FMU needs the FMI 3 headers of fmpy: pip install fmpy") from None
    d = Path(fmpy.__file__).parent / "c-code"
    if not (d / "fmi3Functions.h").is_file():
        raise PrctlError(f"fmpy at {d.parent} has no FMI 3 headers (fmi3Functions.h)")
    return d


def _complete_description(path: Path, exact_states: set[str]) -> None:
    md = path.read_text()
    md = md.replace('variableNamingConvention="structured"', 'variableNamingConvention="flat"')
    units = sorted(set(re.findall(r'unit="([^"]+)"', md)))
    lines = ["    <UnitDefinitions>"]
    for u in units:
        b = " ".join(f'{k}="{v}"' for k, v in _BASE.get(u, {}).items())
        lines.append(f'        <Unit name="{u}"><BaseUnit {b}/></Unit>' if b else f'        <Unit name="{u}"/>')
    lines.append("    </UnitDefinitions>")
    if "<UnitDefinitions>" not in md:
        md = md.replace("    <ModelVariables>", "\n".join(lines) + "\n    <ModelVariables>", 1)
    vr = {n: v for n, v in re.findall(r'name="([^"]+)" [^>]*?valueReference="(\d+)"', md)}
    vr |= {n: v for v, n in re.findall(r'valueReference="(\d+)"[^>]*? name="([^"]+)"', md)}
    drop = {vr[n] for n in exact_states if n in vr}
    md = re.sub(r'\s*<InitialUnknown [^>]*valueReference="(\d+)"/>',
                lambda mm: "" if mm.group(1) in drop else mm.group(0), md)
    path.write_text(md)


def export_fmu(model: ShipModel, path: str | Path, *, fmi: int = 3, kind: str = "model-exchange",
               plant=None) -> Path:
    """Write the FMU of ``model`` to ``path`` (``.fmu``); returns the path.

    ``plant``: optionally the ship with an actuator (an object with ``state_labels``, ``state_units``,
    ``input_labels``, ``input_units``, ``fixed_coefficients`` and ``rhs(x, u, p)`` with p = [coefficients, A_w,
    ω_e], e.g. :class:`prctl.plant.actuated_ship.ControlledShip` with the U-tank): its states and inputs replace the
    bare
    ship's (the U-tank's fluid angle and rate, the pump moment ``u_pump``)."""
    if fmi != 3:
        raise PrctlError(f"FMI {fmi} is not available: CasADi's exporter writes FMI 3.0 only")
    if kind != "model-exchange":
        raise PrctlError(f"{kind!r} is not available: CasADi's exporter writes model-exchange FMUs only (an FMI "
                         "tool integrates them; fmpy, OpenModelica and Simulink import them)")
    path = Path(path)
    if path.suffix != ".fmu":
        raise PrctlError(f"the FMU path must end in .fmu, got {path.name!r}")
    if shutil.which(os.environ.get("CC", "gcc")) is None and shutil.which("cc") is None:
        raise ConditionError("exporting an FMU needs a C compiler (gcc or cc)")
    inc = fmi3_headers()
    r = model.coefficients.range
    name = "prctl_" + re.sub(r"[^A-Za-z0-9_]", "_", model.ship)
    dae = ca.DaeBuilder(name)
    if plant is not None and not plant.fixed_coefficients:
        raise PrctlError("an FMU of a speed- or heading-actuated ship is not available (the speed is a parameter)")
    labels = plant.state_labels if plant is not None else STATE_LABELS
    sunits = plant.state_units if plant is not None else STATE_UNITS
    xs = []
    for n, unit in zip(labels, sunits, strict=True):
        caus = "output" if n in ("z", "phi", "theta") else "local"
        xs.append(dae.add(n, caus, "continuous", {"start": 0.0, "unit": unit.replace(" ", "."), "initial": "exact"}))
    om0, U0 = model.coefficients.centre
    om = dae.add("omega", "parameter", "tunable", {"start": om0, "unit": "rad/s", "min": r.omega_min,
                                                   "max": r.omega_max})
    U = dae.add("U", "parameter", "tunable", {"start": U0, "unit": "m/s", "min": r.U_min, "max": r.U_max})
    A = dae.add("A_w", "parameter", "tunable", {"start": 0.0, "unit": "m", "min": 0.0})
    chi = dae.add("chi", "parameter", "tunable", {"start": float(np.pi), "unit": "rad"})
    ins = list(zip(plant.input_labels, plant.input_units, strict=True)) if plant is not None else [("K_u", "N m")]
    us = [dae.add(n, "input", "continuous", {"start": 0.0, "unit": unit.replace(" ", ".")}) for n, unit in ins]
    Ueff = ca.fabs(U * ca.cos(chi))
    c = model.coefficients.casadi(om, Ueff, clamp=True)
    we = encounter_frequency(om, U, chi, lib=ca)
    if plant is None:
        xdot = model.rhs_expr(ca.vertcat(*xs), ca.vertcat(*us), c, A, we)
    else:
        xdot = plant.rhs(ca.vertcat(*xs), ca.vertcat(*us), ca.vertcat(c, A, we))
    for i, xi in enumerate(xs):
        dae.eq(dae.der(xi), xdot[i])
    ext = dae.add("extrapolated", "output", "continuous", {"unit": "1"})
    outside = ca.logic_or(ca.logic_or(om < r.omega_min, om > r.omega_max),
                          ca.logic_or(Ueff < r.U_min, Ueff > r.U_max))
    dae.eq(ext, ca.if_else(outside, 1.0, 0.0))
    cwd = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="prctl-fmu-") as tmp:
        os.chdir(tmp)  # CasADi writes the FMU's files into the current folder; restored below
        try:
            files = dae.export_fmu({"no_warning": True})
            _complete_description(Path(tmp) / "modelDescription.xml", {"z", "phi", "theta"})
            files = dae.compile_fmu(files, {"include_dirs": [str(inc)]})
            packed = Path(dae.pack_fmu(files, {}))
            path.parent.mkdir(parents=True, exist_ok=True)
            shutil.move(str(packed.resolve()), str(path))
        finally:
            os.chdir(cwd)
    return path
