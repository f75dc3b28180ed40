"""Seas for the ship model: regular waves, any list of components, and long-crested head-sea spectra.

Every wave term of the model (eqs. (20)-(21), (27), (33), (35) of Holden et al. 2007) is linear in the wave
amplitude, so a sea of components enters as the sum of the regular-wave terms, each component with the
coefficients of its own frequency (:meth:`prctl.model.third_order.ShipModel.wave_signals_expr`). A sea here is a
:class:`Sea`: arrays of amplitude [m], wave frequency [rad/s] and phase [rad], with its provenance.

Spectra (long-crested, deep water)
----------------------------------
* Pierson-Moskowitz in the two-parameter ITTC/Bretschneider form (Hs, Tp)::

      S_PM(ω) = 5/16 Hs² ω_p⁴ ω⁻⁵ exp(−5/4 (ω_p/ω)⁴),        m0 = ∫ S_PM dω = Hs²/16 (closed form)

* JONSWAP (Hs, Tp, γ) with σ = 0.07 (ω ≤ ω_p), 0.09 (ω > ω_p)::

      S_J(ω) = C(γ) S_PM(ω) γ^exp(−(ω − ω_p)² / (2 σ² ω_p²))

  C(γ) is computed by quadrature so that m0 = Hs²/16 exactly (the DNV-RP-C205 approximation
  1 − 0.287 ln γ is within 1 % of it for γ = 3.3).

Discretisation: **equal energy**. The retained frequency range [ω_a, ω_b] is cut into N bins of equal
spectral energy; each component's frequency is drawn uniformly inside its bin (random frequency jitter,
so that the record has no repetition period) and its amplitude is sqrt(2 ΔE) with ΔE the bin's exact
energy, so Σ A_i²/2 equals the retained energy exactly. Phases are uniform on [0, 2π), from a seed.

The data's range
----------------
The hull-wave coefficients (Tables 13-15) and the excitation (Table 16) are known for
ω ∈ [0.4425, 0.4893] rad/s only, a band of ±5 % about the experiments' peak: a realistic spectrum has most
of its energy outside. Every sea carries ``band_energy_fraction``, the share of the spectrum's m0 inside
the tabulated band, and a band policy:

* ``"truncate"``: components only inside the band (the sea has ``band_energy_fraction`` of the energy);
* ``"extrapolate"``: components over the range holding 99.8 % of the energy, their coefficients clamped to
  the band's edges (``extrapolated=True``).

Without a policy, a sea with energy outside the band is an error (:class:`BandError`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np
from scipy import integrate

from prctl.errors import ConditionError, finite_number
from prctl.seas.waves import HEAD_SEAS, G, encounter_frequency

__all__ = ["Sea", "regular", "components", "Spectrum", "Jonswap", "PiersonMoskowitz", "MeasuredSpectrum",
           "check_steepness", "BandError", "BAND_POLICIES",
           "steepness_limit", "RETAINED_ENERGY"]

BandPolicy = Literal["truncate", "extrapolate"]
BAND_POLICIES = ("truncate", "extrapolate")
#: Share of a spectrum's energy that ``extrapolate`` discretises (0.1 % cut from each tail).
RETAINED_ENERGY = 0.998


class FrequencyRange(Protocol):
    """The wave-frequency range [rad/s] a model's data cover (e.g. :class:`prctl.model.coefficients.TableRange`)."""

    omega_min: float
    omega_max: float


class BandError(ConditionError):
    """A sea has energy outside the tabulated frequency band and no band policy was chosen."""


