"""Persistent compile cache for CasADi Functions and NLP solvers, and the per-model Function cache.

Compiling generated C code takes seconds to tens of seconds (an NMPC's NLP: 7-30 s); the same model
always generates the same C code, so the shared object is kept in a user cache folder and reused by every
later process. The key is a SHA-256 of

* the generated C source (so any change of the model, horizon or options gives a new entry),
* the compiler's path and ``--version`` line, the flags, and
* CasADi's version.

An entry that fails to load (truncated, corrupt, built by another ABI) is deleted and rebuilt. Nothing
changes the process's working directory: sources and objects are written by path, a new object first
under a unique temporary name and then renamed into place (atomic, so concurrent processes and dask
worker threads may build the same entry safely).

A job this cache saves later runs from (a compile here, a BEM solve in :mod:`prctl.hull.ship`) says what it does
before it starts, and how far it is while it runs, through :func:`notice` (silent unless a sink is set:
the CLI sets one on stderr unless ``--quiet``); a result from the cache says nothing.

Environment: ``PRCTL_CACHE_DIR`` (folder; default ``platformdirs.user_cache_dir("prctl")/jit``),
``PRCTL_NO_JIT=1`` (never compile: CasADi's virtual machine, same results, slower).
"""

from __future__ import annotations

import hashlib
import os
import re
import shlex
import shutil
import subprocess
import threading
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

__all__ = ["CompileCache", "FunctionCache", "compile_cache", "jit_available", "CacheInfo", "cache_folder", "notice",
           "set_notices", "compile_estimate_s", "function_sizes", "duration", "HEARTBEAT_S", "Ticker", "Heartbeat"]


# ---------------------------------------------------------------------- notices of long first-time jobs
#: seconds between the progress lines of a job that would otherwise be silent (a compile, a BEM frequency)
HEARTBEAT_S = 8.0
#: gcc's time for CasADi-generated C grows faster than its size (one long function body): t = a x MB^GCC_EXPONENT
#: [s], with a per optimisation flag fitted through compiles measured with a cold cache on this project's 2-core
#: machine while another job used the second core: at -O2 the estimator's prediction of a first ``prctl mpc --ship
#: s175 --omega 0.5935 --U 3.2 --A-w 1.2 --actuator tank --t-final 400`` (2.19 MB, 156 s) and the period map and
#: Newton map of a first ``prctl chart`` (0.08 and 0.11 MB, 1-2 s): exponent 1.4, a = 52 s; at -O1 the NMPC's NLP
#: (1.79 MB, niced, in the background, done within 29 s of its start) with the same exponent: a = 13 s. With the
#: second core idle the same 2.19 MB took 95 s: the estimate is the loaded machine's (an upper end).
GCC_EXPONENT = 1.4
GCC_S_AT_1MB = {"-O1": 13.0, "-O2": 52.0}
#: a compile estimated shorter than this is not announced (it is not a long job; its heartbeat still runs)
ANNOUNCE_MIN_S = 3.0
#: what the generated functions are, by name prefix (for the notices)
_WHAT = (("nlp_nmpc", "the NMPC's NLP"), ("plant_step", "the closed loop's plant"),
         ("ekf_predict", "the estimator's prediction"), ("rk4_batch", "the simulator"),
         ("hull_monodromy", "the hull model's period map (Floquet)"), ("period_map", "the period map (Floquet)"),
         ("sea_series", "the irregular-sea simulator"), ("sea_stats", "the irregular-sea statistics"),
         ("sea_plant_step", "the irregular-sea plant"), ("newton_map", "the periodic-orbit Newton map"),
         ("calibration_batch", "the calibration's simulator"))

_SINK: Callable[[str], None] | None = None
_SUBJECT: str | None = None


def set_notices(sink: Callable[[str], None] | None, subject: str | None = None):
    """Send the notices of long first-time jobs to ``sink`` (a callable taking one line; None: silent, the default
    for a library) naming ``subject`` (e.g. the ship); returns the previous (sink, subject)."""
    global _SINK, _SUBJECT
    prev = (_SINK, _SUBJECT)
    _SINK, _SUBJECT = sink, subject
    return prev


