"""``--format`` on every command that draws a figure (issue 31): the same option, choices and default as ``prctl
chart``/``polar``; each requested format written (by its file signature), the default png unchanged byte for
byte, and a format no figure writer knows refused in one ``prctl: error:`` line, exit 2, before any work and
without an output folder. An option that would be ignored (``--format`` on a command's figure-less variant) is an
error too."""

from __future__ import annotations

import argparse
import csv
import math
import time

import numpy as np
import pytest

from prctl.app.cli.parser import build_parser

SIGNATURES = {"png": b"\x89PNG", "svg": b"<?xml", "pdf": b"%PDF-"}

#: every command that writes a figure (report embeds its png figures in the page and has no --format)
FIGURE_COMMANDS = {"validate", "calibrate", "simulate", "large-roll", "polar", "roll-decay", "bifurcation", "basin",
                   "detect", "detect-eval", "exceedance", "chart", "mpc", "ship"}


def _subparsers():
    p = build_parser()
    (sub,) = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
    return sub.choices


def _minimal_argv(name, parser, tmp_path):
    """The command with its required arguments only (values that parse; the files need not exist: the format is
    refused before any of them is read)."""
    argv = [name]
    for a in parser._actions:
        if not a.option_strings and a.dest not in ("help",):  # positionals: an action or an input file
            argv.append(a.choices[0] if a.choices else str(tmp_path / "absent.csv"))
        elif a.required and a.dest != "out":
            argv += [a.option_strings[0], str(a.choices[0]) if a.choices else "1"]
    return argv


def _signature_of(path):
    head = path.read_bytes()[:8]
    return next(f for f, sig in SIGNATURES.items() if head.startswith(sig))


def test_the_figure_commands_have_the_same_format_option():
    subs = _subparsers()
    have = {n for n, p in subs.items() if any("--format" in a.option_strings for a in p._actions)}
    assert have == FIGURE_COMMANDS
    ref = next(a for a in subs["chart"]._actions if "--format" in a.option_strings)
    for n in have:
        a = next(a for a in subs[n]._actions if "--format" in a.option_strings)
        assert (a.default, a.help, a.type, a.choices) == (ref.default, ref.help, ref.type, ref.choices), n


@pytest.mark.parametrize("name", sorted(FIGURE_COMMANDS))
def test_a_bad_format_is_one_error_line_before_any_work(run_cli, tmp_path, name):
    out = tmp_path / "out"
    argv = _minimal_argv(name, _subparsers()[name], tmp_path) + ["--out", str(out), "--format", "png,bmp"]
    t0 = time.perf_counter()
    rc, err = run_cli(argv)
    assert rc == 2, (argv, err)
    assert err.count("\n") == 1 and err.startswith("prctl: error: --format must be png, svg or pdf"), err
    assert not out.exists()
    assert time.perf_counter() - t0 < 2.0  # no model built, no compile (those take seconds to minutes)


def _decay_record(path):
    """A linear free decay (zeta 0.03, T_d 20 s) sampled at 4 Hz: enough peaks for the fit."""
    w, z = 2 * math.pi / 20.0, 0.03
    t = np.arange(0.0, 400.0, 0.25)
    roll = 15.0 * np.exp(-z * w * t) * np.cos(w * math.sqrt(1 - z * z) * t)
    with path.open("w", newline="") as fh:
        wr = csv.writer(fh)
        wr.writerow(["time_s", "roll_deg"])
        wr.writerows([f"{a:g}", f"{r:.6f}"] for a, r in zip(t, roll, strict=True))