@dataclass(kw_only=True, frozen=True)
class Sea:
    """A long-crested head sea as a sum of components ζ(t) = Σ A_i cos(ω_e,i t + ε_i) at the ship.

    Attributes
    ----------
    amplitude, omega, phase : numpy.ndarray
        Component amplitudes [m], wave frequencies [rad/s] and phases [rad], shape (N,).
    kind : str
        ``"regular"``, ``"components"``, ``"jonswap"`` or ``"pm"``.
    parameters : dict
        The sea's defining values (e.g. ``Hs_m``, ``Tp_s``, ``gamma``, ``n_components``, ``seed``).
    band_policy : str or None
    band_energy_fraction : float
        Share of the sea's (spectrum's) energy m0 inside the tabulated band of the coefficients.
    represented_energy_fraction : float
        Σ A_i²/2 over the spectrum's m0 (1 for regular and component seas).
    extrapolated : bool
        True if a component lies outside the band (its coefficients will be clamped).
    omega_peak : float
        Frequency at which the radiation coefficients (added mass, damping; Tables 10-11) are taken [rad/s]:
        the spectral peak, or the largest component (equal largest components: their mean frequency).
    """

    amplitude: np.ndarray
    omega: np.ndarray
    phase: np.ndarray
    kind: str
    parameters: dict = field(default_factory=dict)
    band_policy: str | None = None
    band_energy_fraction: float = 1.0
    represented_energy_fraction: float = 1.0
    extrapolated: bool = False
    omega_peak: float = float("nan")

    def __post_init__(self):
        a, w, e = (np.atleast_1d(np.asarray(v, float)) for v in (self.amplitude, self.omega, self.phase))
        if not (a.shape == w.shape == e.shape) or a.ndim != 1 or a.size == 0:
            raise ConditionError("a sea needs equally many amplitudes, frequencies and phases (at least one)")
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(w)) and np.all(np.isfinite(e))):
            raise ConditionError("sea components must be finite numbers")
        if np.any(a < 0) or np.any(w <= 0):
            raise ConditionError("component amplitudes must be >= 0 m and frequencies > 0 rad/s")
        for n, v in (("amplitude", a), ("omega", w), ("phase", e)):
            v.setflags(write=False)
            object.__setattr__(self, n, v)
        if not np.isfinite(self.omega_peak):  # the largest component (ties: their energy-weighted mean)
            top = np.isclose(a, a.max(), rtol=1e-9, atol=0.0)
            object.__setattr__(self, "omega_peak", float(np.average(w[top], weights=a[top] ** 2 + 1e-300)))

    @property
    def n_components(self) -> int:
        return int(self.amplitude.size)

    @property
    def variance(self) -> float:
        """Σ A_i²/2 [m²]: the variance of the elevation (m0 of the represented sea)."""
        return float(np.sum(self.amplitude**2) / 2)

    @property
    def significant_height(self) -> float:
        """Four times the square root of the variance [m] of the represented sea (for a regular wave: 2√2 A_w)."""
        return float(4 * np.sqrt(self.variance))

    def encounter_frequencies(self, U: float, chi: float = HEAD_SEAS) -> np.ndarray:
        """ω_e,i = |ω_i − ω_i² U cos χ / g| [rad/s] (eq. (7))."""
        return np.asarray(encounter_frequency(self.omega, U, chi))

    def elevation(self, t, U: float = 0.0, chi: float = HEAD_SEAS) -> np.ndarray:
        """Wave elevation at the ship's centre [m] at times ``t`` [s] (encounter frame)."""
        t = np.asarray(t, float)
        we = self.encounter_frequencies(U, chi)
        out = np.zeros_like(t)
        for a, w, e in zip(self.amplitude, we, self.phase, strict=True):
            out += a * np.cos(w * t + e)
        return out

    def to_dict(self) -> dict:
        """JSON-ready description (kind, parameters, band accounting)."""
        return {"kind": self.kind, **self.parameters, "n_components": self.n_components,
                "band_policy": self.band_policy, "band_energy_fraction": self.band_energy_fraction,
                "represented_energy_fraction": self.represented_energy_fraction,
                "significant_height_represented_m": self.significant_height,
                "omega_peak_rad_s": self.omega_peak, "extrapolated": bool(self.extrapolated)}


def _band_split(omega, table: FrequencyRange | None, tol: float = 1e-12):
    if table is None:
        return np.ones(len(omega), bool)
    omega = np.asarray(omega, float)
    return (omega >= table.omega_min - tol) & (omega <= table.omega_max + tol)


