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
        (["validate", "--h", "0"], "positive"),
        (["validate", "--resonance-deg", "-3"], "positive"),
        (["simulate", "--exp", "1172", "--chi-deg", "90"], "head seas"),
        (["simulate", "--omega", "0.464", "--U", "5.4806", "--A-w", "40"], "breaks"),
        (["mpc-compare", "--exps", "abc"], "integers"),
        (["mpc-compare", "--exps", "1172,9999"], "unknown experiment 9999"),
        (["mpc-compare", "--actuators", "tank,foo"], "unknown actuator foo"),
        (["mpc", "--exp", "1172", "--actuator", "tank", "--t-final", "-10"], "positive"),
        (["mpc", "--exp", "1172", "--actuator", "tank", "--t-final", "100.5"], "whole number"),
        (["mpc", "--exp", "1172", "--actuator", "speed", "--t-final", "102"], "whole number"),
        (["mpc", "--exp", "1172", "--actuator", "tank", "--t-engage", "100"], "recovery only"),
        (["mpc", "--exp", "1172", "--actuator", "tank", "--mode", "recovery", "--t-engage", "900"], "inside"),
        (["stability", "--n-steps", "0"], ">= 4"),
        (["chart", "--n-steps", "0"], ">= 4"),
        (["chart", "--n-tuning", "1"], ">= 2"),
        (["chart", "--t-final", "10.5"], "whole number"),
        (["sweep", "reports/sweep_example.toml", "--workers", "-1"], "positive integer"),
        (["sweep", "reports/sweep_example.toml", "--scheduler", "bogus"], "scheduler"),
        (["sweep", "reports/sweep_example.toml", "--scheduler", "serial", "--workers", "2"], "not both"),
        (["modes", "--omega", "0.2"], "outside the tabulated range"),
    ],
)
def test_error_paths(capsys, tmp_path, monkeypatch, argv, needle):
    """Every bad input: exit 2, one line, before any work (the output folder is not even created)."""
    import pathlib

    monkeypatch.chdir(pathlib.Path(__file__).parents[1])
    if "--out" not in argv and argv[0] not in ("modes", "--version"):
        argv = argv + ["--out", str(tmp_path / "o")]
    rc, out, err = run(capsys, *argv)
    assert rc == 2
    assert not (tmp_path / "o").exists()
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("prctl: error:") and needle in lines[0]
    assert "Traceback" not in err


@pytest.mark.parametrize("out", ["", "   ", "/proc/prctl-cannot-be-here", "FILE/sub"])
def test_out_must_be_a_writable_folder(capsys, tmp_path, out):
    (tmp_path / "FILE").write_text("x")
    out = out.replace("FILE", str(tmp_path / "FILE"))
    rc, _, err = run(capsys, "simulate", "--exp", "1172", "--t-final", "10", "--out", out)
    assert rc == 2 and len(err.strip().splitlines()) == 1 and err.startswith("prctl: error: --out")


def test_sweep_bad_point_is_bad_input_and_partial_exit(capsys, tmp_path, monkeypatch):
    bad = tmp_path / "bad.toml"
    bad.write_text('evaluation = "simulate"\npoints = [{exp = 1172}]\n[fixed]\nt_final = 100.5\n')
    rc, _, err = run(capsys, "sweep", str(bad), "--out", str(tmp_path / "o"), "--quiet")
    assert rc == 2 and "whole number" in err and not (tmp_path / "o").exists()
    # some points fail at run time -> exit 3, the count in the last line
    import prctl.app.sweep as sw

    real = sw.simulate
    monkeypatch.setattr(sw, "simulate", lambda m, c, **kw: (_ for _ in ()).throw(RuntimeError("x"))
                        if c.label == "1173" else real(m, c, **kw))
    good = tmp_path / "two.toml"
    good.write_text('evaluation = "simulate"\npoints = [{exp = 1172}, {exp = 1173}]\n[fixed]\nt_final = 100\n')
    rc, out, _ = run(capsys, "sweep", str(good), "--out", str(tmp_path / "p"), "--scheduler", "serial", "--quiet")
    assert rc == 3 and out.strip().splitlines()[-1].startswith("sweep: 2 points, 1 failed")


