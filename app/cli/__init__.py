"""Command-line interface of prctl.

Each subcommand parses, checks every argument (and the output folder) before any compile or computation,
calls one library function and writes into ``--out``. Errors are one line ``prctl: error: ...`` on stderr,
never a traceback. Exit codes: 0 ok, 1 runtime failure, 2 bad input, 3 partial (a sweep or report with
failed points or sections; the count is in the last line).
"""

from __future__ import annotations

import sys

from prctl.errors import PrctlError

from .common import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_OK, EXIT_PARTIAL, figure_formats, finish_builds, ship_check
from .parser import build_parser

__all__ = ["main", "build_parser", "EXIT_OK", "EXIT_FAILURE", "EXIT_BAD_INPUT", "EXIT_PARTIAL"]


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return run_command(args)
    finally:
        finish_builds(wait=not getattr(args, "_interrupted", False), quiet=getattr(args, "quiet", False))


def run_command(args) -> int:
    from prctl._runtime.cache import set_notices

    from ..progress import notices

    previous = set_notices(None)
    try:
        ship_check(args)  # an impossible ship (or loading condition) is an error before any command's work
        if hasattr(args, "format"):  # so is a figure format no figure writer knows (the command reads it again)
            figure_formats(args.format)
        # long first-time jobs (compiles, BEM solves) say so on stderr, unless --quiet
        set_notices(None if getattr(args, "quiet", False) else notices(), subject=_ship_name(args))
        return args.func(args)
    except PrctlError as exc:
        print(f"prctl: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        print(f"prctl: error: {exc.strerror or exc} ({exc.filename or ''})", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        args._interrupted = True
        print("prctl: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - a runtime failure is one line, never a traceback
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        print(f"prctl: error: runtime failure: {type(exc).__name__}: {msg[:300]}", file=sys.stderr)
        return EXIT_FAILURE
    finally:
        set_notices(*previous)


def _ship_name(args) -> str | None:
    """The name of the command's ship (checked by ship_check already), for the notices; None without one."""
    if not hasattr(args, "ship"):
        return None
    from prctl.model.ships import load_ship

    try:
        return load_ship(getattr(args, "ship", None)).name
    except Exception:  # noqa: BLE001 - the command itself reports a ship it cannot load
        return None


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