def _check_policy(band):
    if band is not None and band not in BAND_POLICIES:
        raise ConditionError(f"unknown band policy {band!r}; choose {' or '.join(BAND_POLICIES)}")


def components(amplitude, omega, phase=None, *, band: BandPolicy | None = None, table: FrequencyRange | None = None,
               kind: str = "components") -> Sea:
    """A sea of given components (e.g. bichromatic wave groups); phases default to 0.

    ``table`` is the tabulated range (``model.coefficients.range``); components outside it need ``band``.
    """
    _check_policy(band)
    a = np.atleast_1d(np.asarray(amplitude, float))
    w = np.atleast_1d(np.asarray(omega, float))
    e = np.zeros_like(a) if phase is None else np.atleast_1d(np.asarray(phase, float))
    sea = Sea(amplitude=a, omega=w, phase=e, kind=kind)  # validates shapes and values
    inside = _band_split(sea.omega, table)
    energy = sea.amplitude**2 / 2
    frac = float(energy[inside].sum() / energy.sum()) if energy.sum() > 0 else float(np.all(inside))
    outside = ~inside
    if outside.any() and band is None:
        r = table
        raise BandError(f"component frequencies {', '.join(f'{v:.4f}' for v in sea.omega[outside])} rad/s lie "
                        f"outside the tabulated band [{r.omega_min}, {r.omega_max}] rad/s; choose a band "
                        f"policy (truncate or extrapolate)")
    params = {"amplitudes_m": sea.amplitude.tolist(), "omegas_rad_s": sea.omega.tolist(),
              "phases_rad": sea.phase.tolist()}
    if band == "truncate" and outside.any():
        if not inside.any():
            raise BandError("no component lies inside the tabulated band; nothing is left after truncation")
        return Sea(amplitude=sea.amplitude[inside], omega=sea.omega[inside], phase=sea.phase[inside], kind=kind,
                   parameters=params, band_policy=band, band_energy_fraction=frac,
                   represented_energy_fraction=frac)
    return Sea(amplitude=sea.amplitude, omega=sea.omega, phase=sea.phase, kind=kind, parameters=params,
               band_policy=band, band_energy_fraction=frac,
               extrapolated=bool(outside.any()))


def regular(A_w: float, omega: float, phase: float = 0.0, *, band: BandPolicy | None = None,
            table: FrequencyRange | None = None) -> Sea:
    """One regular wave of amplitude ``A_w`` [m] and frequency ``omega`` [rad/s]: today's model exactly."""
    s = components([A_w], [omega], [phase], band="extrapolate" if band == "extrapolate" else band,
                   table=table, kind="regular")
    return Sea(amplitude=s.amplitude, omega=s.omega, phase=s.phase, kind="regular",
               parameters={"A_w_m": float(A_w), "omega_rad_s": float(omega), "phase_rad": float(phase)},
               band_policy=s.band_policy, band_energy_fraction=s.band_energy_fraction, extrapolated=s.extrapolated)


def steepness_limit(Tp: float) -> float:
    """Largest significant steepness S_p = 2π Hs / (g Tp²) of a physical sea (DNV-RP-C205 §3.5.5.4): 1/15 for
    Tp ≤ 8 s, 1/25 for Tp ≥ 15 s, linear in between."""
    if Tp <= 8:
        return 1 / 15
    if Tp >= 15:
        return 1 / 25
    return 1 / 15 + (1 / 25 - 1 / 15) * (Tp - 8) / 7


def check_steepness(Hs: float, Tp: float) -> None:
    """A sea steeper than DNV-RP-C205's limit 2π Hs/(g Tp²) would break: an error."""
    Sp = 2 * np.pi * Hs / (G * Tp**2)
    if Sp > steepness_limit(Tp):
        raise ConditionError(f"Hs={Hs:g} m, Tp={Tp:g} s is a sea of steepness 2 pi Hs/(g Tp^2) = "
                             f"{Sp:.4f} > {steepness_limit(Tp):.4f} (DNV-RP-C205's limit): it would break")