def notice(text: str) -> None:
    """One line about a long job to the sink of :func:`set_notices` (nothing without one)."""
    if _SINK is not None:
        _SINK(text)


def duration(seconds: float) -> str:
    """A duration as a person says it: "40 s", "3 min" (whole minutes from 90 s)."""
    return f"{seconds:.0f} s" if seconds < 90 else f"{seconds / 60:.0f} min"


class Ticker:
    """``tick(k)`` after k of ``n`` parts of a long job: a notice ``label: k/n unit, 12 s (about 3 min left)`` when
    ``every`` seconds have passed since the last one (the time left extrapolated from the parts done), and at the
    end if any was said before (``always_end``: at the end in any case). A job shorter than ``every`` says nothing.
    ``n`` may be set later (``tick.n = ...``) where the job learns it only once started."""

    def __init__(self, label: str, n: int = 1, unit: str = "", *, every: float = HEARTBEAT_S, say=None,
                 always_end: bool = False):
        self.label, self.n, self.unit, self.every = label, n, unit, every
        self.say = say if say is not None else notice
        self.t0 = self.last = time.monotonic()
        self.said = always_end

    def __call__(self, k: int, n: int | None = None) -> None:
        if n is not None:
            self.n = n
        now = time.monotonic()
        end = k >= self.n
        if (end and not self.said) or (not end and now - self.last < self.every):
            return
        self.last, self.said = now, True
        el = now - self.t0
        left = f" (about {duration(el / k * (self.n - k))} left)" if 0 < k < self.n else ""
        self.say(f"{self.label}: {k}/{self.n}{' ' + self.unit if self.unit else ''}, {el:.0f} s{left}")


