"""The transcribed tables against a second, independent reading and against their own symmetries."""

import re
from pathlib import Path

import numpy as np
import pytest

from prctl.errors import DataError, UnknownExperimentError
from prctl.model.tables import load_ship_data

PAPER = Path(__file__).resolve().parents[2] / "shared" / "reference" / "parametric-roll-paper.md"
DATA = Path(__file__).resolve().parents[1] / "data"


@pytest.fixture(scope="module")
def data():
    return load_ship_data()


# --------------------------------------------------------------------------- second reading
def _paper_text():
    if not PAPER.exists():
        pytest.skip("the reference paper (../shared/reference) is not beside this checkout")
    return PAPER.read_text(encoding="utf-8")


def _numeric_rows(text, table):
    """Rows of tab-separated numbers following the line 'Table N:' in the extraction."""
    lines = text.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith(f"Table {table}:"))
    rows = []
    for ln in lines[start + 1 :]:
        parts = ln.split("\t")
        try:
            vals = [float(p.replace("\\text{E}", "E")) for p in parts]
        except ValueError:
            if rows:
                break
            continue
        rows.append(vals)
    return np.array(rows)


def _file_rows(name):
    rows = []
    for ln in (DATA / name).read_text().splitlines():
        if ln.startswith("#") or not ln.strip():
            continue
        try:
            rows.append([float(v) for v in ln.split(",")])
        except ValueError:
            continue  # header
    return np.array(rows)


@pytest.mark.parametrize(
    "table,fname",
    [(6, "table06_conditions.csv"), (7, "table07_initial_conditions.csv"), (8, "table08_experimental.csv"),
     (9, "table09_rigid_body.csv"), (10, "table10_added_mass.csv"), (11, "table11_damping.csv"),
     (13, "table13_heave_wave.csv"), (14, "table14_roll_wave.csv"), (15, "table15_pitch_wave.csv"),
     (16, "table16_excitation.csv")],
)
def test_tables_match_the_paper_text(table, fname):
    """Every number of the CSV equals the number parsed from the paper's text, in the same place."""
    paper = _numeric_rows(_paper_text(), table)
    if table == 9:  # symbol,value rows in the file, one row in the paper
        values = [float(ln.split(",")[1]) for ln in (DATA / fname).read_text().splitlines()
                  if ln and not ln.startswith(("#", "symbol"))]
        np.testing.assert_array_equal(paper.ravel(), values)
        return
    mine = _file_rows(fname)
    assert paper.shape == mine.shape
    np.testing.assert_array_equal(paper, mine)


def test_table12_matches_the_paper_text():
    """Each Table 12 value equals the one printed beside its (extraction) label in the paper."""
    text = _paper_text()
    block = text[text.index("Table 12:") : text.index("Table 14:")]
    printed = {}
    for m in re.finditer(r"\$([A-Z])_(\{[^}]*\}|\\[a-z]+|[a-z]) = ([-0-9.]+)\\text\{E\}(-?\d+)\$", block):
        label = m.group(1) + "_" + m.group(2).replace("\\", "").replace("{", "").replace("}", "")
        printed[label] = float(f"{m.group(3)}E{m.group(4)}")
    rows = [ln.split(",") for ln in (DATA / "table12_restoring_motion.csv").read_text().splitlines()
            if ln and not ln.startswith(("#", "symbol"))]
    assert len(rows) == len(printed) == 24
    for sym, val, _unit, label, _eq in rows:
        assert printed[label] == float(val), sym


# --------------------------------------------------------------------------- internal consistency
def test_symmetric_restoring_pairs(data):
    """Cross derivatives of a potential: ∂Z/∂θ = ∂M/∂z gives Z_θ = M_z, Z_zθ = M_zz, Z_θθ = M_zθ and
    Z_φφθ = M_φφz (the last one supports relabelling the printed 'M_zφφ' as M_φφz). Tolerance 1e-4:
    the printed values have five significant digits (Z_zθ = -2.4986E8 vs M_zz = -2.4985E8)."""
    r = data.restoring
    for a, b in [("Z_th", "M_z"), ("Z_zth", "M_zz"), ("Z_thth", "M_zth"), ("Z_phphth", "M_phphz")]:
        assert r[a] == pytest.approx(r[b], rel=1e-4), (a, b)