class Spectrum:
    """Base of every long-crested wave spectrum: a subclass gives S(ω), the base discretises it.

    A subclass defines :meth:`spectrum` (S(ω) [m² s/rad], ω [rad/s]), the attributes ``Hs`` [m] and ``Tp`` [s]
    (for a measured spectrum, 4 √m0 and the period of the largest S), ``kind`` (its name in every result) and
    :meth:`parameters` (what describes it in a sea's provenance, units in the names). Everything else comes from
    here: m0, the energy in a frequency band, the equal-energy realisation of :meth:`realise` (the module's notes)
    and the band accounting against a model's data range. The cumulative energy is taken on a dense geometric
    grid 0.2-20 ω_p (:meth:`frequency_grid`); a spectrum with energy elsewhere overrides that grid.
    """

    kind: str = "spectrum"
    Hs: float
    Tp: float

    def spectrum(self, omega) -> np.ndarray:
        """S(ω) [m² s / rad]."""
        raise NotImplementedError(f"{type(self).__name__} must define spectrum(omega)")

    def parameters(self) -> dict:
        """What describes the spectrum in a sea's provenance (units in the names)."""
        return {"Hs_m": self.Hs, "Tp_s": self.Tp}

    @property
    def omega_peak(self) -> float:
        return 2 * np.pi / self.Tp

    @property
    def m0(self) -> float:
        """Zeroth moment ∫ S dω [m²] (on the frequency grid)."""
        return float(self._cumulative_grid()[1][-1])

    def frequency_grid(self) -> np.ndarray:
        """The frequencies [rad/s] of the cumulative energy E(ω) = ∫_0^ω S."""
        return self.omega_peak * np.geomspace(0.2, 20.0, 40001)

    def _cumulative_grid(self):
        """(ω, E(ω)) on :meth:`frequency_grid` (computed once)."""
        cached = self.__dict__.get("_grid")
        if cached is None:
            cached = self._build_cumulative_grid()
            object.__setattr__(self, "_grid", cached)
        return cached

    def _build_cumulative_grid(self):
        w = self.frequency_grid()
        s = self.spectrum(w)
        return w, np.concatenate([[0.0], np.cumsum(np.diff(w) * (s[1:] + s[:-1]) / 2)])

    def energy_between(self, w_a: float, w_b: float) -> float:
        """∫_{w_a}^{w_b} S dω [m²]."""
        w, E = self._cumulative_grid()
        return float(np.interp(w_b, w, E) - np.interp(w_a, w, E))

    def realise(self, n_components: int = 40, *, seed: int = 0, band: BandPolicy | None = None,
                table: FrequencyRange | None = None) -> Sea:
        """A random realisation with ``n_components`` equal-energy components (see the module's notes).

        Parameters
        ----------
        n_components : int
            Number of components N (≥ 1).
        seed : int
            Seed of the random frequencies within the bins and the phases (numpy's PCG64).
        band : {"truncate", "extrapolate"} or None
            Band policy; ``None`` raises :class:`BandError` when energy lies outside ``table``.
        table : FrequencyRange, optional
            The model's data range (``model.coefficients.range``); ``None`` = no band (pure
            kinematics, e.g. to study the discretisation).
        """
        _check_policy(band)
        if int(n_components) != n_components or n_components < 1:
            raise ConditionError(f"n_components must be a positive integer, got {n_components!r}")
        n = int(n_components)
        w, E = self._cumulative_grid()
        m0 = self.m0
        inside = self.energy_between(table.omega_min, table.omega_max) / m0 if table is not None else 1.0
        if table is not None and band is None:
            raise BandError(f"{100 * (1 - inside):.1f} % of the {self.kind.upper()} spectrum's energy "
                            f"(Hs={self.Hs:g} m, Tp={self.Tp:g} s) lies outside the tabulated band [{table.omega_min}, "
                            f"{table.omega_max}] rad/s; choose a band policy (truncate or extrapolate)")
        if band == "truncate":
            Ea, Eb = np.interp([table.omega_min, table.omega_max], w, E)
        else:
            Ea, Eb = m0 * (1 - RETAINED_ENERGY) / 2, m0 * (1 + RETAINED_ENERGY) / 2
        edges_E = np.linspace(Ea, Eb, n + 1)
        edges_w = np.interp(edges_E, E, w)
        rng = np.random.default_rng(seed)
        u = rng.uniform(size=n)
        omega = edges_w[:-1] + u * np.diff(edges_w)
        phase = rng.uniform(0, 2 * np.pi, size=n)
        amp = np.sqrt(2 * np.diff(edges_E))
        outside = ~_band_split(omega, table)
        params = {**self.parameters(), "seed": int(seed),
                  "discretisation": "equal-energy bins, uniform frequency jitter within each bin"}
        return Sea(amplitude=amp, omega=omega, phase=phase, kind=self.kind, parameters=params, band_policy=band,
                   band_energy_fraction=float(inside),
                   represented_energy_fraction=float((Eb - Ea) / m0), extrapolated=bool(outside.any()),
                   omega_peak=self.omega_peak)


