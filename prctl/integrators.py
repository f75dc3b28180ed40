"""Integrator building blocks shared by the simulator, the Floquet solver and the NMPC."""

from __future__ import annotations

import casadi as ca

__all__ = ["rk4_step"]


def rk4_step(f: ca.Function, h: float, name: str = "rk4") -> ca.Function:
    """Classical explicit Runge-Kutta step of order 4 (the paper's Section 4) with fixed step ``h`` [s].

    ``f(x, u, p) -> ẋ``; returns ``F(x, u, p) -> x(t + h)`` with u and p held over the step.
    """
    x = ca.SX.sym("x", f.size1_in(0))
    u = ca.SX.sym("u", f.size1_in(1))
    p = ca.SX.sym("p", f.size1_in(2))
    k1 = f(x, u, p)
    k2 = f(x + h / 2 * k1, u, p)
    k3 = f(x + h / 2 * k2, u, p)
    k4 = f(x + h * k3, u, p)
    return ca.Function(name, [x, u, p], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)], ["x", "u", "p"], ["xf"])


_JIT_DIR: str | None = None


def _jit_dir() -> str:
    """One private temporary folder per process for the JIT's C files and shared objects."""
    global _JIT_DIR
    if _JIT_DIR is None:
        import atexit
        import shutil
        import tempfile

        _JIT_DIR = tempfile.mkdtemp(prefix="prctl-jit-")
        atexit.register(shutil.rmtree, _JIT_DIR, True)
    return _JIT_DIR


def jit_opts(flags: tuple[str, ...] = ("-O2",)) -> dict:
    """CasADi options that JIT-compile a Function (or an nlpsol) with the system C compiler into the
    process's private JIT folder, which is removed at exit."""
    return {
        "jit": True,
        "compiler": "shell",
        "jit_cleanup": False,
        "jit_options": {"flags": list(flags), "verbose": False, "cleanup": False, "directory": _jit_dir() + "/"},
    }


def in_jit_dir(build):
    """Run ``build()`` inside the JIT's private temporary folder (where CasADi writes its C files)."""
    import os

    cwd = os.getcwd()
    os.chdir(_jit_dir())
    try:
        return build()
    finally:
        os.chdir(cwd)


def _probe_jit() -> bool:
    """True if CasADi can JIT-compile with the system C compiler (gcc/cc via the 'shell' plugin)."""
    import os
    import shutil

    if os.environ.get("PRCTL_NO_JIT"):
        return False
    if not (shutil.which("gcc") or shutil.which("cc")):
        return False
    x = ca.SX.sym("x")
    try:
        f = in_jit_dir(lambda: ca.Function("probe", [x], [2 * x], jit_opts()))
        return float(f(1.5)) == 3.0
    except Exception:  # noqa: BLE001 - any compiler failure means: no JIT here
        return False


JIT_AVAILABLE: bool | None = None


def jit_available() -> bool:
    """Whether CasADi can JIT-compile here (probed once per process)."""
    global JIT_AVAILABLE
    if JIT_AVAILABLE is None:
        JIT_AVAILABLE = _probe_jit()
    return JIT_AVAILABLE


def jit_function(name, inputs, outputs, *, compiled: bool = True) -> ca.Function:
    """``ca.Function`` JIT-compiled when ``compiled`` and a C compiler works, else interpreted (same result).

    Set the environment variable ``PRCTL_NO_JIT=1`` to never compile.
    """
    if compiled and jit_available():
        return in_jit_dir(lambda: ca.Function(name, inputs, outputs, jit_opts()))
    return ca.Function(name, inputs, outputs)