def test_version(capsys):
    rc, out, _ = run(capsys, "--version")
    assert rc == 0 and out.startswith("prctl ")


def test_custom_condition_defaults_to_small_roll(capsys, tmp_path):
    """At a Floquet-unstable point a custom run starts at 0.5 deg (stated), so the instability shows;
    phi0 = 0 given explicitly is reported as an equilibrium."""
    rc, out, _ = run(capsys, "simulate", "--omega", "0.464", "--U", "5.4806", "--A-w", "2.5", "--out", str(tmp_path))
    s = json.loads((tmp_path / "summary.json").read_text())
    assert rc == 0 and s["condition"]["phi0_deg"] == 0.5 and s["max_roll_deg"] > 5 and "default" in out
    rc, out, _ = run(capsys, "simulate", "--omega", "0.464", "--U", "5.4806", "--A-w", "2.5", "--phi0-deg", "0",
                     "--out", str(tmp_path / "z"))
    assert rc == 0 and "equilibrium" in out


def test_out_is_a_file(capsys, tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    rc, _, err = run(capsys, "simulate", "--exp", "1172", "--t-final", "10", "--out", str(f))
    assert rc == 2 and "not a directory" in err and len(err.strip().splitlines()) == 1


def test_simulate_writes_csv_plot_and_summary(capsys, tmp_path):
    rc, out, _ = run(capsys, "simulate", "--exp", "1172", "--t-final", "100", "--out", str(tmp_path))
    assert rc == 0 and "ok" in out
    rows = list(csv.reader((tmp_path / "simulation.csv").open()))
    assert rows[0] == ["time_s", "z_m", "phi_deg", "theta_deg", "z_dot_m_s", "phi_dot_rad_s", "theta_dot_rad_s",
                       "psi_rad"] and len(rows) == 102
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["status"] == "ok" and s["extrapolated"] is False and s["experiment"] == 1172
    assert (tmp_path / "simulation.png").stat().st_size > 1000


def test_simulate_extrapolated_is_flagged(capsys, tmp_path):
    rc, out, _ = run(capsys, "simulate", "--omega", "0.464", "--U", "9", "--A-w", "2.5", "--phi0-deg", "1",
                     "--t-final", "50", "--extrapolate", "--out", str(tmp_path))
    assert rc == 0 and "EXTRAPOLATED" in out
    assert json.loads((tmp_path / "summary.json").read_text())["extrapolated"] is True


def test_capsize_reported_by_cli(capsys, tmp_path):
    rc, out, _ = run(capsys, "simulate", "--exp", "1182", "--capsize-deg", "15", "--out", str(tmp_path))
    s = json.loads((tmp_path / "summary.json").read_text())
    assert rc == 0 and s["status"] == "capsized" and s["t_event_s"] > 0 and "capsized" in out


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
    for col in ("exp", "U_m_s", "omega_rad_s", "A_w_m", "omega_e_rad_s", "tuning", "max_roll_deg", "max_roll_exp_deg",
                "error_pct", "max_heave_m", "max_pitch_deg", "resonance"):
        assert col in rows[0]


@pytest.mark.parametrize("extra", [[], ["--tank", "passive"]])
def test_chart_line_into_following_seas_is_bad_input_before_work(capsys, tmp_path, extra):
    """A tuning range that needs a negative speed on the U line is refused before the output folder exists."""
    rc, _, err = run(capsys, "chart", "--tuning-min", "1.5", *extra, "--out", str(tmp_path / "o"))
    assert rc == 2 and "negative speed" in err and not (tmp_path / "o").exists()
