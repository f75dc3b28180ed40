"""Lazy exports for a subpackage: its public names are listed at import and loaded on first use (PEP 562)."""

from __future__ import annotations

import importlib

__all__ = ["lazy_exports"]


def lazy_exports(package: str, where: dict[str, str]):
    """``(__getattr__, __dir__)`` for ``package`` whose public names map to the submodule defining each."""

    def __getattr__(name: str):
        if name in where:
            return getattr(importlib.import_module(f".{where[name]}", package), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted(set(where) | {"__doc__", "__name__", "__all__"})

    return __getattr__, __dir__