class Heartbeat:
    """``with Heartbeat(text) as hb:`` around a long loop whose single steps may themselves be long (a BEM
    frequency on a fine mesh): a daemon thread says ``text(seconds since the last beat)`` whenever
    :data:`HEARTBEAT_S` pass without ``hb.beat()`` (called by the loop after each step, where it reports itself).
    The thread runs while the step's numerical code releases the GIL (capytaine's solves do: measured)."""

    def __init__(self, text: Callable[[float], str], *, say=None):
        self.text, self.say = text, say if say is not None else notice
        self._stop = threading.Event()
        self._beat = self._said = time.monotonic()

    def beat(self) -> None:
        self._beat = self._said = time.monotonic()

    def _run(self) -> None:
        while not self._stop.wait(HEARTBEAT_S / 16):  # within half a second of the heartbeat
            now = time.monotonic()
            if now - self._said >= HEARTBEAT_S:
                self._said = now
                self.say(self.text(now - self._beat))

    def __enter__(self):
        self.beat()
        self._thread = threading.Thread(target=self._run, name="prctl-heartbeat", daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()
        return False


def compile_estimate_s(n_bytes: int, flags: tuple[str, ...], *, function_bytes=None, data_bytes: int = 0) -> float:
    """gcc's time for ``n_bytes`` of generated C code at ``flags`` [s]: :data:`GCC_S_AT_1MB` x MB^:data:`GCC_EXPONENT`
    for one function body; with ``function_bytes`` (the sizes of its functions, :func:`function_sizes`) the sum of
    that over the functions, since gcc's superlinear cost is per function: the S175 hull model's simulator, 0.92 MB
    in 51 functions of at most 0.10 MB, compiled in 8 s where one body of its size would take 46 s (this estimate: 16
    s); one-body sources (the Newton and period maps) keep the calibrated value. Plus :data:`GCC_S_PER_MB_DATA` per
    MB of ``data_bytes`` (constant arrays, :func:`source_sizes`)."""
    a, k = GCC_S_AT_1MB[_level(flags)], GCC_EXPONENT
    data = GCC_S_PER_MB_DATA * data_bytes / 1e6
    if function_bytes is None:
        return a * (n_bytes / 1e6) ** k + data
    sizes = [int(b) for b in function_bytes]
    rest = max(0, int(n_bytes) - sum(sizes))
    return sum(a * (b / 1e6) ** k for b in [*sizes, rest]) + data


_FUNCTION_START = re.compile(r"^(?:static |CASADI_SYMBOL_EXPORT )?\w[\w ]*\*? ?\w+\([^;{]*\)\s*\{", re.M)


def function_sizes(source: str) -> list[int]:
    """Byte sizes of the top-level function definitions of CasADi-generated C ``source`` (each from its opening
    line to the next one's; what precedes the first is not counted)."""
    starts = [m.start() for m in _FUNCTION_START.finditer(source)]
    return [b - a for a, b in zip(starts, [*starts[1:], len(source)], strict=True)]


#: gcc's time per MB of generated constant arrays (a table of numbers: linear in its size, not the code's rate;
#: measured 24 MB of doubles in 6 s at -O2 on this project's machine)
GCC_S_PER_MB_DATA = 0.25
_DATA = re.compile(r"static const casadi_real casadi_c\d+\[\d+\] =\s*\{[^}]*\};")


def source_sizes(source: str) -> tuple[int, int]:
    """(code, data) bytes of a generated C source: the constant arrays of numbers (e.g. the hull model's sectional
    tables) apart, since gcc reads them at a far lower cost per byte than code."""
    data = sum(m.end() - m.start() for m in _DATA.finditer(source))
    return len(source) - data, data


def _level(flags) -> str:
    return "-O1" if "-O1" in flags else "-O2"


def _what(name: str) -> str:
    for prefix, what in _WHAT:
        if name.startswith(prefix):
            return what
    return name


def _compile_notice(name: str, source: str, flags, where: Path, *, background: bool = False) -> float:
    n_bytes, data_bytes = source_sizes(source)
    if data_bytes < 100_000:  # a few constants: counted as code (the size the estimate was fitted to)
        n_bytes, data_bytes = n_bytes + data_bytes, 0
        code = source
    else:  # the functions' sizes without the constant arrays (counted at the data rate)
        code = _DATA.sub("", source)
    est = compile_estimate_s(n_bytes, flags, function_bytes=function_sizes(code), data_bytes=data_bytes)
    if est >= ANNOUNCE_MIN_S:
        of = f" of {_SUBJECT}" if _SUBJECT else ""
        how = ("in the background (meanwhile this run solves it interpreted, slower; later runs start compiled)"
               if background else "once")
        data = f" and {data_bytes / 1e6:.2f} MB of constants" if data_bytes else ""
        notice(f"compiling {_what(name)}{of} {how}: {n_bytes / 1e6:.2f} MB of C{data}, about {duration(est)} (the "
               f"size of its functions x gcc's measured rate); cached afterwards in {where}")
    return est


def cache_folder(env: str, sub: str) -> Path:
    """The folder named by the environment variable ``env``, else ``sub`` in the user cache folder of prctl."""
    value = os.environ.get(env)
    if value:
        return Path(value)
    import platformdirs

    return Path(platformdirs.user_cache_dir("prctl")) / sub


def _default_dir() -> Path:
    return cache_folder("PRCTL_CACHE_DIR", "jit")


@dataclass(kw_only=True, frozen=True)
class CacheInfo:
    """What the compile cache holds: folder, number of shared objects and their total size [bytes]."""

    directory: Path
    entries: int
    size_bytes: int
    compiler: str | None


class CompileCache:
    """A folder of compiled shared objects keyed by a hash of their C source, compiler, flags and CasADi.

    Parameters
    ----------
    directory : path, optional
        Where the objects live (default: ``$PRCTL_CACHE_DIR`` or the user cache folder).
    """

    def __init__(self, directory: str | Path | None = None):
        self._dir = Path(directory) if directory is not None else None
        self._compiler: tuple[str, str] | None | bool = False  # False = not probed yet
        self._builds: list = []  # (Popen, temporary files) of this process's background builds

    def _path(self) -> Path:
        return self._dir if self._dir is not None else _default_dir()

    @property
    def directory(self) -> Path:
        """The cache folder (created if missing)."""
        d = self._path()
        d.mkdir(parents=True, exist_ok=True)
        return d

    @staticmethod
    def _compile_cmd(cc: str, src: Path, obj: Path, flags: tuple[str, ...]) -> list[str]:
        return [cc, "-shared", "-fPIC", *flags, str(src), "-o", str(obj), "-lm"]

    # ------------------------------------------------------------------ compiler
    def compiler(self) -> tuple[str, str] | None:
        """(path, version line) of the C compiler, or None where there is none or ``PRCTL_NO_JIT`` is set."""
        if os.environ.get("PRCTL_NO_JIT"):
            return None
        if self._compiler is False:
            cc = shutil.which("gcc") or shutil.which("cc")
            if cc is None:
                self._compiler = None
            else:
                try:
                    v = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=30, check=True)
                    self._compiler = (cc, v.stdout.splitlines()[0] if v.stdout else "")
                except (OSError, subprocess.SubprocessError):
                    self._compiler = None
        return self._compiler

    def available(self) -> bool:
        """Whether compiled code can be built here (a C compiler works and the cache folder is writable)."""
        if self.compiler() is None:
            return False
        try:
            x = ca.SX.sym("x")
            f = self.function(ca.Function("prctl_probe", [x], [2 * x]))
            return float(f(1.5)) == 3.0
        except Exception:  # noqa: BLE001 - any failure means: no compiled code here
            return False

    def key(self, source: str, flags: tuple[str, ...]) -> str:
        cc = self.compiler()
        h = hashlib.sha256()
        for part in (source, repr(cc), " ".join(flags), ca.__version__):
            h.update(part.encode())
            h.update(b"\0")
        return h.hexdigest()[:32]

    # ------------------------------------------------------------------ building
    def shared_object(self, name: str, source: str, flags: tuple[str, ...] = ("-O2",)) -> Path:
        """The shared object compiled from ``source`` (built now if the cache does not hold it)."""
        cc = self.compiler()
        if cc is None:
            raise RuntimeError("no C compiler (or PRCTL_NO_JIT is set)")
        key = self.key(source, flags)
        so = self.directory / f"{name}-{key}.so"
        if so.exists():
            return so
        tmp = self.directory / f".{name}-{key}-{uuid.uuid4().hex}"
        src = tmp.with_suffix(".c")
        obj = tmp.with_suffix(".so")
        try:
            src.write_text(source)
            self._run_compiler(name, self._compile_cmd(cc[0], src, obj, flags), source, flags)
            os.replace(obj, so)
        finally:
            src.unlink(missing_ok=True)
            obj.unlink(missing_ok=True)
        return so

    def _run_compiler(self, name: str, cmd: list[str], source: str, flags) -> None:
        """Run the compiler (at most 1800 s), announced when it is estimated long, with a line every
        :data:`HEARTBEAT_S` while it runs, and the time it took."""
        est = _compile_notice(name, source, flags, self.directory)
        n_bytes = len(source)
        t0 = time.monotonic()
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        while True:
            try:
                out, err = proc.communicate(timeout=HEARTBEAT_S)
                break
            except subprocess.TimeoutExpired:
                el = time.monotonic() - t0
                if el > 1800:
                    proc.kill()
                    proc.communicate()
                    raise subprocess.TimeoutExpired(cmd, 1800) from None
                notice(f"compiling {_what(name)}: {el:.0f} s" + (
                    "" if est < 1 else f" of about {duration(est)}" if el <= est else
                    f" (estimated {duration(est)}: this machine is busier than the one measured)"))
        if proc.returncode:
            raise subprocess.CalledProcessError(proc.returncode, cmd, out, err)
        el = time.monotonic() - t0
        if est >= ANNOUNCE_MIN_S or el >= HEARTBEAT_S:
            notice(f"compiled {_what(name)} in {el:.0f} s ({n_bytes / 1e6:.2f} MB of C, {' '.join(flags)})")

    def _load(self, name: str, source: str, flags, loader):
        for attempt in range(2):
            so = self.shared_object(name, source, flags)
            try:
                return loader(str(so))
            except RuntimeError:
                if attempt:  # rebuilt and still unloadable: a real failure
                    raise
                so.unlink(missing_ok=True)  # corrupt entry: rebuild once
        raise AssertionError("unreachable")

    def function(self, f: ca.Function, flags: tuple[str, ...] = ("-O2",)) -> ca.Function:
        """The compiled twin of ``f`` (same name, inputs and outputs; evaluation only, no derivatives)."""
        cg = ca.CodeGenerator(f"{f.name()}.c", {"with_header": False})
        cg.add(f)
        return self._load(f.name(), cg.dump(), flags, lambda so: ca.external(f.name(), so))

    def nlpsol_or_build(self, name: str, plugin: str, nlp: dict, opts: dict, flags: tuple[str, ...] = ("-O1",)):
        """``(solver, compiled, so_path)``: the compiled solver when the cache holds it; otherwise the
        interpreted solver at once, while the C compiler builds the cache entry in a background process of
        this one (niced, tracked: :meth:`finish_builds` waits for it or stops it, and it is stopped when the
        interpreter exits, so it never outlives its command), so the next run starts compiled.
        :meth:`load_nlpsol` loads ``so_path`` once it exists.
        """
        plain = ca.nlpsol(name, plugin, nlp, opts)
        source = self._nlp_source(plain)
        so = self.directory / f"nlp_{name}-{self.key(source, flags)}.so"
        if so.exists():
            try:
                return self.load_nlpsol(name, plugin, so, opts), True, so
            except RuntimeError:
                so.unlink(missing_ok=True)  # corrupt entry: rebuilt below
        self._spawn_build(so, source, flags)
        return plain, False, so

    @staticmethod
    def load_nlpsol(name: str, plugin: str, so: Path, opts: dict):
        return ca.nlpsol(name, plugin, str(so), opts)

    @staticmethod
    def _nlp_source(plain) -> str:
        cg = ca.CodeGenerator("nlp.c", {"with_header": False})
        cg.add(plain.oracle())
        for fname in plain.get_function():
            g = plain.get_function(fname)
            if g.name() == fname:  # derived functions; a user's own (e.g. hess_lag) keeps its name
                cg.add(g)
        return cg.dump()

    def _spawn_build(self, so: Path, source: str, flags: tuple[str, ...]) -> None:
        cc = self.compiler()
        if cc is None:
            return
        mark = so.with_suffix(".building")
        try:  # one build per entry at a time: a fresh marker means another process is building it
            if time.time() - mark.stat().st_mtime < 1800:
                return
        except FileNotFoundError:
            pass
        mark.write_text(str(os.getpid()))
        _compile_notice(so.stem.rsplit("-", 1)[0], source, flags, so.parent, background=True)
        tmp = so.parent / f".{so.stem}-{uuid.uuid4().hex}"
        src, obj = tmp.with_suffix(".c"), tmp.with_suffix(".so")
        src.write_text(source)
        q = shlex.quote
        build = " ".join(q(a) for a in self._compile_cmd(cc[0], src, obj, flags))
        # niced, so that it takes the spare core and not the run's
        cmd = (f"nice -n 19 {build} && mv -f {q(str(obj))} {q(str(so))}; "
               f"rm -f {q(str(src))} {q(str(obj))} {q(str(mark))}")
        # its own process group, so that stopping it stops the compiler it started too
        proc = subprocess.Popen(["sh", "-c", cmd], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, start_new_session=True)
        self._builds.append((proc, (src, obj, mark)))
        _register_exit_hook(self)

    @property
    def building(self) -> bool:
        """Whether a background build of this process is still running (timings taken now are perturbed)."""
        return any(p.poll() is None for p, _ in self._builds)

    def finish_builds(self, timeout: float | None = 600.0, progress=None) -> int:
        """Wait up to ``timeout`` s for this process's background builds, then stop what still runs (its whole
        process group, waiting until none of it is left) and remove its temporary files; returns how many were
        stopped. ``progress(seconds waited)`` every :data:`HEARTBEAT_S` while it waits."""
        t0 = time.monotonic()
        deadline = None if timeout is None else t0 + timeout
        stopped = 0
        for proc, files in self._builds:
            try:
                while True:
                    left = None if deadline is None else max(0.0, deadline - time.monotonic())
                    try:
                        proc.wait(left if progress is None else HEARTBEAT_S if left is None else min(left, HEARTBEAT_S))
                        break
                    except subprocess.TimeoutExpired:
                        if progress is None or (deadline is not None and time.monotonic() >= deadline):
                            raise
                        progress(time.monotonic() - t0)
            except subprocess.TimeoutExpired:
                _stop_group(proc)
                stopped += 1
                for f in files:
                    f.unlink(missing_ok=True)
        self._builds.clear()
        return stopped

    # ------------------------------------------------------------------ housekeeping
    def info(self) -> CacheInfo:
        d = self._path()
        objs = sorted(d.glob("*.so")) if d.exists() else []
        cc = self.compiler()
        return CacheInfo(directory=d, entries=len(objs), size_bytes=sum(p.stat().st_size for p in objs),
                         compiler=None if cc is None else cc[1])

    def clear(self) -> int:
        """Remove every cached object; returns how many were removed."""
        d = self._path()
        n = 0
        if d.exists():
            for p in list(d.glob("*.so")) + list(d.glob("*.building")) + list(d.glob(".*")):
                if p.is_file():
                    p.unlink(missing_ok=True)
                    n += p.suffix == ".so"
        return n


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _stop_group(proc: subprocess.Popen) -> None:
    """Stop a build's whole process group (the shell and the compiler it started) and return only when none of
    it is left: SIGTERM, then SIGKILL after 5 s."""
    import signal

    for sig, grace in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            pass
        proc.wait()
        deadline = time.monotonic() + grace
        while _group_alive(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.01)
        if not _group_alive(proc.pid):
            return


