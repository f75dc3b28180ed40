"""The documentation's generated references are complete and its tutorial uses only what exists.

The generators (``docs/gen_reference.py``) are plain Python: these tests run them without Sphinx (the site itself
is built by ``.ci/run`` with warnings as errors). Every option of every subcommand of the real parser, and every
key of every ship.toml table of the real schema, must appear in the generated text; every key must have a
description; the tutorial's commands must parse and its files must be a valid ship.
"""

import argparse
import pkgutil
import re
import shlex
import sys
from pathlib import Path

import pytest

from prctl.app.cli.parser import build_parser
from prctl.model import ship_toml_docs, ships

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
sys.path.insert(0, str(DOCS))

import gen_reference  # noqa: E402 - docs/ is put on the path just above


def _walk(parser, path=()):
    """(path, parser) of every (sub)command of an argparse parser, independently of the generator."""
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, child in action.choices.items():
                yield from _walk(child, path + (name,))


def _sections(text: str) -> dict[str, str]:
    """The generated CLI page cut into its per-command sections (by their ``## `prctl ...``` headings)."""
    parts = re.split(r"^## `(prctl[^`]*)`$", text, flags=re.M)
    return dict(zip(parts[1::2], parts[2::2], strict=True))


def test_cli_reference_has_every_subcommand_option_and_help():
    parser = build_parser()
    sections = _sections(gen_reference.cli_markdown(parser))
    cmds = list(_walk(parser))
    assert len(cmds) > 20 and set(sections) == {" ".join(("prctl",) + path) for path, _ in cmds}
    n = 0
    for path, p in cmds:
        body = sections[" ".join(("prctl",) + path)]
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name in action.choices:  # every subcommand is listed and linked from its parent
                    assert f"prctl {' '.join(path + (name,))}" in body
                continue
            for opt in action.option_strings or [action.dest]:
                assert re.search(rf"`[^`]*(?<![\w-]){re.escape(opt)}(?![\w-])[^`]*`", body), (path, opt)
                n += 1
            for choice in action.choices or ():
                assert str(choice) in body, (path, action.dest, choice)
            if action.help and action.help is not argparse.SUPPRESS:
                words = re.findall(r"[A-Za-z]{4,}", action.help)
                assert all(w in body for w in words), (path, action.dest)
    assert n > 200  # options counted over all subcommands (each once per subcommand that has it)


def test_cli_reference_knows_an_option_added_later():
    parser = build_parser()
    for path, p in _walk(parser):
        if path == ("ship",):
            p.add_argument("--brand-new-option", help="a help text no other option has")
    text = _sections(gen_reference.cli_markdown(parser))["prctl ship"]
    assert "`--brand-new-option`" in text and "a help text no other option has" in text


def _schema_keys():
    for table, schema in gen_reference.ship_toml_tables():
        for key in schema or {}:
            yield table, key


def test_ship_toml_reference_has_every_table_and_key():
    text = gen_reference.ship_toml_markdown()
    tables = [t for t, _ in gen_reference.ship_toml_tables()]
    # every table the top level allows, hull tables included, and the schemas that check them
    assert {"particulars", "geometry", "loading", "hydrodynamics", "bem", "grid", "calibration"} <= set(tables)
    assert set(tables) - {""} == {k for k, v in ships.TOP_SCHEMA.items() if v.kind == "table"}
    sections = dict(zip(*[iter(re.split(r"^\(ship-toml-([\w-]+)\)=$", text, flags=re.M)[1:])] * 2, strict=True))
    for table, key in _schema_keys():
        body = sections[table or "top"]
        assert f"| `{key}` |" in body, (table, key)
    assert len(list(_schema_keys())) > 80


def test_every_ship_toml_key_is_described_and_nothing_else():
    described = {(t, k) for t, keys in ship_toml_docs.KEYS.items() for k in keys}
    schema = set(_schema_keys())
    assert schema - described == set(), "keys of the schema without a description in prctl/model/ship_toml_docs.py"
    assert described - schema == set(), "descriptions of keys the schema does not have"
    tables = {t for t, _ in gen_reference.ship_toml_tables()}
    assert tables <= set(ship_toml_docs.SECTIONS) and set(ship_toml_docs.SECTIONS) <= tables
    assert gen_reference.UNDESCRIBED not in gen_reference.ship_toml_markdown()


