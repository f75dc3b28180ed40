"""The tutorial's two hulls, defined only from its text, reach a chart and a closed loop.

Everything comes from ``docs/tutorial.md`` itself, so that the page cannot drift from what is tested: the files
(``<!-- file: PATH -->`` before a code block: the offsets scripts and the two ``ship.toml``), the keys of its quick
first pass (``<!-- quick: ship.toml -->``: a coarser BEM, hydrostatic mesh and coefficient grid, added to each
ship.toml, its ``[bem]`` and ``[grid]`` replacing those there) and the quick commands with the output the page shows
for them (``<!-- quick: commands -->`` then ``<!-- quick: output -->``). Each command runs in this process from a
fresh folder with empty caches, interpreted (``PRCTL_NO_JIT=1``: CasADi's virtual machine gives the results of the
compiled code without the minutes of compiling; the page's full-size runs are not repeated here: 15 min).

Independent truth: the Wigley hull's hydrostatics against the closed form of its parabolic offsets, with a
tolerance from the trapezoidal rule's error (below), and the printed lines against the page.
"""

import re
import shlex
import tomllib
from pathlib import Path

import pytest

from prctl.app.cli import main

TUTORIAL = Path(__file__).resolve().parents[1] / "docs" / "tutorial.md"


def _page() -> str:
    return TUTORIAL.read_text()


def _files() -> dict[str, str]:
    return dict(re.findall(r"<!-- file: (\S+) -->\n```\w+\n(.*?)\n```", _page(), re.S))


def _marked(mark: str, lang: str) -> list[str]:
    return re.findall(rf"<!-- quick: {mark} -->\n```{lang}\n(.*?)\n```", _page(), re.S)