@dataclass(frozen=True)
class Jonswap(Spectrum):
    """JONSWAP spectrum for long-crested seas (Hasselmann et al. 1973), normalised to m0 = Hs²/16.

    Parameters
    ----------
    Hs : float
        Significant wave height [m].
    Tp : float
        Peak period [s] (ω_p = 2π/Tp).
    gamma : float, default 3.3
        Peak enhancement factor (1 gives Pierson-Moskowitz), 1 ≤ γ ≤ 7.
    """

    Hs: float
    Tp: float
    gamma: float = 3.3
    kind = "jonswap"

    def __post_init__(self):
        for n in ("Hs", "Tp", "gamma"):
            object.__setattr__(self, n, finite_number(n, getattr(self, n)))
        if self.Hs <= 0 or self.Tp <= 0:
            raise ConditionError(f"Hs and Tp must be positive, got Hs={self.Hs} m, Tp={self.Tp} s")
        if not 1.0 <= self.gamma <= 7.0:
            raise ConditionError(f"JONSWAP gamma must be in [1, 7] (DNV-RP-C205), got {self.gamma}")
        check_steepness(self.Hs, self.Tp)
        object.__setattr__(self, "_norm", 1.0)
        if self.gamma != 1.0:
            m0 = integrate.quad(self._unnormalised, 0.0, np.inf, limit=400, points=None)[0]
            object.__setattr__(self, "_norm", (self.Hs**2 / 16) / m0)

    def parameters(self) -> dict:
        return {"Hs_m": self.Hs, "Tp_s": self.Tp, "gamma": self.gamma}

    @property
    def m0(self) -> float:
        """Zeroth moment Hs²/16 [m²]."""
        return self.Hs**2 / 16

    def _unnormalised(self, w):
        w = np.asarray(w, float)
        wp = self.omega_peak
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            pm = np.where(w > 0, 5 / 16 * self.Hs**2 * wp**4 / w**5 * np.exp(-1.25 * (wp / w) ** 4), 0.0)
            sig = np.where(w <= wp, 0.07, 0.09)
            peak = self.gamma ** np.exp(-((w - wp) ** 2) / (2 * sig**2 * wp**2))
        return np.nan_to_num(pm * peak)

    def spectrum(self, omega) -> np.ndarray:
        """S(ω) [m² s / rad]."""
        return self._norm * self._unnormalised(omega)

    def _build_cumulative_grid(self):
        """The PM part in closed form (γ = 1); else the base's trapezoid, scaled so that the tail beyond 20 ω_p is
        PM's."""
        if self.gamma == 1.0:
            w = self.frequency_grid()
            return w, self.m0 * np.exp(-1.25 * (self.omega_peak / w) ** 4)
        w, E = super()._build_cumulative_grid()
        return w, E * (self.m0 * np.exp(-1.25 * 20.0**-4) / E[-1])


