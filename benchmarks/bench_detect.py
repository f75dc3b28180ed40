"""Benchmark: the early-warning monitor's per-sample cost and a 1 h record at 2 Hz.

Run:  .venv/bin/python benchmarks/bench_detect.py

Per-sample update times (median, mean, p99, max) of :class:`prctl.analysis.detection.Monitor` fed a noisy
resonant record (exp 1172 at 2 Hz, 1 h), and the whole-record time, against a baseline in the same process:
the same indicators recomputed from scratch over the window at every sample with scipy (sosfilt over the
window, the correlation, Welch) -- what a naive "recompute on each sample" monitor costs. Goals of issue 10:
median ≤ 50 µs per sample, 1 h at 2 Hz < 1 s.
"""

from __future__ import annotations

import time

import numpy as np
from scipy import signal

from prctl.analysis.detection import Monitor, MonitorConfig, normalised_phi2, phase_correlation, spectral_test
from prctl.analysis.monitor_eval import measure_record
from prctl.model.third_order import ShipModel
from prctl.simulation.simulator import simulate


def main():
    m = ShipModel()
    r = simulate(m, m.condition(1172), t_final=3600.0, h=0.5)
    rec = measure_record("1172", "experiment", r.time, r.states, seed=1)
    cfg = MonitorConfig()
    mon = Monitor(cfg)
    dts = np.empty(rec.time_s.size)
    t_all = time.perf_counter()
    for k, (t, a, b, c) in enumerate(zip(rec.time_s, rec.roll, rec.pitch, rec.heave, strict=True)):
        t0 = time.perf_counter()
        mon.update(t, a, b, c)
        dts[k] = time.perf_counter() - t0
    T = time.perf_counter() - t_all
    us = dts * 1e6
    print(f"monitor, {rec.time_s.size} samples (1 h at 2 Hz): {T:.3f} s in all")
    print(f"  per sample: median {np.median(us):.1f} us, mean {us.mean():.1f} us, p99 {np.percentile(us, 99):.0f} us, "
          f"max {us.max():.0f} us")
    # baseline: recompute everything over the window at every sample (first 1200 samples, extrapolated)
    nyq = np.pi * cfg.fs_hz
    sos = signal.butter(2, [cfg.band_rad_s[0] / nyq, cfg.band_rad_s[1] / nyq], btype="band", output="sos")
    nw, ns, lag = cfg.n_window, int(cfg.spectral_window_s * cfg.fs_hz), int(cfg.lag_max_s * cfg.fs_hz)
    n_b = 1200
    t0 = time.perf_counter()
    for k in range(ns, ns + n_b):
        roll, pitch = rec.roll[k - ns: k], rec.pitch[k - ns: k]
        a = normalised_phi2(roll, sos, 1 / (cfg.envelope_tau_s * cfg.fs_hz + 1))[-nw:]
        b = signal.sosfilt(sos, pitch)[-nw:]
        phase_correlation(a, b, lag)
        spectral_test(roll, pitch, cfg.fs_hz, cfg.band_rad_s)
    per = (time.perf_counter() - t0) / n_b
    print(f"  baseline (recompute over the window each sample): {per * 1e6:.0f} us per sample, "
          f"{per * rec.time_s.size:.1f} s per hour -> monitor {per * rec.time_s.size / T:.0f}x faster")


if __name__ == "__main__":
    main()