def _toml(doc: dict) -> str:
    """A flat TOML writer (top-level keys, then one level of tables of scalars and lists): enough for a ship.toml."""

    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)

    lines = [f"{k} = {value(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    for table, keys in doc.items():
        if isinstance(keys, dict):
            lines += ["", f"[{table}]"] + [f"{k} = {value(v)}" for k, v in keys.items()]
    return "\n".join(lines) + "\n"


def _write_ships(root: Path, *, quick: bool) -> dict[str, str]:
    """The tutorial's scripts run in ``root`` and its ship.toml files written there (with the quick keys when
    ``quick``); returns what each script printed."""
    import contextlib
    import io
    import os

    files = _files()
    printed = {}
    cwd = os.getcwd()
    os.chdir(root)
    try:
        for name, text in files.items():
            if name.endswith(".py"):
                out = io.StringIO()
                with contextlib.redirect_stdout(out):
                    exec(compile(text, f"tutorial {name}", "exec"), {"__name__": "__main__"})  # noqa: S102
                printed[name] = out.getvalue().strip()
        (extra,) = _marked("ship.toml", "toml")
        extra = tomllib.loads(extra)
        for name, text in files.items():
            if name.endswith("ship.toml"):
                doc = tomllib.loads(text)
                if quick:
                    for table, keys in extra.items():
                        if table in ("bem", "grid"):
                            doc[table] = dict(keys)
                        else:
                            doc.setdefault(table, {}).update(keys)
                Path(name).write_text(_toml(doc))
    finally:
        os.chdir(cwd)
    return printed


def test_the_page_has_both_hulls_and_a_quick_pass():
    files = _files()
    assert set(files) == {"make_offsets.py", "barge/ship.toml", "make_wigley.py", "wigley/ship.toml"}
    cmds, outs = _marked("commands", "bash"), _marked("output", "text")
    assert len(cmds) == len(outs) == 2
    ships = [{shlex.split(c)[shlex.split(c).index("--ship") + 1] for c in block.splitlines()} for block in cmds]
    assert ships == [{"barge"}, {"wigley"}]
    for block in cmds:  # every hull reaches a chart and a closed loop
        assert [shlex.split(c)[1] for c in block.splitlines()][-2:] == ["chart", "mpc"]


# Trapezoidal rule on n intervals of a parabola f = 1 - s^2: relative error h^2 / 4 (h the step in units of the
# half-length over which f goes from 1 to 0), below the exact value. The Wigley offsets are that rule in x (h_x =
# 2 / 40 over the length) and in the depth (h_z = 1 / 10 over the draught), so the volume below T is low by about
# (h_x^2 + h_z^2) / 4 = 0.31 % and the waterplane by h_x^2 / 4 = 0.06 %. The mesh's sections between the stations
# (interpolated point by point) add an error of the same order: the tolerances are twice the leading term.
H_X, H_Z = 2 / 40, 1 / 10
VOLUME_TOL = 2 * (H_X**2 + H_Z**2) / 4
WATERPLANE_TOL = 2 * H_X**2 / 4


def test_wigley_hydrostatics_match_the_closed_form(tmp_path, monkeypatch):
    """The tutorial's Wigley hull, as its ship.toml gives it (the full hydrostatic mesh): ∇ = (4/9) L B T and
    A_WP = (2/3) L B. The mass is that of the closed-form volume, so the hull floats a little deeper than T, by
    the missing volume over the (wall-sided) waterplane: the volume below T is mass/ρ - A_WP (draught - T)."""
    monkeypatch.setenv("PRCTL_HULL_CACHE_DIR", str(tmp_path / "hull"))
    printed = _write_ships(tmp_path, quick=False)
    from prctl.hull.hydrostatics import Pose
    from prctl.hull.ship import HullShip

    hs = HullShip(tmp_path / "wigley")
    p = hs.ship.particulars
    L, B, T = float(p["L_pp_m"]), float(p["B_m"]), float(hs.ship.loading["draught_m"])
    vol, awp = 4 / 9 * L * B * T, 2 / 3 * L * B
    assert printed["make_wigley.py"] == (f"closed form: volume {vol:.2f} m3, waterplane {awp:.2f} m2, mass "
                                         f"{1025.0 * vol:.6g} kg")
    assert printed["make_wigley.py"] in _page()  # the page shows what the script prints
    eq = hs.equilibrium
    wp = hs.hydrostatics.waterplane(Pose(eq.zG, 0.0, eq.theta))["A_wp"]
    assert wp == pytest.approx(awp, rel=WATERPLANE_TOL)
    vol_below_T = hs.loading.mass / hs.rho - wp * (eq.draught_mid_m - T)
    assert vol_below_T == pytest.approx(vol, rel=VOLUME_TOL)
    assert vol_below_T < vol and wp < awp  # the trapezoidal rule under a concave curve: both from below
    assert abs(eq.theta) < 1e-4  # fore-aft symmetric: even keel


def _same_line(shown: str, got: str) -> bool:
    """``got`` as the page shows it: the same words, each number within one unit of its last printed digit or 1e-6
    relatively, whichever is larger (a value printed in full, such as the chart's onset amplitude, may differ in its
    last digits between machines' arithmetic); the solve time, a measured duration, is not compared."""
    num = r"-?\d+(?:\.\d+)?(?:e[+-]?\d+)?"
    shown = re.sub(r"solve median \S+ ms", "solve median ms", shown)
    got = re.sub(r"solve median \S+ ms", "solve median ms", got)
    if re.split(num, shown) != re.split(num, got):
        return False
    for a, b in zip(re.findall(num, shown), re.findall(num, got), strict=True):
        digits = len(a.split("e")[0].split(".")[1]) if "." in a.split("e")[0] else 0
        scale = 10 ** int(a.split("e")[1]) if "e" in a else 1.0
        if abs(float(a) - float(b)) > max(1.01 * 10**-digits * scale, 1e-6 * abs(float(a))):
            return False
    return True


@pytest.mark.parametrize("hull", [0, 1], ids=["barge", "wigley"])
def test_quick_pass_reaches_a_chart_and_a_closed_loop(hull, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("PRCTL_NO_JIT", "1")
    monkeypatch.setenv("PRCTL_HULL_CACHE_DIR", str(tmp_path / "hull"))
    monkeypatch.setenv("PRCTL_CACHE_DIR", str(tmp_path / "jit"))
    _write_ships(tmp_path, quick=True)
    monkeypatch.chdir(tmp_path)
    cmds = _marked("commands", "bash")[hull].splitlines()
    shown = _marked("output", "text")[hull].splitlines()
    got = []
    for c in cmds:
        argv = shlex.split(c)
        assert argv[0] == "prctl"
        rc = main(argv[1:])
        out, err = capsys.readouterr()
        assert rc == 0, (c, err)
        got += out.strip().splitlines()
        folder = Path(argv[argv.index("--out") + 1])
        want = {"info": "hydrostatics.json", "gz": "is_code.json", "chart": "boundary.csv",
                "mpc": "summary.json"}[argv[2] if argv[1] == "ship" else argv[1]]
        assert (folder / want).is_file(), c
        if argv[1] == "ship" and argv[2] == "info":
            assert "BEM: " in err  # a cold BEM says how far it is (a cached one says nothing: below)
    assert len(got) == len(shown) and all(_same_line(s, g) for s, g in zip(shown, got, strict=True)), (
        "the tutorial's quick output differs from what its commands print:\n" + "\n".join(got))
    assert main(shlex.split(cmds[0])[1:]) == 0  # again: the BEM from the cache, no notice of it
    assert "BEM" not in capsys.readouterr().err


@pytest.mark.parametrize("argv, needle", [
    (["mpc", "--ship", "wigley", "--omega", "0.7866", "--U", "2", "--actuator", "tank"], "missing --A-w"),
    (["mpc", "--ship", "wigley", "--omega", "0.7866", "--U", "2", "--A-w", "2", "--actuator", "tank", "--controller",
      "rule"],
     "speed actuator"),
])
def test_bad_input_on_a_cold_cache_is_one_line_before_any_work(argv, needle, tmp_path, monkeypatch, capsys):
    """With empty caches (the model's coefficients would take a minute and print their progress) a bad option is
    still the only line: checked before the model is built; no output folder."""
    monkeypatch.setenv("PRCTL_HULL_CACHE_DIR", str(tmp_path / "hull"))
    monkeypatch.setenv("PRCTL_CACHE_DIR", str(tmp_path / "jit"))
    _write_ships(tmp_path, quick=False)
    monkeypatch.chdir(tmp_path)
    rc = main([*argv, "--out", "o"])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("prctl: error:") and err.count("\n") == 1 and needle in err, err
    assert not Path("o").exists() and not (tmp_path / "hull").exists()