def test_roll_decay_writes_each_format_and_the_default_png_is_unchanged(run_cli, tmp_path):
    src = tmp_path / "rec.csv"
    _decay_record(src)
    rc, err = run_cli(["roll-decay", str(src), "--out", str(tmp_path / "a"), "--format", "svg,png"])
    assert rc == 0, err
    figs = sorted(p.name for p in (tmp_path / "a").iterdir() if p.stem == "roll_decay" and p.suffix != ".json")
    assert figs == ["roll_decay.png", "roll_decay.svg"]
    for p in (tmp_path / "a").glob("roll_decay.*g"):
        assert _signature_of(p) == p.suffix[1:]
    rc, err = run_cli(["roll-decay", str(src), "--out", str(tmp_path / "b")])
    assert rc == 0, err
    assert not (tmp_path / "b" / "roll_decay.svg").exists()
    # the same figure: the png written beside the svg is the default run's, byte for byte
    assert (tmp_path / "a" / "roll_decay.png").read_bytes() == (tmp_path / "b" / "roll_decay.png").read_bytes()


def test_detect_writes_only_the_formats_asked_for(run_cli, tmp_path):
    rng = np.random.default_rng(3)
    t = np.arange(0, 900, 1.0)
    we = 0.6
    a = np.minimum(0.5 * np.exp(0.01 * t), 12.0)
    src = tmp_path / "log.csv"
    with src.open("w", newline="") as fh:
        wr = csv.writer(fh)
        wr.writerow(["time_s", "roll_deg", "pitch_deg", "heave_m"])
        for k, tt in enumerate(t):
            wr.writerow([f"{tt:g}", f"{a[k] * math.cos(we / 2 * tt) + 0.05 * rng.standard_normal():.4f}",
                         f"{2 * math.cos(we * tt) + 0.05 * rng.standard_normal():.4f}", "0.0"])
    out = tmp_path / "d"
    rc, err = run_cli(["detect", str(src), "--out", str(out), "--format", "pdf"])
    assert rc == 0, err
    assert sorted(p.name for p in out.glob("detect.*")) == ["detect.pdf"]
    assert _signature_of(out / "detect.pdf") == "pdf"


def test_ship_gz_in_two_formats_and_a_figureless_action_refuses_the_option(run_cli, tmp_path):
    out = tmp_path / "gz"
    rc, err = run_cli(["ship", "gz", "--ship", "s175", "--out", str(out), "--format", "svg,png"])
    assert rc == 0, err
    assert sorted(p.name for p in out.iterdir() if p.stem == "gz" and p.suffix not in (".csv", ".json")) == [
        "gz.png", "gz.svg"]
    assert _signature_of(out / "gz.svg") == "svg" and _signature_of(out / "gz.png") == "png"
    rc, err = run_cli(["ship", "info", "--ship", "s175", "--out", str(tmp_path / "i"), "--format", "svg"])
    assert rc == 2 and err.startswith("prctl: error: --format applies to the figures of gz and gm-waves")
    assert not (tmp_path / "i").exists()


@pytest.mark.parametrize("extra,needle", [
    (["--no-figures"], "with --no-figures no figure is written"),
    (["--model", "hull", "--ship", "container-2007-fitted"], "--model hull writes tables only"),
])
def test_an_ignored_format_is_an_error(run_cli, tmp_path, extra, needle):
    out = tmp_path / "v"
    rc, err = run_cli(["validate", "--out", str(out), "--format", "svg", *extra])
    assert rc == 2 and err.count("\n") == 1 and needle in err, err
    assert not out.exists()


def test_the_passive_tank_chart_takes_the_formats_too(run_cli, tmp_path):
    """Refused before (png only); now the same writer as every other figure. A 3 x 2 grid: the figure, not the
    chart, is under test."""
    out = tmp_path / "tk"
    rc, err = run_cli(["chart", "--tank", "passive", "--n-tuning", "3", "--n-amp", "2", "--n-steps", "16", "--quiet",
                       "--format", "svg,pdf", "--out", str(out)])
    assert rc == 0, err
    assert sorted(p.name for p in out.glob("chart_tank.*") if p.suffix in (".png", ".svg", ".pdf")) == [
        "chart_tank.pdf", "chart_tank.svg"]
    assert _signature_of(out / "chart_tank.svg") == "svg" and _signature_of(out / "chart_tank.pdf") == "pdf"