def test_required_and_choices_come_from_the_schema():
    text = gen_reference.ship_toml_markdown()
    assert re.search(r"\| `kind` \| string \| yes \| one of `\"tables\"`, `\"hull\"` \|", text)
    assert re.search(r"\| `draught_m` \| number \| yes \| `> 0` \|", text)
    assert re.search(r"\| `n_side` \| integer \|  \| `>= 4` \|", text)


TUTORIAL = DOCS / "tutorial.md"


def _tutorial_files():
    return re.findall(r"<!-- file: (\S+) -->\n```\w+\n(.*?)\n```", TUTORIAL.read_text(), re.S)


def _tutorial_commands():
    out = []
    for block in re.findall(r"```bash\n(.*?)\n```", TUTORIAL.read_text(), re.S):
        out += [line for line in block.splitlines() if line.startswith("prctl ")]
    return out


def test_tutorial_commands_parse():
    cmds = _tutorial_commands()
    assert [c.split()[1:3] for c in cmds[:3]] == [["ship", "info"], ["ship", "gz"], ["ship", "gm-waves"]]
    assert any(c.startswith("prctl chart ") for c in cmds) and any(c.startswith("prctl mpc ") for c in cmds)
    for c in cmds:
        args = build_parser().parse_args(shlex.split(c)[1:])  # an unknown option or bad value exits 2 here
        assert args.ship in ("barge", "wigley"), c
    assert {shlex.split(c)[1] for c in cmds if "--ship wigley" in c} >= {"ship", "chart", "mpc"}


def test_tutorial_ship_is_valid(tmp_path, monkeypatch):
    """The tutorial's files (the barge's and the Wigley hull's script and ship.toml), written as the tutorial says,
    make ships that load and pass the loading checks that need no hull (the hull's own checks run in the
    tutorial's commands: tests/test_tutorial.py)."""
    import tomllib

    files = dict(_tutorial_files())
    assert set(files) == {"make_offsets.py", "barge/ship.toml", "make_wigley.py", "wigley/ship.toml"}
    monkeypatch.chdir(tmp_path)
    for name in ("barge", "wigley"):
        script = "make_offsets.py" if name == "barge" else "make_wigley.py"
        exec(compile(files[script], f"tutorial {script}", "exec"), {"__name__": "__main__"})  # noqa: S102
        (tmp_path / name / "ship.toml").write_text(files[f"{name}/ship.toml"])
        ship = ships.load_ship(tmp_path / name)
        assert ship.name == name and ship.geometry_file.is_file()
        doc = tomllib.loads(files[f"{name}/ship.toml"])
        for table, keys in doc.items():
            if isinstance(keys, dict):
                for key in keys:
                    assert (table, key) in set(_schema_keys()), (table, key)
    doc = tomllib.loads(files["barge/ship.toml"])
    # the mass is the one the script's volume gives (the draught check would refuse another)
    vol = float(re.search(r"volume below T = 5.0 m: ([\d.]+) m3", TUTORIAL.read_text()).group(1))
    assert doc["loading"]["mass_kg"] == pytest.approx(1025.0 * vol, rel=1e-4)


def test_api_pages_cover_every_module_of_the_subpackages():
    # every public module of every package has its section (the core's sub-packages included; the private
    # prctl._runtime is not public API)
    import prctl

    core = [f"prctl.{m.name}" for m in pkgutil.iter_modules(prctl.__path__) if m.ispkg and not m.name.startswith("_")]
    assert sorted(core) == ["prctl.model", "prctl.plant", "prctl.seas", "prctl.simulation", "prctl.stability"]
    for package, page, some in [(p, p.split(".")[1], None) for p in core] + [
            ("prctl.hull", "hull", "prctl.hull.is_code"), ("prctl.analysis", "analysis", "prctl.analysis.validation"),
            ("prctl.mpc", "mpc", "prctl.mpc.nmpc")]:
        text = gen_reference.expand((DOCS / "reference" / "api" / f"{page}.md").read_text())
        modules = gen_reference.package_modules(package)
        assert some is None or (some in modules and len(modules) >= 8)
        assert modules, package
        for m in modules:
            assert f".. automodule:: {m}\n" in text, m