_WITH_BUILDS: list = []


def _stop_all_builds() -> None:
    for c in _WITH_BUILDS:
        c.finish_builds(timeout=0.0)


def _register_exit_hook(cache: CompileCache) -> None:
    """Stop (not wait for) background builds when the interpreter exits: a library user's process leaves none."""
    if not _WITH_BUILDS:
        import atexit

        atexit.register(_stop_all_builds)
    if cache not in _WITH_BUILDS:
        _WITH_BUILDS.append(cache)


_DEFAULT = CompileCache()
_AVAILABLE: bool | None = None


def compile_cache() -> CompileCache:
    """The process's compile cache (folder from ``PRCTL_CACHE_DIR`` or the user cache folder)."""
    return _DEFAULT


def jit_available() -> bool:
    """Whether compiled code can be used here (probed once per process; ``PRCTL_NO_JIT`` always says no)."""
    global _AVAILABLE
    if os.environ.get("PRCTL_NO_JIT"):
        return False
    if _AVAILABLE is None:
        _AVAILABLE = _DEFAULT.available()
    return _AVAILABLE


class FunctionCache:
    """Functions built for one model, keyed by what they depend on (step, horizon, method ...).

    ``cache.get(key, build)`` returns the stored object or calls ``build()`` once and stores it.
    Thread-safe; shared by the simulator, the Floquet analysis and the controllers of that model.
    """

    def __init__(self):
        self._store: dict = {}
        self._lock = threading.RLock()

    def get(self, key, build: Callable[[], object]):
        with self._lock:
            if key not in self._store:
                self._store[key] = build()
            return self._store[key]

    def __contains__(self, key) -> bool:
        return key in self._store

    def __len__(self) -> int:
        return len(self._store)

    def clear(self) -> None:
        with self._lock:
            self._store.clear()
