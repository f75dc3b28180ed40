"""Lazy exports for a subpackage: its public names are listed at import and loaded on first use (PEP 562)."""

from __future__ import annotations

import importlib

__all__ = ["lazy_exports"]


def lazy_exports(package: str, where: dict[str, str]):
    """``(__getattr__, __dir__)`` for ``package`` whose public names map to the module defining each: a
    submodule's name, or a full name (``prctl.stability.floquet``) for a core module whose names the package
    re-exports."""

    def __getattr__(name: str):
        if name in where:
            mod = where[name]
            return getattr(importlib.import_module(mod if "." in mod else f".{mod}", package), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted(set(where) | {"__doc__", "__name__", "__all__"})

    return __getattr__, __dir__
