"""What each key of a ``ship.toml`` means: the descriptions of the reference page (``docs/reference/ship-toml.md``).

Data only. The keys, their types, whether they are required and their allowed values are the schema's
(:data:`prctl.model.ships.TOP_SCHEMA`, :data:`prctl.model.ships.HULL_SCHEMA`,
:data:`prctl.model.ships.CALIBRATION_SCHEMA`), which
is what validates a file; this module adds only the prose, table by table, and is read by nothing but the
documentation (``docs/gen_reference.py``). ``tests/test_docs.py`` checks that every key of the schema has a
description here and that nothing here describes a key the schema does not have.
"""

from __future__ import annotations

__all__ = ["SECTIONS", "KEYS", "OPEN_TABLES"]

#: tables whose keys are informational and not checked (any key allowed)
OPEN_TABLES = ("particulars", "provenance")

#: what each table is for ("" is the top level)
SECTIONS: dict[str, str] = {
    "": "Every ship.toml names the ship and its kind. kind = \"tables\" is the paper's container ship (its "
        "coefficients are the paper's Tables 9-16 in CSV); kind = \"hull\" is a ship computed from its hull, "
        "which needs [particulars], [geometry], [loading] and [hydrodynamics]. Relative paths are relative to the "
        "folder of the ship.toml.",
    "particulars": "Main dimensions [m]. An open table: further keys (e.g. a block coefficient you want to "
                   "keep with the ship) are allowed and only shown, not used.",
    "geometry": "The hull file and how it is meshed for the hydrostatics (the pressure integration over the "
                "clipped hull). Offsets (.mgf or .csv) become a closed, mirror-symmetric triangulated surface, "
                "linear between stations; any other suffix is read as a closed panel mesh by meshio (STL, OBJ, "
                "PLY, GMSH, VTK, ...).",
    "loading": "The loading condition. Give exactly one of mass_kg or displacement_m3, of KG_m or GM_t_m, of "
               "r_x_m or I_x_kg_m2 and of r_y_m or I_y_kg_m2. Checked before any work: G between the keel and "
               "the deck edge, the draught below the deck edge, radii of gyration within the breadth (roll) and "
               "the length (pitch), LCG within the hull, and draught_m within max(0.05 m, 1 %) of the draught the "
               "mass implies.",
    "loadings": "Further loading conditions of the same hull, one table each: [loadings.NAME] with the keys of "
                "[loading] (all of them again, each checked as [loading] is). Select one with --ship "
                "SHIP@NAME on any command (its results then carry the name SHIP@NAME); prctl ship loadings "
                "judges every condition against the IS Code.",
    "hydrodynamics": "Where added mass, damping and wave excitation come from: source = \"bem\" (computed by "
                     "the boundary-element method from the hull, see [bem]) or any other text naming the source "
                     "of the values A33 ... B55 given here (then all eleven are required). Roll damping: Ikeda's "
                     "simplified method (default) or measured values (roll_damping = \"values\", e.g. from prctl "
                     "roll-decay).",
    "bem": "Settings of the boundary-element solution (capytaine) used when [hydrodynamics] source = \"bem\": "
           "the radiation and diffraction frequency grid and the BEM mesh of offsets hulls. A panel radius above "
           "lambda/8 at omega_max (capytaine's rule) is an error: refine n_side/n_x or lower omega_max. The "
           "solution is cached per hull, loading and settings; a committed table can be named.",
    "environment": "Sea water density and gravity.",
    "hull_model": "How the large-roll hull model (--model hull) evaluates the forces of the instantaneous wetted "
                  "hull: by the exact clipping of every section polygon (the default and the reference) or from "
                  "sectional tables (about 3x faster; stated in every result's notes).",
    "grid": "The wave-frequency grid of the hull's coefficients (restoring and hull-wave terms, Tables 12-16 for "
            "this hull), the speed range the hydrodynamic values are declared valid for, and the default "
            "condition.",
    "calibration": "Only for kind = \"tables\": correction factors of the paper's coefficients, written by prctl "
                   "calibrate into the calibrated ship's ship.toml. Only factors and bootstrap are read; the "
                   "other keys record the fit.",
    "actuators": "The ship's actuators (any kind of ship; every key optional): speed range and acceleration, "
                 "heading (rudder) dynamics and the U-tank. What is not given is scaled from the paper ship by "
                 "prctl.plant.actuators.actuator_spec (Froude scaling with L_pp, the tank with the beam) and stated in "
                 "every result; the tank's duct is always sized to tune it to the ship's roll natural frequency.",
    "provenance": "An open table of text: the source and licence of each group of numbers (e.g. geometry, "
                  "loading, hydrodynamics). Shown with the ship, never used in a computation.",
}