def test_hull_wave_symmetry_tables_13_15(data):
    """Z_ζθ (Table 13) and M_ζz (Table 15) are the same derivative; both tables print them."""
    h, p = data.heave_wave, data.pitch_wave
    np.testing.assert_array_equal(h.grid, p.grid)
    np.testing.assert_array_equal(h.column("Z_wth_c"), p.column("M_wz_c"))
    np.testing.assert_array_equal(h.column("Z_wth_s"), p.column("M_wz_s"))


def test_hydrostatics_against_main_particulars(data):
    """K_φ = ρ g ∇ GM_t (eq. (22)) and m = ρ∇ with Table 1 and sea water ρ = 1025 kg/m³.

    The paper states neither ρ nor how ∇ and GM_t (3 digits) were rounded; both agree within 2 %
    (K_φ: +1.4 %, m: -1.5 %), which a mis-transcribed exponent or digit would break.
    """
    p = data.particulars
    assert data.restoring["K_ph"] == pytest.approx(1025 * 9.81 * p["displacement"] * p["GM_t"], rel=0.02)
    assert data.rigid["m"] == pytest.approx(1025 * p["displacement"], rel=0.02)


def test_table6_encounter_frequency_and_table8_tuning(data):
    """ω_e of Table 6 against ω + ω²U/g (printed to 4 decimals, so |Δ| ≤ 2e-4 allowing for rounded U, ω);
    Table 8's tuning implies one ω_0 for all 22 rows (to the 4-5 printed digits)."""
    w0 = []
    for e in data.experiments:
        assert abs(e.omega + e.omega**2 * e.U / 9.81 - e.omega_e_table) < 2e-4, e.exp
        w0.append(e.omega_e_table / e.tuning_table)
    assert np.ptp(w0) / np.mean(w0) < 2e-4


def test_every_condition_has_its_coefficients(data):
    """Each experiment's ω_e is a row of Tables 10, 11, 16 and its ω a row of Tables 13-15."""
    for e in data.experiments:
        for tab in (data.added_mass, data.damping, data.excitation):
            assert np.any(np.isclose(tab.grid, e.omega_e_table, rtol=0, atol=1e-12)), (e.exp, tab.table)
        for tab in (data.heave_wave, data.roll_wave, data.pitch_wave):
            assert np.any(np.isclose(tab.grid, e.omega, rtol=0, atol=1e-12)), (e.exp, tab.table)
    assert len(data.experiments) == 22


def test_physical_signs(data):
    """Added mass and damping entries are printed positive (A = −Z_z̈ ...), stiffness diagonals positive."""
    assert np.all(data.added_mass.values > 0)
    assert np.all(data.damping.values > 0)
    for k in ("Z_z", "K_ph", "M_th"):
        assert data.restoring[k] > 0


# --------------------------------------------------------------------------- bad data
def test_unknown_experiment(data):
    with pytest.raises(UnknownExperimentError, match="unknown experiment 42"):
        data.experiment(42)
    with pytest.raises(UnknownExperimentError, match="must be an integer"):
        data.experiment("abc")


def _copy_data(tmp_path):
    d = tmp_path / "data"
    d.mkdir(parents=True)
    for f in DATA.glob("*.csv"):
        (d / f.name).write_text(f.read_text())
    return d


@pytest.mark.parametrize(
    "fname,old,new,match",
    [
        ("table14_roll_wave.csv", "-2.3800E8", "oops", "not a number"),
        ("table10_added_mass.csv", "0.5662,", "0.5662,1,", "fields"),
        ("table16_excitation.csv", None, None, "not found"),
        ("table13_heave_wave.csv", "-2.3750E6", "nan", "not finite"),
    ],
)
def test_malformed_files_raise_data_error(tmp_path, fname, old, new, match):
    d = _copy_data(tmp_path)
    f = d / fname
    if old is None:
        f.unlink()
    else:
        f.write_text(f.read_text().replace(old, new))
    with pytest.raises(DataError, match=match):
        load_ship_data(d)
