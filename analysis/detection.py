"""Early warning of parametric roll from measured motions, after Galeazzi, Blanke & Poulsen (2013), "Early
detection of parametric roll resonance on container ships", IEEE Trans. Control Syst. Technol. 21(2).

The physics (the paper's Sec. II-III): in principal parametric resonance roll oscillates at half the encounter
frequency, φ = a cos(ω_e t/2 + α), so φ² = a²/2 (1 + cos(ω_e t + 2α)) oscillates at ω_e, the frequency of
pitch and heave, and is phase-locked to them. A directly forced roll at ω_e puts φ² at 2ω_e instead,
uncorrelated with pitch at ω_e. The detectors use only measured roll, pitch (or heave) and time:

* **spectral** (the paper's frequency-domain detector): over ``spectral_window_s``, the Welch coherence of φ²
  and pitch at the pitch spectrum's peak ω_p, ρ = |S_φ²θ(ω_p)| / sqrt(S_φ²φ²(ω_p) S_θθ(ω_p)), above
  ``coherence_min``, together with the 2:1 frequency condition |ω_p − 2 ω_r| ≤ ``ratio_tol`` ω_p between the
  pitch and roll spectral peaks;
* **glrt** (the paper's time-domain detector): the phase-correlation indicator
  c = max over |lag| ≤ ``lag_max_s`` of |corr(φ̃², θ̃)| of the band-passed (around the encounter band) φ² and
  pitch over ``window_s`` (≈ 0 without phase lock, → 1 with it). φ̃² is the band-passed φ² divided by its
  running mean (one-pole low-pass, ``envelope_tau_s``): the correlation then measures the phase relation
  only, not the envelope, which in a fast onset grows several-fold within one window (prctl's choice; without
  it the indicator of the fastest onsets stays low until the roll saturates). Then a generalised likelihood-ratio test
  for an increase of the scale of its Weibull distribution. With the shape κ and the no-resonance scale λ_0
  known (calibrated on records without parametric roll, :func:`calibrate`), c^κ is exponential with mean
  λ^κ, and the GLRT statistic of M values for an unknown λ ≥ λ_0 is (:func:`weibull_glrt`)

      g = M (r − 1 − ln r)  for  r = (1/M) Σ (c_i/λ_0)^κ > 1,  else 0.

  Under H0, M r ~ Gamma(M, 1) exactly when the c_i are independent, so the threshold for a false-alarm
  probability P_F per test is h = M (r* − 1 − ln r*), r* = Gamma(M, 1).ppf(1 − P_F)/M
  (:func:`glrt_threshold`). The M values are taken from **disjoint** windows (t, t − W, ..., t − (M−1) W),
  so that the independence holds as nearly as the record allows; the test is repeated every ``step_s``.
* **combined** (the paper's robust combination): the GLRT alarm and the 2:1 frequency condition together,
  and (prctl's addition) the roll not decaying: the roll variance over the last window at least
  ``sustain_min`` times that over the window before. A free roll decay at ω_0 in waves tuned near 2:1 is
  phase-coherent with pitch for a few minutes and meets the 2:1 condition; it decays, parametric onset
  does not.

The Weibull parameters are calibrated on the null hypothesis of the test, "φ² and pitch have no phase
relation": independent narrow-band Gaussian roll (around ω_e/2) and pitch (around ω_e) records
(:func:`null_indicator_samples`), so that P_F is a false-alarm probability for that null. Roll that *is*
coherent with pitch without being parametric (forced roll at ω_e, decays) is not in the null: the 2:1 and
sustain conditions of the combined detector reject it, and ``prctl detect-eval`` measures how well.

A roll-significance gate (roll standard deviation over the window at least ``roll_gate_deg``) keeps sensor
noise on an upright ship from being tested at all.

:class:`Monitor` runs everything one sample at a time with bounded memory (ring buffers of the longest
window) and bounded cost (one biquad cascade per sample; the correlation every ``step_s``, the spectral test
every ``spectral_every_s``). :func:`detect_record` runs the same monitor over a whole record.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import signal, stats

from prctl.errors import PrctlError

__all__ = ["MonitorConfig", "Monitor", "Alarm", "AlarmLatch", "detect_record", "weibull_glrt", "glrt_threshold",
           "phase_correlation", "spectral_test", "calibrate", "null_indicator_samples", "DETECTORS",
           "DetectionResult"]

DETECTORS = ("spectral", "glrt", "combined")


@dataclass(kw_only=True, frozen=True)
class MonitorConfig:
    """Settings of the monitor (units in the names). Defaults are for the paper's ship (encounter periods
    10-13 s, roll period ≈ 21-25 s); ``weibull_shape``/``weibull_scale`` are the maximum-likelihood fit to
    400 null windows, ``calibrate(null_indicator_samples(MonitorConfig(), 400, seed=1))`` (a test checks
    that they agree); the window, M and P_F were chosen on the training records of ``prctl detect-eval``.

    Attributes
    ----------
    fs_hz : float
        Sample rate [Hz] (≥ 1).
    window_s : float
        Window W of the phase-correlation indicator [s] (60 s: ~5 encounter, ~2.5 roll periods).
    band_rad_s : (float, float)
        Pass band [rad/s] of the 2nd-order Butterworth band-pass applied to φ² and pitch (the encounter band).
    lag_max_s : float
        Largest lag of the correlation [s] (about half an encounter period).
    step_s : float
        Interval of the indicator and the tests [s].
    glrt_samples : int
        M: indicator values (from disjoint windows) in one GLRT.
    p_false_alarm : float
        P_F per GLRT test; sets the threshold :attr:`threshold`.
    weibull_shape, weibull_scale : float
        κ and λ_0 of the indicator without parametric roll.
    spectral_window_s : float
        Window of the spectral test [s] (Welch with two half-window segments: resolution 4π/window rad/s).
    spectral_every_s : float
        Interval of the spectral test [s].
    coherence_min : float
        Coherence threshold of the spectral detector.
    ratio_tol : float
        Relative tolerance of the 2:1 frequency condition.
    roll_gate_deg : float
        Smallest roll standard deviation [deg] over the window that is tested.
    sustain_min : float
        Combined detector: smallest ratio of the roll variance over the last window to the window before.
    envelope_tau_s : float
        Time constant of the running mean of φ² that normalises the band-passed φ² [s].
    rearm_s : float
        A detector that alarmed raises its next alarm only after its condition was clear this long [s].
    reference : {"pitch", "heave"}
        Which motion φ² is correlated with.
    """

    fs_hz: float = 2.0
    window_s: float = 60.0
    band_rad_s: tuple = (0.35, 0.95)
    lag_max_s: float = 6.0
    step_s: float = 2.0
    glrt_samples: int = 2
    p_false_alarm: float = 1e-2
    weibull_shape: float = 3.2298
    weibull_scale: float = 0.61949
    spectral_window_s: float = 160.0
    spectral_every_s: float = 10.0
    coherence_min: float = 0.8
    ratio_tol: float = 0.15
    roll_gate_deg: float = 0.3
    sustain_min: float = 1.0
    envelope_tau_s: float = 20.0
    rearm_s: float = 60.0
    reference: str = "pitch"

    def __post_init__(self):
        for name in ("fs_hz", "window_s", "lag_max_s", "step_s", "weibull_shape", "weibull_scale",
                     "spectral_window_s", "spectral_every_s", "ratio_tol", "envelope_tau_s"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise PrctlError(f"{name} must be positive and finite, got {v}")
        if self.fs_hz < 1.0:
            raise PrctlError(f"the monitor needs at least 1 Hz sampling, got {self.fs_hz:g} Hz")
        if not 0 < self.p_false_alarm < 1:
            raise PrctlError(f"p_false_alarm must lie in (0, 1), got {self.p_false_alarm}")
        if int(self.glrt_samples) != self.glrt_samples or self.glrt_samples < 1:
            raise PrctlError(f"glrt_samples must be a positive integer, got {self.glrt_samples}")
        if not 0 < self.coherence_min < 1 or self.roll_gate_deg < 0 or not self.sustain_min >= 0 \
                or not self.rearm_s >= 0:
            raise PrctlError("coherence_min must lie in (0, 1) and roll_gate_deg be >= 0")
        lo, hi = self.band_rad_s
        if not 0 < lo < hi < np.pi * self.fs_hz:
            raise PrctlError(f"band {self.band_rad_s} rad/s must lie inside (0, Nyquist {np.pi * self.fs_hz:.3g})")
        if self.reference not in ("pitch", "heave"):
            raise PrctlError(f"reference must be pitch or heave, got {self.reference!r}")
        if self.window_s * self.fs_hz < 8 or self.spectral_window_s * self.fs_hz < 32:
            raise PrctlError("windows too short for the sample rate (need >= 8 and >= 32 samples)")

    @property
    def n_window(self) -> int:
        return int(round(self.window_s * self.fs_hz))

    @property
    def n_step(self) -> int:
        return max(1, int(round(self.step_s * self.fs_hz)))

    @property
    def threshold(self) -> float:
        """GLRT threshold h for :attr:`p_false_alarm` (:func:`glrt_threshold`)."""
        return glrt_threshold(self.glrt_samples, self.p_false_alarm)


# ---------------------------------------------------------------------- statistics
def glrt_threshold(M: int, p_false_alarm: float) -> float:
    """h with P(g ≥ h | H0) = P_F for the one-sided GLRT of M independent values (exact: M r ~ Gamma(M, 1))."""
    r = stats.gamma(M).ppf(1.0 - p_false_alarm) / M
    return float(M * (r - 1.0 - np.log(r)))


def weibull_glrt(x, shape: float, scale0: float) -> float:
    """GLRT statistic for an increase of the Weibull scale (shape κ known, H0 scale λ_0) from samples ``x``:
    max over λ ≥ λ_0 of the log-likelihood ratio, M (r − 1 − ln r) with r = mean((x/λ_0)^κ), 0 if r ≤ 1."""
    x = np.asarray(x, float)
    r = float(np.mean((x / scale0) ** shape))
    return len(x) * (r - 1.0 - np.log(r)) if r > 1.0 else 0.0


def phase_correlation(a: np.ndarray, b: np.ndarray, max_lag: int) -> float:
    """max over |lag| ≤ max_lag of the normalised cross-correlation |Σ a_k b_{k+lag}| / (|a| |b|) of two
    zero-mean-ed series (the phase-correlation indicator, in [0, 1])."""
    a = a - a.mean()
    b = b - b.mean()
    na, nb = np.sqrt(a @ a), np.sqrt(b @ b)
    if na == 0 or nb == 0:
        return 0.0
    n = len(a)
    full = np.correlate(a, b, mode="full")  # index n-1 is lag 0
    seg = full[n - 1 - max_lag: n + max_lag]
    return float(np.max(np.abs(seg)) / (na * nb))


def spectral_test(roll: np.ndarray, ref: np.ndarray, fs: float, band) -> tuple[float, float, float]:
    """(coherence of φ² and the reference at the reference's spectral peak in ``band``, that peak ω_p, the roll
    spectrum's peak ω_r in [band_lo/2.5, band_hi/1.5]) [-, rad/s, rad/s], Welch with half-window segments
    (Hann, 50 % overlap, zero-padded 4x to locate the peaks between the bins)."""
    nper = max(16, len(roll) // 2)
    kw = {"fs": fs, "nperseg": nper, "noverlap": nper // 2, "nfft": 4 * nper}  # zero-padded: finer peak location
    x = roll**2
    sig = np.vstack([x - x.mean(), ref - ref.mean(), roll - roll.mean()])
    f, P = signal.welch(sig, axis=-1, **kw)  # one batched estimate of the three auto-spectra
    _, Pxy = signal.csd(sig[0], sig[1], **kw)
    Pp, Pr = P[1], P[2]
    with np.errstate(invalid="ignore", divide="ignore"):  # a flat channel has no coherence: NaN -> 0
        Cxy = np.nan_to_num(np.abs(Pxy) ** 2 / (P[0] * P[1]))
    w = 2 * np.pi * f
    inb = (w >= band[0]) & (w <= band[1])
    low = (w >= band[0] / 2.5) & (w <= band[1] / 1.5)
    if not inb.any() or not low.any():
        return 0.0, float("nan"), float("nan")
    ip = np.flatnonzero(inb)[np.argmax(Pp[inb])]
    ir = np.flatnonzero(low)[np.argmax(Pr[low])]
    return float(Cxy[ip]), float(w[ip]), float(w[ir])


def envelope_alpha(config: MonitorConfig) -> float:
    """Coefficient of the one-pole running mean of φ², e_k = e_{k−1} + α (φ_k² − e_{k−1})."""
    h = 1.0 / config.fs_hz
    return h / (config.envelope_tau_s + h)


def normalised_phi2(roll: np.ndarray, sos: np.ndarray, alpha: float) -> np.ndarray:
    """Band-passed φ² over its running mean (batch form of the monitor's per-sample pipeline)."""
    p2 = np.asarray(roll, float) ** 2
    env = signal.lfilter([alpha], [1.0, alpha - 1.0], p2)
    return signal.sosfilt(sos, p2) / np.maximum(env, 1e-30)


def null_indicator_samples(config: MonitorConfig, n_windows: int = 400, *, seed: int = 0,
                           omega_e: float = 0.58) -> np.ndarray:
    """Indicator values under the null: independent narrow-band Gaussian roll (±15 % about ω_e/2) and pitch
    (±15 % about ω_e), one value per independent window (each from its own record, after the filters'
    transient). ``omega_e`` [rad/s] defaults to the experiments' typical encounter frequency."""
    c = config
    rng = np.random.default_rng(seed)
    nyq = np.pi * c.fs_hz
    n_pre = int(round(200 * c.fs_hz))  # filter transients
    nw = c.n_window
    mk = [signal.butter(2, [0.85 * w / nyq, 1.15 * w / nyq], btype="band", output="sos")
          for w in (omega_e / 2, omega_e)]
    bp = signal.butter(2, [c.band_rad_s[0] / nyq, c.band_rad_s[1] / nyq], btype="band", output="sos")
    lag = int(round(c.lag_max_s * c.fs_hz))
    out = np.empty(n_windows)
    for i in range(n_windows):
        roll = signal.sosfilt(mk[0], rng.standard_normal(n_pre + nw))
        pitch = signal.sosfilt(mk[1], rng.standard_normal(n_pre + nw))
        a = normalised_phi2(roll, bp, envelope_alpha(c))[-nw:]
        b = signal.sosfilt(bp, pitch)[-nw:]
        out[i] = phase_correlation(a, b, lag)
    return out


def calibrate(indicators) -> tuple[float, float]:
    """Weibull shape κ and scale λ_0 (location 0) of indicator values recorded without parametric roll
    (maximum likelihood, ``scipy.stats.weibull_min.fit``)."""
    x = np.asarray(indicators, float)
    x = x[np.isfinite(x) & (x > 0)]
    if x.size < 10:
        raise PrctlError(f"calibration needs at least 10 positive indicator values, got {x.size}")
    k, _, lam = stats.weibull_min.fit(x, floc=0)
    return float(k), float(lam)


# ---------------------------------------------------------------------- the streaming monitor
@dataclass(kw_only=True, frozen=True)
class Alarm:
    """A detector's alarm: time [s], detector, statistic and its threshold."""

    time_s: float
    detector: str
    statistic: float
    threshold: float


class AlarmLatch:
    """The re-arm rule of an alarm: ``latch(t, on)`` is True when ``on`` raises a new alarm, i.e. the detector
    was not already alarmed; an alarmed detector re-arms after its condition has been clear ``rearm_s``."""

    def __init__(self, rearm_s: float):
        self.rearm_s = rearm_s
        self.active = False
        self.clear_since: float | None = None

    def __call__(self, t: float, on: bool) -> bool:
        if on:
            self.clear_since = None
            raised = not self.active
            self.active = True
            return raised
        if self.active:
            self.clear_since = t if self.clear_since is None else self.clear_since
            if t - self.clear_since >= self.rearm_s:
                self.active = False
        return False


class _Biquads:
    """A cascade of second-order sections, transposed direct form II, one scalar sample at a time."""

    def __init__(self, sos: np.ndarray):
        self.c = [tuple(float(v) for v in s) for s in sos]
        self.z = [[0.0, 0.0] for _ in sos]

    def __call__(self, x: float) -> float:
        for (b0, b1, b2, _a0, a1, a2), z in zip(self.c, self.z, strict=True):
            y = b0 * x + z[0]
            z[0] = b1 * x - a1 * y + z[1]
            z[1] = b2 * x - a2 * y
            x = y
        return x


class _Ring:
    """Fixed-length ring buffer of floats; :meth:`view` returns the last n values, oldest first."""

    def __init__(self, n: int):
        self.a = np.zeros(2 * n)
        self.n, self.i, self.count = n, 0, 0

    def append(self, v: float):
        self.a[self.i] = v
        self.a[self.i + self.n] = v  # mirrored: the last n values are always one contiguous slice
        self.i = (self.i + 1) % self.n
        self.count += 1

    def view(self, m: int | None = None) -> np.ndarray:
        m = self.n if m is None else m
        end = self.i + self.n
        return self.a[end - m: end]


@dataclass(kw_only=True)
class _Trace:
    t: list = field(default_factory=list)
    indicator: list = field(default_factory=list)
    glrt: list = field(default_factory=list)
    coherence: list = field(default_factory=list)
    ratio_ok: list = field(default_factory=list)
    sustained: list = field(default_factory=list)


class Monitor:
    """The streaming monitor: :meth:`update` ``(t, roll, pitch, heave)`` per sample (SI: s, rad, rad, m).

    Memory is bounded (ring buffers of the spectral window plus the GLRT's (M−1) W of indicator history; the
    alarm list grows by one per alarm; ``keep_trace=True`` also keeps every test's statistics, for plots);
    per sample one biquad cascade for φ² and one for the reference; every ``step_s`` one correlation over the
    window; every ``spectral_every_s`` one Welch coherence. ``alarms`` lists every alarm (a detector re-arms
    when its condition has been clear for ``rearm_s``); ``first_alarm`` maps each detector to its first alarm
    time (None if none).
    """

    def __init__(self, config: MonitorConfig | None = None, *, keep_trace: bool = False):
        self.cfg = c = config or MonitorConfig()
        self.keep_trace = keep_trace
        nyq = np.pi * c.fs_hz
        sos = signal.butter(2, [c.band_rad_s[0] / nyq, c.band_rad_s[1] / nyq], btype="band", output="sos")
        self._f_phi2, self._f_ref = _Biquads(sos), _Biquads(sos)
        self._alpha = envelope_alpha(c)
        self._env = 0.0
        self._nw = c.n_window
        self._ns = int(round(c.spectral_window_s * c.fs_hz))
        self._roll, self._ref = _Ring(self._ns), _Ring(self._ns)
        self._phi2f, self._reff = _Ring(self._nw), _Ring(self._nw)
        self._every = max(1, int(round(c.spectral_every_s * c.fs_hz)))
        per_w = max(1, int(round(c.window_s / c.step_s)))  # indicator values per window
        self._spacing = per_w
        self._ind = _Ring((c.glrt_samples - 1) * per_w + 1)
        self._k = 0
        self._max_lag = int(round(c.lag_max_s * c.fs_hz))
        self._h = c.threshold
        self._ratio_ok, self._coh = False, 0.0
        self._latch = {d: AlarmLatch(c.rearm_s) for d in DETECTORS}
        self._t_last: float | None = None
        self.alarms: list[Alarm] = []
        self.first_alarm: dict[str, float | None] = {d: None for d in DETECTORS}
        self.trace = _Trace()
        #: (t, indicator, GLRT statistic, coherence, 2:1 condition, sustained) of the latest test
        self.last: tuple | None = None

    def _raise(self, det: str, t: float, stat: float, thr: float, on: bool):
        if self._latch[det](t, on):
            self.alarms.append(Alarm(time_s=t, detector=det, statistic=stat, threshold=thr))
            if self.first_alarm[det] is None:
                self.first_alarm[det] = t

    def update(self, t: float, roll: float, pitch: float, heave: float = 0.0) -> list[Alarm]:
        """Add one sample (time [s], roll [rad], pitch [rad], heave [m]); returns the alarms it raised."""
        c = self.cfg
        if self._t_last is not None and not t > self._t_last:
            raise PrctlError(f"samples must come in increasing time: {t} after {self._t_last}")
        self._t_last = t
        ref = pitch if c.reference == "pitch" else heave
        n0 = len(self.alarms)
        self._roll.append(roll)
        self._ref.append(ref)
        p2 = roll * roll
        self._env += self._alpha * (p2 - self._env)
        self._phi2f.append(self._f_phi2(p2) / max(self._env, 1e-30))
        self._reff.append(self._f_ref(ref))
        self._k += 1
        if self._k < self._nw or self._k % c.n_step:
            return []
        r = self._roll.view(self._nw)
        sd = r.std()
        gate = np.degrees(sd) >= c.roll_gate_deg
        sustained = True
        if self._k >= 2 * self._nw:
            prev = self._roll.view(2 * self._nw)[: self._nw].std()
            sustained = sd * sd >= c.sustain_min * prev * prev
        ind = phase_correlation(self._phi2f.view(), self._reff.view(), self._max_lag) if gate else 0.0
        self._ind.append(ind)
        M = c.glrt_samples
        g = 0.0
        if self._ind.count >= self._ind.n:
            g = weibull_glrt(self._ind.view()[::self._spacing][-M:], c.weibull_shape, c.weibull_scale)
        if self._k % self._every == 0 or not gate:
            if gate and self._k >= self._ns:
                coh, wp, wr = spectral_test(self._roll.view(), self._ref.view(), c.fs_hz, c.band_rad_s)
                self._ratio_ok = bool(np.isfinite(wp) and abs(wp - 2 * wr) <= c.ratio_tol * wp)
                self._coh = coh
            else:
                self._ratio_ok, self._coh = False, 0.0
        self.last = (t, ind, g, self._coh, self._ratio_ok, sustained)
        if self.keep_trace:
            tr = self.trace
            tr.t.append(t)
            tr.indicator.append(ind)
            tr.glrt.append(g)
            tr.coherence.append(self._coh)
            tr.ratio_ok.append(self._ratio_ok)
            tr.sustained.append(sustained)
        self._raise("glrt", t, g, self._h, gate and g >= self._h)
        self._raise("spectral", t, self._coh, c.coherence_min,
                    gate and self._ratio_ok and self._coh >= c.coherence_min)
        self._raise("combined", t, g, self._h, gate and g >= self._h and self._ratio_ok and sustained)
        return self.alarms[n0:]


@dataclass(kw_only=True, frozen=True)
class DetectionResult:
    """Alarms of a record and the monitor's trace (indicator, GLRT statistic, coherence at each test time)."""

    alarms: tuple
    first_alarm: dict
    trace_time_s: np.ndarray
    indicator: np.ndarray
    glrt: np.ndarray
    coherence: np.ndarray
    ratio_ok: np.ndarray
    sustained: np.ndarray
    threshold: float
    config: MonitorConfig


def detect_record(time_s, roll_rad, pitch_rad, heave_m=None, config: MonitorConfig | None = None
                  ) -> DetectionResult:
    """Run the streaming :class:`Monitor` over a record (the batch function *is* the streaming one)."""
    m = Monitor(config, keep_trace=True)
    hv = np.zeros(len(time_s)) if heave_m is None else np.asarray(heave_m, float)
    for t, r, p, h in zip(np.asarray(time_s, float), np.asarray(roll_rad, float), np.asarray(pitch_rad, float),
                          hv, strict=True):
        m.update(float(t), float(r), float(p), float(h))
    tr = m.trace
    return DetectionResult(alarms=tuple(m.alarms), first_alarm=dict(m.first_alarm), trace_time_s=np.array(tr.t),
                           indicator=np.array(tr.indicator),
                           glrt=np.array(tr.glrt), coherence=np.array(tr.coherence),
                           ratio_ok=np.array(tr.ratio_ok, bool),
                           sustained=np.array(tr.sustained, bool), threshold=m.cfg.threshold, config=m.cfg)