_HYDRO_UNITS = {"A33": "kg", "A35": "kg m", "A44": "kg m2", "A53": "kg m", "A55": "kg m2", "B33": "N s/m",
                "B35": "N s", "B44": "N m s", "B44q": "N m s2", "B53": "N s", "B55": "N m s"}

#: the meaning of each key, table by table
KEYS: dict[str, dict[str, str]] = {
    "": {
        "name": "The ship's name, used in every summary, title and file of its results.",
        "kind": "\"tables\" (the paper's coefficient tables) or \"hull\" (computed from a hull).",
        "description": "One line about the ship, shown with its results.",
        "tables": "kind = \"tables\": the folder with the paper's CSV tables, relative to the ship.toml (default "
                  "\"../..\", the packaged data).",
        "provenance": "Source and licence of the numbers (open table).",
        "calibration": "Correction factors (kind = \"tables\" only).",
        "particulars": "Main dimensions (kind = \"hull\": required).",
        "geometry": "The hull file and its mesh (kind = \"hull\": required).",
        "loading": "The loading condition (kind = \"hull\": required).",
        "loadings": "Further named loading conditions, [loadings.NAME] (kind = \"hull\").",
        "hydrodynamics": "Added mass, damping, excitation and roll damping (kind = \"hull\": required).",
        "bem": "Boundary-element settings.",
        "actuators": "Speed, heading and U-tank actuators.",
        "environment": "Water density and gravity.",
        "grid": "Frequency and speed grid of the hull's coefficients.",
        "hull_model": "How the large-roll hull model evaluates its wetted-hull forces (kind = \"hull\").",
    },
    "particulars": {
        "L_pp_m": "Length between perpendiculars [m]; the default wave of GM in waves and of the reference "
                  "condition has lambda = L_pp.",
        "B_m": "Moulded breadth [m].",
        "D_m": "Depth to the deck edge above the keel [m]. The hull file must reach it (or [geometry] "
               "extend_sides_to_m continues the sides); KG_m and draught_m must lie below it.",
        "T_m": "Design draught [m], informational (the draught used is [loading] draught_m, checked against the "
               "mass).",
    },
    "geometry": {
        "file": "The hull file, relative to the ship.toml: ShipX .mgf offsets, an offsets .csv with the columns "
                "x_m, z_m, y_m (x forward, z up from the keel, y the half-breadth; the points of a station share "
                "x_m and run from the keel up; # comment lines allowed), or a closed panel mesh.",
        "extend_sides_to_m": "Offsets that stop below the deck: continue the sides vertically to this height above "
                             "the keel [m] (stated in every result).",
        "extend_sides_flare_deg": "With extend_sides_to_m: continue the sides flared outward at this angle from the "
                                  "vertical [deg, 0-60] instead of vertically, up to B/2 (an assumption about the "
                                  "upper hull the offsets do not give; stated in every result; default 0).",
        "n_side": "Offsets: points per side of each section in the hydrostatic mesh (default 24).",
        "n_x": "Offsets: about this many sections along the hull in the hydrostatic mesh (default four times the "
               "stations; the given stations are kept).",
        "scale": "Mesh files: the vertices are multiplied by this (e.g. 0.001 for a mesh in mm; default 1).",
        "offset_m": "Mesh files: [x, y, z] added to the scaled vertices to reach the hull frame (x forward, "
                    "z up from the keel) [m] (default [0, 0, 0]).",
    },
    "loading": {
        "mass_kg": "Mass of the ship [kg] (or displacement_m3).",
        "displacement_m3": "Displaced volume [m3] (or mass_kg; mass = rho x volume).",
        "KG_m": "Height of G above the keel [m] (or GM_t_m); between 0 and D_m.",
        "GM_t_m": "Transverse metacentric height [m] (or KG_m; KG is then KB + BM - GM at the equilibrium).",
        "LCG_m": "Longitudinal position of G in the hull file's frame, forward positive [m]; within the hull's "
                 "length.",
        "draught_m": "The draught you expect [m]: the first guess of the equilibrium, which is solved from the "
                     "mass; a value farther than max(0.05 m, 1 % of the draught) from the draught the mass "
                     "implies is an error (the error says the implied draught).",
        "r_x_m": "Roll radius of gyration about G [m] (or I_x_kg_m2); ships have about 0.35-0.45 B.",
        "I_x_kg_m2": "Roll moment of inertia about G [kg m2] (or r_x_m).",
        "r_y_m": "Pitch radius of gyration about G [m] (or I_y_kg_m2); about 0.25 L_pp.",
        "I_y_kg_m2": "Pitch moment of inertia about G [kg m2] (or r_y_m).",
        "free_surface_m": "Free-surface correction [m] of slack tanks: G is raised virtually by it (GM and GZ "
                          "are the fluid ones; stated in every result; default 0).",
        "downflooding_angle_deg": "Angle of heel at which openings immerse [deg], for the IS Code areas (they "
                                  "end at min(40 deg, this)); default: none known (40 deg).",
    },
    "hydrodynamics": {
        "source": "\"bem\": added mass, radiation damping and excitation by BEM ([bem]); any other text: the source "
                  "of the values A33 ... B55 given in this table (all then required, held constant).",
        "roll_damping": "\"ikeda\" (default): BEM radiation plus Ikeda's simplified viscous components; \"values\": "
                        "measured B44_viscous and B44q (with roll_damping_source), which win over Ikeda.",
        "roll_damping_source": "roll_damping = \"values\": where the measured values come from (shown as the "
                               "damping's source in every result).",
        "B44_viscous": "roll_damping = \"values\": linear viscous roll damping [N m s], added to the BEM "
                       "radiation damping (prctl roll-decay prints it); a list: one value per roll_damping_U_m_s.",
        "roll_damping_U_m_s": "roll_damping = \"values\": speeds [m/s] of values given by speed (B44_viscous and "
                              "B44q then lists of the same length, interpolated linearly; a speed outside them is "
                              "an error unless extrapolated, then clamped).",
        "B44_includes_radiation": "roll_damping = \"values\": true if B44_viscous is the total linear roll damping "
                                  "(potential + viscous, as the paper's eq. (6)); the BEM's radiation B44 at the roll "
                                  "natural frequency is then subtracted (an error if that leaves it negative).",
        "C_mid": "Midship section coefficient for Ikeda (default: from the offsets; required for a mesh hull).",
        "accept_ikeda_outside_limits": "roll_damping = \"ikeda\": the reason to use Ikeda's method although the "
                                       "hull is outside its limits or its damping is implausibly low (without it "
                                       "that is an error; a negative component always is).",
        "bilge_keel_length_m": "Bilge keel length [m] for Ikeda (default 0: none).",
        "bilge_keel_breadth_m": "Bilge keel breadth [m] for Ikeda (default 0: none).",
        "excitation": "Without BEM: \"froude-krylov\", the wave excitation computed from the incident-wave "
                      "pressure on the hull (no diffraction).",
        **{k: f"{'Added mass' if k[0] == 'A' else 'Damping'} entry {k[1:]} of eqs. (4)-(5) [{u}]; required "
              "unless source = \"bem\"." for k, u in _HYDRO_UNITS.items() if k != "B44q"},
        "B44q": "Quadratic roll damping of eq. (6) [N m s2]: with roll_damping = \"values\" the measured value "
                "(prctl roll-decay prints it; a list: one value per roll_damping_U_m_s); otherwise required unless "
                "source = \"bem\".",
    },
    "bem": {
        "omega_min": "Lowest frequency of the BEM grid [rad/s] (default 0.2).",
        "omega_max": "Highest frequency of the BEM grid [rad/s] (default 1.6); the encounter frequencies of a run "
                     "must lie inside the grid. The panels must be smaller than lambda/8 at this frequency.",
        "n_side": "Offsets: points per side of each section in the BEM mesh (default 12).",
        "n_x": "Offsets: sections along the hull in the BEM mesh (default four times the stations).",
        "n_omega": "Frequencies of the BEM grid (default 30).",
        "table": "A committed BEM solution (NetCDF, written by prctl ship bem), used when it matches the hull, "
                 "loading and settings; otherwise the BEM is solved and cached.",
        "headings_table": "A committed BEM solution for waves from every heading (NetCDF), used when it matches.",
        "radiation_table": "The hull model's committed Cummins fit of the BEM table (JSON, written by "
                           "prctl.hull.timedomain.write_radiation_table), used when its key (the table and the "
                           "fitting code) matches, else fitted and cached as usual: saves a fit of up to a minute.",
        "headings_deg": "Headings of the every-heading BEM solution [deg] (default 0-180 by 15).",
    },
    "environment": {
        "rho_kg_m3": "Sea water density [kg/m3] (default 1025).",
        "g_m_s2": "Acceleration of gravity [m/s2] (default 9.81).",
    },
    "hull_model": {
        "wetted": "\"exact\" (default: every section polygon clipped at every right-hand side) or \"tables\" (each "
                  "section's wetted integrals from cubic B-spline tables over immersion and heel, built once and "
                  "cached; measured on the S175: 3.2x faster, GZ within 0.07 % of the mesh).",
        "tables_deta_m": "With wetted = \"tables\": the tables' immersion step [m] (default 0.5).",
        "tables_dphi_deg": "With wetted = \"tables\": the tables' heel step [deg] (default 3).",
    },
    "grid": {
        "omega_min": "Lowest wave frequency of the hull's coefficient grid [rad/s] (default 0.2).",
        "omega_max": "Highest wave frequency of the hull's coefficient grid [rad/s] (default 1.6).",
        "n_omega": "Frequencies of the coefficient grid (default 40).",
        "U_min_m_s": "Lowest speed the hydrodynamic values are declared valid for [m/s] (default 0).",
        "U_max_m_s": "Highest speed the hydrodynamic values are declared valid for [m/s] (default 12).",
        "reference_omega": "Wave frequency of the default condition [rad/s] (default: lambda = L_pp).",
        "reference_U_m_s": "Speed of the default condition [m/s] (default: the middle of the speed range).",
        "coefficients_table": "A committed table of the hull's coefficients on this grid (NetCDF, written by "
                              "HullShip.write_coefficients_table), used when its key matches the ship.toml, the "
                              "hull file, the grid and the method (else computed and cached as usual): saves the "
                              "first run's minute of pressure integrations.",
    },
    "actuators": {
        "speed_min_m_s": "Lowest manoeuvring speed [m/s] (default: speed_max_m_s / 3 for a hull ship).",
        "speed_max_m_s": "Highest speed the speed controller keeps the ship at [m/s] (default: [grid] U_max_m_s for "
                         "a hull ship, the paper ship 9 m/s).",
        "order_min_m_s": "Lowest engine speed order [m/s] (default 0: engine stopped, no astern order).",
        "order_max_m_s": "Highest engine speed order [m/s], full ahead: the ship's maximum speed (default: "
                         "speed_max_m_s; the paper ship 12 m/s, its service speed); no order above it.",
        "acceleration_m_s2": "Largest acceleration of the speed actuator [m/s2] (default: the paper ship's).",
        "deceleration_m_s2": "Largest deceleration of the speed actuator [m/s2] (default: the paper ship's).",
        "speed_time_constant_s": "Time constant T_U of the surge lag U' = (U_c - U)/T_U [s] (default: the paper "
                                 "ship's times sqrt(L_pp / 281 m)).",
        "turn_rate_max_rad_s": "Turn rate at full rudder [rad/s] (Nomoto model; default: the paper ship's times "
                               "sqrt(281 m / L_pp)).",
        "yaw_time_constant_s": "Nomoto time constant T_N [s] (default: the paper ship's times sqrt(L_pp / 281 m)).",
        "rudder_max_deg": "Largest rudder angle [deg] (default: the paper ship's).",
        "rudder_rate_deg_s": "Largest rudder rate [deg/s] (default: the paper ship's).",
        "heading_offset_max_deg": "Largest heading change from head seas the heading NMPC may order [deg] "
                                  "(default: the paper ship's).",
        "tank": "\"scaled\" (default): the paper ship's U-tank scaled with the beam and length; \"container-2007\": "
                "the paper ship's tank unchanged (say why in tank_reason).",
        "tank_reason": "Why the tank is not the scaled one (shown in every result).",
        "tank_reservoir_spacing_m": "Distance between the centres of the two reservoirs [m].",
        "tank_reservoir_width_m": "Width of each reservoir [m].",
        "tank_length_m": "Length of the tank along the ship [m].",
        "tank_fluid_height_m": "Fluid height in the reservoirs at rest [m].",
        "tank_duct_depth_m": "Depth of the duct's centre line below the roll axis [m] (negative: above; the paper's "
                             "r_d).",
        "tank_angle_max_deg": "Largest tank angle the controller may use [deg] (default 20); it must stay below the "
                              "reservoirs' end stop h_r / (W/2), where one reservoir runs empty.",
        "tank_damping_ratio": "Damping ratio of the tank fluid (default: the paper tank's).",
        "tank_pump_power_max_W": "Largest pump power [W] (active U-tank).",
        "tank_rise_time_s": "Rise time of the tank's roll moment [s] (default: half the tank's period).",
    },
    "calibration": {
        "factors": "Factor per group of coefficients (prctl.model.factors.FACTOR_GROUPS, e.g. B44, K_zeta_phi, K_ph, "
                   "K_zeta_phi_wavelength), applied to the paper's coefficients.",
        "bootstrap": "CSV of the bootstrap replicates of the factors, relative to the ship.toml (the "
                     "'calibrated' mismatch profile draws from it).",
        "objective": "The fit's objective J (recorded, not read).",
        "settings": "The fit's settings (recorded, not read).",
        "in_sample_mean_abs_error_pct": "In-sample mean |error| on the resonant tests [%] (recorded).",
        "loo_mean_abs_error_pct": "Leave-one-out mean |error| on the resonant tests [%] (recorded).",
        "loo_false_positives": "Leave-one-out false positives (recorded).",
        "loo_false_negatives": "Leave-one-out false negatives (recorded).",
    },
}
