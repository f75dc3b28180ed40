"""The generated reference pages of the documentation, as Markdown (MyST): the command line from prctl's own
argparse parser and ``ship.toml`` from prctl's own schema.

Plain Python (no Sphinx): ``docs/conf.py`` puts the text into the pages when they are read
(:func:`expand`), and ``tests/test_docs.py`` checks it without building the site. Nothing here is hand-copied:
a new option or key appears in the reference when the parser or the schema has it.
"""

from __future__ import annotations

import argparse
import re

__all__ = ["cli_markdown", "ship_toml_markdown", "ship_toml_tables", "api_markdown", "package_modules", "expand",
           "MARKERS", "subcommands"]


def _escape(text: str) -> str:
    """Text safe in a Markdown table cell (no emphasis, links, HTML or cell breaks from the help text)."""
    text = " ".join(str(text).split())
    return re.sub(r"([\\`*_\[\]<>|#])", r"\\\1", text)


def _code(text: str) -> str:
    """An inline code span (the text never holds a backtick or a pipe here; refuse rather than mangle)."""
    if "`" in text or "|" in text:
        raise ValueError(f"cannot put {text!r} in a code span of a table")
    return f"`{text}`"


# ---------------------------------------------------------------------------------------------- command line
def _subparsers(parser: argparse.ArgumentParser) -> argparse._SubParsersAction | None:
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            return a
    return None


def subcommands(parser: argparse.ArgumentParser | None = None, prefix: tuple[str, ...] = ()):
    """``[(path, parser, help)]`` of every (sub)command, depth first; ``path`` is e.g. ``("ship",)``."""
    if parser is None:
        from prctl.app.cli.parser import build_parser

        parser = build_parser()
    out = [(prefix, parser, parser.description or "")]
    sp = _subparsers(parser)
    if sp is not None:
        helps = {a.dest: a.help or "" for a in sp._choices_actions}
        for name, child in sp.choices.items():
            sub = subcommands(child, prefix + (name,))
            sub[0] = (sub[0][0], sub[0][1], helps.get(name, "") or child.description or "")
            out += sub
    return out


def _usage(parser: argparse.ArgumentParser) -> str:
    fmt = argparse.HelpFormatter(parser.prog, width=100)
    fmt.add_usage(parser.usage, parser._actions, parser._mutually_exclusive_groups)
    return fmt.format_help().strip()


def _argument(a: argparse.Action) -> str:
    """How the value is written: ``{a,b}`` for choices, the metavar, or nothing for a flag."""
    if a.nargs == 0:
        return ""
    if a.choices is not None and not isinstance(a, argparse._SubParsersAction):
        return "{" + ",".join(str(c) for c in a.choices) + "}"
    if a.metavar is not None:
        return str(a.metavar)
    return a.dest.upper() if a.option_strings else a.dest


def _default(a: argparse.Action) -> str:
    d = a.default
    if d is None or d is argparse.SUPPRESS or a.nargs == 0 or a.required:
        return ""
    if isinstance(d, list | tuple):
        d = ",".join(str(v) for v in d)
    return _code(str(d))


def _sentence(text: str) -> str:
    """A help text as a sentence: capitalised, ending with a full stop (once)."""
    text = " ".join(text.split())
    return _escape(text[0].upper() + text[1:] + ("" if text.endswith((".", "!", "?")) else "."))


def _help(a: argparse.Action) -> str:
    text = a.help or ""
    if "%(" in text:
        text = text % {**vars(a), "prog": ""}
    return _escape(text)


def cli_markdown(parser: argparse.ArgumentParser | None = None) -> str:
    """The command-line reference: every subcommand with its usage and every option with its value, default
    and help, in the parser's order."""
    cmds = subcommands(parser)
    root = cmds[0][1]
    lines = [f"Generated from `{root.prog}`'s parser (`prctl.app.cli.parser.build_parser`).", ""]
    for path, p, help_ in cmds:
        name = " ".join((root.prog,) + path)
        anchor = "cli-" + ("-".join(path) if path else "prctl")
        lines += [f"({anchor})=", f"## `{name}`", ""]
        if help_:
            lines += [_sentence(help_), ""]
        if not path and root.epilog:
            lines += [_sentence(root.epilog), ""]
        children = [c for c in cmds if len(c[0]) == len(path) + 1 and c[0][:len(path)] == path]
        if children:
            lines += ["| command | what it does |", "|---|---|"]
            for cpath, _, chelp in children:
                lines.append(f"| [{_code('prctl ' + ' '.join(cpath))}](#cli-{'-'.join(cpath)}) | {_escape(chelp)} |")
            lines.append("")
        lines += ["```text", _usage(p), "```", ""]
        rows = []
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                continue
            opt = ", ".join(a.option_strings) if a.option_strings else a.dest
            arg = _argument(a)
            required = "yes" if a.required or not a.option_strings else ""
            rows.append(f"| {_code(opt)} | {_code(arg) if arg else ''} | {required} | {_default(a)} | {_help(a)} |")
        if rows:
            lines += ["| option | value | required | default | help |", "|---|---|---|---|---|", *rows, ""]
    return "\n".join(lines)


