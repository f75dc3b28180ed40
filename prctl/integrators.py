"""Integrator building blocks shared by the simulator, the Floquet solver and the NMPC."""

from __future__ import annotations

import casadi as ca

from .cache import compile_cache, jit_available

__all__ = ["rk4_step", "jit_function", "jit_available", "symbol_type", "FAST_FLAGS"]

#: compiler flags for the simulator's large batches: the same arithmetic as ``-O2`` alone (no fast-math), but the
#: generated helpers (``casadi_sq``, ``casadi_fabs``, ...) inlined instead of called through the shared object's
#: procedure linkage table (``-fno-semantic-interposition``), and sin and cos of one argument one ``sincos`` call,
#: ``sqrt`` one instruction (``-fno-math-errno``: the generated code never reads ``errno``). Measured on the hull
#: model's batches: 2-3x faster (benchmarks/bench_hull_rhs.py)
FAST_FLAGS = ("-O2", "-fno-semantic-interposition", "-fno-math-errno")


def symbol_type(f: ca.Function):
    """``casadi.SX`` for an SX Function, else ``casadi.MX`` (a model with mapped or called sub-Functions stays MX,
    where SX would unroll it): the symbols to call ``f`` with in a larger graph."""
    return ca.SX if f.is_a("SXFunction") else ca.MX


def rk4_step(f: ca.Function, h: float, name: str = "rk4") -> ca.Function:
    """Classical explicit Runge-Kutta step of order 4 (the paper's Section 4) with fixed step ``h`` [s].

    ``f(x, u, p) -> ẋ``; returns ``F(x, u, p) -> x(t + h)`` with u and p held over the step.
    """
    sym = symbol_type(f)
    x = sym.sym("x", f.size1_in(0))
    u = sym.sym("u", f.size1_in(1))
    p = sym.sym("p", f.size1_in(2))
    k1 = f(x, u, p)
    k2 = f(x + h / 2 * k1, u, p)
    k3 = f(x + h / 2 * k2, u, p)
    k4 = f(x + h * k3, u, p)
    return ca.Function(name, [x, u, p], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)], ["x", "u", "p"], ["xf"])


def jit_function(name, inputs, outputs, *, compiled: bool = True, flags: tuple[str, ...] = ("-O2",)) -> ca.Function:
    """``ca.Function`` compiled to C when ``compiled`` and a C compiler works, else interpreted (same result).

    The compiled object comes from the persistent :func:`~prctl.cache.compile_cache` (built once per
    generated source, then reused by every process). A compiled Function evaluates only (no derivatives);
    build derivatives from the symbolic graph. ``PRCTL_NO_JIT=1`` never compiles.
    """
    f = ca.Function(name, inputs, outputs)
    if compiled and jit_available():
        return compile_cache().function(f, flags)
    return f