@dataclass(frozen=True)
class PiersonMoskowitz(Jonswap):
    """Pierson-Moskowitz / ITTC two-parameter spectrum (Hs, Tp): JONSWAP with γ = 1 (m0 = Hs²/16 closed form)."""

    gamma: float = 1.0
    kind = "pm"

    def __post_init__(self):
        if float(self.gamma) != 1.0:
            raise ConditionError("the Pierson-Moskowitz spectrum has gamma = 1")
        super().__post_init__()


@dataclass(frozen=True, eq=False)
class MeasuredSpectrum(Spectrum):
    """A spectrum given as numbers: S(ω) at frequencies (a wave buoy's, a hindcast's, a tank's), linear between
    them and zero outside (no tail is invented: the energy is what the numbers hold).

    Hs = 4 √m0 and Tp = 2π/ω of the largest S; the sea's steepness is checked as a JONSWAP's.

    Parameters
    ----------
    omega : array
        Wave frequencies [rad/s], increasing, ≥ 0, at least 3.
    density : array
        S(ω) [m² s / rad], ≥ 0, not all zero.
    source : str
        Where the numbers come from (in every sea's provenance).
    """

    omega: np.ndarray
    density: np.ndarray
    source: str = ""
    kind = "measured"

    def __post_init__(self):
        w = np.asarray(self.omega, float).ravel()
        S = np.asarray(self.density, float).ravel()
        if w.size != S.size or w.size < 3:
            raise ConditionError(f"a measured spectrum needs at least 3 (omega, S) pairs of equal length, got "
                                 f"{w.size} and {S.size}")
        if not (np.all(np.isfinite(w)) and np.all(np.isfinite(S))):
            raise ConditionError("a measured spectrum's omega and S must be finite numbers")
        if w[0] < 0 or np.any(np.diff(w) <= 0):
            raise ConditionError("a measured spectrum's frequencies must be >= 0 and strictly increasing")
        if np.any(S < 0) or not np.any(S > 0):
            raise ConditionError("a measured spectrum's S must be >= 0 and not all zero")
        object.__setattr__(self, "omega", w)
        object.__setattr__(self, "density", S)
        E = np.concatenate([[0.0], np.cumsum(np.diff(w) * (S[1:] + S[:-1]) / 2)])
        object.__setattr__(self, "_grid", (w, E))
        object.__setattr__(self, "Hs", 4.0 * float(np.sqrt(E[-1])))
        object.__setattr__(self, "Tp", 2 * np.pi / float(w[np.argmax(S)]))
        if w[np.argmax(S)] <= 0:
            raise ConditionError("a measured spectrum's peak must be at a positive frequency")
        check_steepness(self.Hs, self.Tp)

    def spectrum(self, omega) -> np.ndarray:
        return np.interp(np.asarray(omega, float), self.omega, self.density, left=0.0, right=0.0)

    def frequency_grid(self) -> np.ndarray:
        return self.omega

    def parameters(self) -> dict:
        return {"Hs_m": self.Hs, "Tp_s": self.Tp, "omega_min_rad_s": float(self.omega[0]),
                "omega_max_rad_s": float(self.omega[-1]), "source": self.source}

    @classmethod
    def from_csv(cls, path) -> MeasuredSpectrum:
        """Read a CSV with the header row ``omega_rad_s,S_m2_s_rad`` (other columns are an error)."""
        import csv
        from pathlib import Path

        path = Path(path)
        try:
            with path.open(newline="") as fh:
                rows = list(csv.DictReader(fh))
        except OSError as exc:
            raise ConditionError(f"{path}: cannot read the spectrum ({exc.strerror})") from None
        cols = ("omega_rad_s", "S_m2_s_rad")
        if not rows or tuple(rows[0]) != cols:
            got = tuple(rows[0]) if rows else ()
            raise ConditionError(f"{path}: a spectrum file has the header row {','.join(cols)}, got {','.join(got)}")
        try:
            w = [float(r[cols[0]]) for r in rows]
            S = [float(r[cols[1]]) for r in rows]
        except (TypeError, ValueError):
            raise ConditionError(f"{path}: every omega_rad_s and S_m2_s_rad must be a number") from None
        return cls(omega=np.array(w), density=np.array(S), source=str(path.name))