# ------------------------------------------------------------------------------------------------- ship.toml
#: shown for a key the schema has and :mod:`prctl.model.ship_toml_docs` does not describe (``tests/test_docs.py``
#: fails then)
UNDESCRIBED = "(not described yet)"


def ship_toml_tables() -> list[tuple[str, dict | None]]:
    """``[(table, schema)]`` of a ship.toml: the top level (``""``), then every table the top level allows, each
    with its schema from :mod:`prctl.model.ships` (``HULL_SCHEMA[table]`` or ``<TABLE>_SCHEMA``), or ``None`` for an
    open table without one (``provenance``)."""
    from prctl.model import ships
    tables = [k for k, v in ships.TOP_SCHEMA.items() if v.kind == "table"]
    tables.sort(key=lambda k: (k not in ships.HULL_SCHEMA, k == "provenance"))  # the hull's tables first
    return [("", ships.TOP_SCHEMA)] + [(k, ships.HULL_SCHEMA.get(k, getattr(ships, f"{k.upper()}_SCHEMA", None)))
                                       for k in tables]


def _constraint(key) -> str:
    parts = []
    if key.positive:
        parts.append(_code("> 0"))
    if key.minimum is not None:
        parts.append(_code(f">= {key.minimum:g}"))
    if key.choices is not None:
        parts.append("one of " + ", ".join(_code(f'"{c}"' if isinstance(c, str) else str(c)) for c in key.choices))
    return "; ".join(parts)


def _key_table(schema: dict, docs: dict, links: tuple[str, ...] = ()) -> list[str]:
    rows = ["| key | type | required | allowed | meaning |", "|---|---|---|---|---|"]
    for name, key in schema.items():
        meaning = _escape(docs.get(name, UNDESCRIBED))
        if name in links:
            meaning += f" ([{_code('[' + name + ']')}](#ship-toml-{name}))"
        rows.append(f"| {_code(name)} | {key.kind} | {'yes' if key.required else ''} | {_constraint(key)} | "
                    f"{meaning} |")
    return rows + [""]


def ship_toml_markdown() -> str:
    """The ``ship.toml`` reference: every table and key of the schema (:func:`ship_toml_tables`) with its type,
    whether it is required and its allowed values (all from the schema, as the validator checks them) and its
    meaning (:mod:`prctl.model.ship_toml_docs`)."""
    from prctl.model import ship_toml_docs as d
    lines = ["Generated from the schema that checks every `ship.toml` (`prctl.model.ships.TOP_SCHEMA`, `HULL_SCHEMA` "
             "and the other `*_SCHEMA` tables, checked by `prctl._runtime.schema.check_table` when the ship is "
             "loaded): a key that is not listed here is an error, except in the open tables ("
             + ", ".join(_code(f"[{s}]") for s in d.OPEN_TABLES) + "). Units are in the key names (`_m`, `_kg`, "
             "`_m_s`, `_kg_m2`, `_kg_m3`, `_m_s2`, `_deg`, `_W`); frequencies are in rad/s.", ""]
    tables = ship_toml_tables()
    for table, schema in tables:
        anchor = f"ship-toml-{table or 'top'}"
        lines += [f"({anchor})=", f"## `[{table}]`" if table else "## Top level", ""]
        if d.SECTIONS.get(table):
            lines += [_escape(d.SECTIONS[table]), ""]
        if schema is not None:
            lines += _key_table(schema, d.KEYS.get(table, {}), tuple(t for t, _ in tables if t) if not table else ())
    return "\n".join(lines)


# ------------------------------------------------------------------------------------------------------- API
def package_modules(package: str) -> list[str]:
    """Every module of ``package`` (e.g. ``"prctl.analysis"``), by name, without importing them."""
    import importlib.util
    import pkgutil

    spec = importlib.util.find_spec(package)
    return [f"{package}.{m.name}" for m in sorted(pkgutil.iter_modules(spec.submodule_search_locations),
                                                   key=lambda m: m.name) if not m.name.startswith("_")]


def api_markdown(modules: list[str]) -> str:
    """One section per module: its docstring and its public members (autodoc, inside ``eval-rst``)."""
    return "\n".join(f"## `{m}`\n\n```{{eval-rst}}\n.. automodule:: {m}\n   :members:\n```\n" for m in modules)


#: the placeholder comments in the pages and the text that replaces each
MARKERS = {"<!-- generated: cli -->": cli_markdown, "<!-- generated: ship.toml -->": ship_toml_markdown}
_API = re.compile(r"<!-- generated: api ([\w.]+) -->")


def expand(text: str) -> str:
    """``text`` with every placeholder of :data:`MARKERS` replaced by its generated Markdown, and each
    ``<!-- generated: api PACKAGE -->`` by the API sections of every module of that package."""
    for marker, make in MARKERS.items():
        if marker in text:
            text = text.replace(marker, make())
    return _API.sub(lambda m: api_markdown(package_modules(m.group(1))), text)
