"""Every CLI error path ends with one readable line and a non-zero exit code; the happy paths write files."""

import csv
import json

import pytest

from prctl.app.cli import main


def run(capsys, *argv):
    try:
        rc = main(list(argv))
    except SystemExit as e:  # argparse
        rc = e.code
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["simulate", "--exp", "9999"], "unknown experiment 9999"),
        (["simulate", "--exp", "abc"], "must be an integer"),
        (["simulate", "--omega", "0.464", "--U", "5", "--A-w", "-1"], "non-negative"),
        (["simulate", "--omega", "nan", "--U", "5", "--A-w", "1"], "finite"),
        (["simulate", "--omega", "0.30", "--U", "5", "--A-w", "1"], "outside the tabulated range"),
        (["simulate", "--omega", "0.464", "--U", "5"], "missing --A-w"),
        (["simulate", "--exp", "1172", "--omega", "0.46"], "not both"),
        (["simulate", "--exp", "1172", "--t-final", "10.5"], "whole number"),
        (["simulate", "--exp", "1172", "--h", "-1"], "positive"),
        (["simulate", "--exp", "1172", "--method", "euler"], "invalid choice"),
        (["simulate", "--omega", "x"], "invalid float"),
        (["frobnicate"], "invalid choice"),
        (["validate", "--h", "0"], "required"),
        (["modes", "--omega", "0.2"], "outside the tabulated range"),
    ],
)
def test_error_paths(capsys, tmp_path, argv, needle):
    if "--out" not in argv and argv[0] != "modes" and argv != ["validate", "--h", "0"]:
        argv = argv + ["--out", str(tmp_path / "o")]
    rc, out, err = run(capsys, *argv)
    assert rc != 0
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("prctl: error:") and needle in lines[0]
    assert "Traceback" not in err


def test_out_is_a_file(capsys, tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    rc, _, err = run(capsys, "simulate", "--exp", "1172", "--t-final", "10", "--out", str(f))
    assert rc == 2 and "not a directory" in err and len(err.strip().splitlines()) == 1


def test_simulate_writes_csv_plot_and_summary(capsys, tmp_path):
    rc, out, _ = run(capsys, "simulate", "--exp", "1172", "--t-final", "100", "--out", str(tmp_path))
    assert rc == 0 and "ok" in out
    rows = list(csv.reader(line for line in (tmp_path / "simulation.csv").open() if not line.startswith("#")))
    assert rows[0][:4] == ["time_s", "z_m", "phi_deg", "theta_deg"] and len(rows) == 102
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["status"] == "ok" and not s["extrapolated"]
    assert (tmp_path / "simulation.png").stat().st_size > 1000


def test_simulate_extrapolated_is_flagged(capsys, tmp_path):
    rc, out, _ = run(capsys, "simulate", "--omega", "0.464", "--U", "9", "--A-w", "2.5", "--phi0-deg", "1",
                     "--t-final", "50", "--extrapolate", "--out", str(tmp_path))
    assert rc == 0 and "EXTRAPOLATED" in out
    assert json.loads((tmp_path / "summary.json").read_text())["extrapolated"] is True


def test_capsize_reported_by_cli(capsys, tmp_path):
    rc, out, _ = run(capsys, "simulate", "--exp", "1182", "--capsize-deg", "15", "--out", str(tmp_path))
    s = json.loads((tmp_path / "summary.json").read_text())
    assert rc == 0 and s["status"] == "capsized" and s["t_event"] > 0 and "capsized" in out


def test_modes_prints_three_dofs(capsys, tmp_path):
    rc, out, _ = run(capsys, "modes", "--out", str(tmp_path))
    assert rc == 0
    for d in ("heave", "roll", "pitch"):
        assert d in out
    assert len((tmp_path / "modes.csv").read_text().splitlines()) == 4


def test_validate_short(capsys, tmp_path):
    rc, out, _ = run(capsys, "validate", "--t-final", "100", "--no-figures", "--no-adaptive", "--out", str(tmp_path))
    assert rc == 0
    rows = list(csv.DictReader((tmp_path / "validation.csv").open()))
    assert len(rows) == 22
    for col in ("exp", "U", "omega", "A_w", "omega_e", "tuning", "max_roll_deg", "max_roll_exp_deg",
                "error_pct", "max_heave_m", "max_pitch_deg", "resonance"):
        assert col in rows[0]
