"""The persistent compile cache: same results as the interpreter, keyed by the generated source, corrupt entries
rebuilt, info/clear, and the NLP's cold-cache path (interpreted now, compiled after the background build)."""

import os
import re

import casadi as ca
import numpy as np
import pytest

from prctl._runtime.cache import CompileCache, FunctionCache

pytestmark = pytest.mark.skipif(CompileCache().compiler() is None, reason="no C compiler")


def _f(scale=2.0):
    x = ca.SX.sym("x", 3)
    return ca.Function("cache_probe", [x], [scale * ca.sin(x) + x**2])


def test_compiled_equals_interpreted_and_is_reused(tmp_path):
    c = CompileCache(tmp_path)
    f = _f()
    g = c.function(f)
    x = np.array([0.1, -2.0, 3.5])
    np.testing.assert_allclose(np.array(g(x)).ravel(), np.array(f(x)).ravel(), rtol=1e-15, atol=0)
    objs = sorted(tmp_path.glob("*.so"))
    assert len(objs) == 1
    mtime = objs[0].stat().st_mtime_ns
    c.function(_f())  # same source: loaded, not rebuilt
    assert sorted(tmp_path.glob("*.so")) == objs and objs[0].stat().st_mtime_ns == mtime
    c.function(_f(3.0))  # another source: another entry
    assert len(list(tmp_path.glob("*.so"))) == 2
    i = c.info()
    assert i.entries == 2 and i.size_bytes > 0 and i.directory == tmp_path
    assert c.clear() == 2 and c.info().entries == 0


def test_corrupt_entry_is_rebuilt(tmp_path):
    c = CompileCache(tmp_path)
    c.function(_f())
    (so,) = tmp_path.glob("*.so")
    so.write_bytes(b"not a shared object")
    g = c.function(_f())
    assert float(np.array(g([1.0, 1.0, 1.0])).ravel()[0]) == pytest.approx(2 * np.sin(1.0) + 1.0, rel=1e-15)
    assert so.stat().st_size > 1000


def test_key_depends_on_flags_and_source(tmp_path):
    c = CompileCache(tmp_path)
    assert c.key("a", ("-O1",)) != c.key("a", ("-O2",)) != c.key("b", ("-O2",))
    assert c.key("a", ("-O1",)) == c.key("a", ("-O1",))


def test_nlp_cold_cache_builds_in_the_background(tmp_path):
    x = ca.MX.sym("x", 2)
    nlp = {"x": x, "f": (x[0] - 1) ** 2 + 10 * (x[1] - x[0] ** 2) ** 2, "g": x[0] + x[1]}
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"}
    c = CompileCache(tmp_path)
    s1, compiled, so = c.nlpsol_or_build("probe", "ipopt", nlp, opts)
    assert not compiled
    r1 = s1(x0=[0, 0], lbg=-2, ubg=2)
    c.finish_builds(timeout=None)  # the tracked build, waited for (no polling)
    assert so.exists()
    s2, compiled, _ = c.nlpsol_or_build("probe", "ipopt", nlp, opts)
    assert compiled
    r2 = s2(x0=[0, 0], lbg=-2, ubg=2)
    np.testing.assert_allclose(np.array(r2["x"]), np.array(r1["x"]), rtol=1e-8)


def test_function_cache_builds_once():
    fc = FunctionCache()
    calls = []
    assert fc.get("k", lambda: calls.append(1) or 42) == 42
    assert fc.get("k", lambda: calls.append(1) or 43) == 42
    assert calls == [1] and "k" in fc and len(fc) == 1


def test_background_build_never_outlives_its_owner(tmp_path):
    """The cold-cache compile is a tracked child: finish_builds(0) stops it and its compiler (process group) and
    removes its temporary files and marker; nothing keeps running after its owner (the CLI waits or stops, the
    interpreter's exit stops)."""
    from prctl._runtime.cache import jit_available

    if not jit_available():
        pytest.skip("no C compiler: no background build")
    x = ca.MX.sym("x", 2)
    nlp = {"x": x, "f": (x[0] - 2) ** 2 + 5 * (x[1] - x[0] ** 2) ** 2}
    c = CompileCache(tmp_path)
    _, compiled, so = c.nlpsol_or_build("probe2", "ipopt", nlp, {"ipopt.print_level": 0, "print_time": False,
                                                                "ipopt.sb": "yes"})
    assert not compiled and c.building
    pids = [p.pid for p, _ in c._builds]
    c.finish_builds(timeout=0.0)
    assert not c.building
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.killpg(pid, 0)
    assert not list(tmp_path.glob(".*")) and not list(tmp_path.glob("*.building"))


def test_a_compile_says_so_before_and_while_it_runs_and_a_cached_one_says_nothing(tmp_path, monkeypatch):
    """A cache miss announces the compile (what, for which subject, the estimate from the generated source's size,
    where it is cached), says how far it is every HEARTBEAT_S, and when it is done; a hit says nothing."""
    import prctl._runtime.cache as pc

    monkeypatch.setattr(pc, "ANNOUNCE_MIN_S", 0.0)  # the probe is tiny: announce it anyway
    monkeypatch.setattr(pc, "HEARTBEAT_S", 0.01)
    lines = []
    prev = pc.set_notices(lines.append, subject="the probe ship")
    sources = []
    real = pc._compile_notice
    monkeypatch.setattr(pc, "_compile_notice", lambda name, source, *a, **k: (sources.append(source),
                                                                             real(name, source, *a, **k))[1])
    try:
        c = CompileCache(tmp_path)
        c.function(_f())
        assert lines[0].startswith("compiling cache_probe of the probe ship once: ") and str(tmp_path) in lines[0]
        n_bytes = float(re.search(r"([\d.]+) MB of C", lines[0]).group(1)) * 1e6
        # the estimate of the probe's generated source (its size to the line's rounding), per function
        src = sources[-1]
        assert abs(len(src) - n_bytes) <= 5e3
        est = pc.compile_estimate_s(len(src), ('-O2',), function_bytes=pc.function_sizes(src))
        assert f"about {pc.duration(est)}" in lines[0]
        assert any(ln.startswith("compiling cache_probe: ") for ln in lines[1:-1])  # the heartbeat
        assert lines[-1].startswith("compiled cache_probe in ")
        n = len(lines)
        c.function(_f())  # from the cache: silent
        assert len(lines) == n
    finally:
        pc.set_notices(*prev)
    assert pc.compile_estimate_s(1_000_000, ("-O1",)) == pc.GCC_S_AT_1MB["-O1"]
    # the measurements the constants come from (prctl/_runtime/cache.py), within 25 %
    assert pc.compile_estimate_s(2_190_000, ("-O2",)) == pytest.approx(156, rel=0.25)
    assert pc.compile_estimate_s(1_790_000, ("-O1",)) <= 29 * 1.25


def test_ticker_is_silent_for_a_short_job_and_extrapolates_a_long_one(monkeypatch):
    from prctl._runtime.cache import Ticker

    lines = []
    t = Ticker("job", 4, "parts", every=3600.0, say=lines.append)
    for k in range(1, 5):
        t(k)
    assert lines == []  # shorter than `every`: nothing, not even the end
    t = Ticker("job", 4, "parts", every=0.0, say=lines.append)
    for k in range(1, 5):
        t(k)
    assert [ln.split(",")[0] for ln in lines] == ["job: 1/4 parts", "job: 2/4 parts", "job: 3/4 parts",
                                                  "job: 4/4 parts"]
    assert "left)" in lines[0] and "left" not in lines[-1]


def test_the_cli_prints_notices_on_stderr_unless_quiet(capsys):
    """run_command sets the notice sink for the command (stderr; none with --quiet) and restores it afterwards."""
    import argparse

    import prctl._runtime.cache as pc
    from prctl.app.cli import run_command

    for quiet in (False, True):
        args = argparse.Namespace(quiet=quiet, func=lambda a: pc.notice("a long job") or 0)
        assert run_command(args) == 0
        out, err = capsys.readouterr()
        assert out == "" and (err == "" if quiet else re.fullmatch(r"\[\+\d+ s\] a long job\n", err))
    pc.notice("after the command")
    assert capsys.readouterr().err == ""


def test_waiting_for_the_background_build_says_how_long(tmp_path, monkeypatch):
    import prctl._runtime.cache as pc

    if not pc.jit_available():
        pytest.skip("no C compiler: no background build")
    monkeypatch.setattr(pc, "HEARTBEAT_S", 0.01)
    x = ca.MX.sym("x", 2)
    c = CompileCache(tmp_path)
    _, compiled, so = c.nlpsol_or_build("probe3", "ipopt", {"x": x, "f": (x[0] - 3) ** 2 + x[1] ** 2},
                                        {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"})
    waited = []
    assert c.finish_builds(timeout=None, progress=waited.append) == 0
    assert so.exists() and waited and waited == sorted(waited)  # the build (about a second) was waited for, said


def test_heartbeat_speaks_only_in_a_long_silence(monkeypatch):
    import time

    import prctl._runtime.cache as pc

    monkeypatch.setattr(pc, "HEARTBEAT_S", 0.05)
    lines = []
    with pc.Heartbeat(lambda el: f"busy {el:.2f}", say=lines.append) as hb:
        for _ in range(10):  # steps shorter than the heartbeat, each reported: silent
            time.sleep(0.01)
            hb.beat()
        assert lines == []
        time.sleep(0.3)  # one long step: the thread speaks, with the time since the last beat growing
    assert len(lines) >= 3
    el = [float(ln.split()[1]) for ln in lines]
    assert el == sorted(el) and el[0] >= 0.05


def test_compile_estimate_is_per_function():
    """gcc's superlinear cost is per function: a source of two equal functions is estimated at 2 x (1/2)^1.4 =
    0.76 of one body of the same size, and the sizes found are those of the definitions (CasADi's style)."""
    import prctl._runtime.cache as pc

    body = "  a = b * c;\n" * 40000
    src = ("#include <math.h>\n" + f"static int casadi_f0(const casadi_real** arg, casadi_real** res) {{\n{body}}}\n"
           + f"CASADI_SYMBOL_EXPORT int f(const casadi_real** arg, casadi_real** res) {{\n{body}}}\n")
    sizes = pc.function_sizes(src)
    assert len(sizes) == 2 and abs(sizes[0] - sizes[1]) <= 20 and sum(sizes) == len(src) - len("#include <math.h>\n")
    one = pc.compile_estimate_s(len(src), ("-O2",))
    split = pc.compile_estimate_s(len(src), ("-O2",), function_bytes=sizes)
    assert split == pytest.approx(one * 2 * 0.5**pc.GCC_EXPONENT, rel=1e-3)
    assert pc.compile_estimate_s(len(src), ("-O2",), function_bytes=[]) == one  # no function found: one body
