"""Sectional tables: each hull section's wetted integrals as smooth functions of its local immersion and heel.

The hull model's pressure forces (:mod:`prctl.model.wetted`) need, per section and per cut of the section by its
(heeled) waterline, the wetted area, its first and second moments and the waterline chord. The exact way clips the
section polygon in closed form at every right-hand side (tens of edges per section, twice). The tables here hold
instead, per section, two functions of the cut level η and the heel φ (hull frame: v = y sin φ + z cos φ is the
height normal to the waterline, the wetted part is v ≤ η)::

    P1(η, φ) = ∫∫_{v ≤ η} (η − v) dA,        P2(η, φ) = ∫∫_{v ≤ η} (η − v)²/2 dA

from which every quantity the forces use is a derivative (exact identities of the integrals):
a = ∂P1/∂η, ∫∫ u dA = −∂P1/∂φ, ∫∫ (v − η) dA = −P1, chord = ∂²P1/∂η², ∫ u dl = −∂²P1/∂η∂φ,
∫∫ (v − η)² dA = 2 P2, ∫∫ u (v − η) dA = ∂P2/∂φ, ∫∫ u² dA = ∂²P2/∂φ² − η P1 + 2 P2 (u = y cos φ − z sin φ).

Each is a tensor-product cubic B-spline (C²) in (η', φ), η' = η − z_c cos φ the level above the section's mid
height z_c, interpolating the exact values (the closed-form clipping) on a uniform grid: Δη in immersion, Δφ in heel
over the whole circle (periodic; even in φ for a port-starboard symmetric section, so half the circle is stored).
Because area, moments and chord are derivatives of *one* spline P1, the calm-water restoring stays exactly the
gradient of a potential (conservative: a free roll keeps its energy), C¹ in the pose as the exact forces.

Range: the heel has none (the whole circle); the immersion grid of each section reaches past its lowest and highest
points at every heel, and beyond it the continuation is exact (a dry section: zero; a submerged one: P1 linear,
P2 quadratic in η, continued from the grid's edge by their Taylor polynomials). So no pose leaves the tables; the
approximation is the spline's, measured against the exact clipping (``tests/test_sectional_tables.py``,
``benchmarks/bench_hull_rhs.py``).

Evaluation (:func:`gather_blocks`, :func:`cut_quantities`): the 4 × 4 coefficients of the cell of each section are
fetched from one flat constant by CasADi's parametric indexing (MX), the spline itself is arithmetic (SX).
"""

from __future__ import annotations

import hashlib
import os
import pickle
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from prctl.errors import DataError

__all__ = ["SectionTables", "build_section_tables", "cached_section_tables", "exact_p", "DEFAULT_DETA_M",
           "DEFAULT_DPHI_DEG"]

#: default grid: immersion step [m] and heel step [deg] (the S175: GZ within 0.1 % of the exact sections, see the
#: hull-model study page)
DEFAULT_DETA_M = 0.5
DEFAULT_DPHI_DEG = 3.0
#: cells of margin beyond a section's extent at both ends of its immersion grid (dry / submerged: exact data)
_MARGIN = 2


def exact_p(y, z, eta, phi):
    """P1 and P2 (module docstring) of the closed polygon (y, z) [m] (counter-clockwise, hull frame) cut at levels
    ``eta`` [m] (shape (n_e,)) and heels ``phi`` [rad] (shape (n_p,)), in closed form (every edge clipped at the
    waterline, Green's theorem, as :func:`prctl.model.wetted._cut`): two arrays (n_e, n_p) [m³, m⁴]. ``eta`` may also
    be (n_e, n_p): a level per heel."""
    y, z = np.asarray(y, float), np.asarray(z, float)
    eta, phi = np.asarray(eta, float), np.atleast_1d(np.asarray(phi, float))
    eta = eta if eta.ndim == 2 else np.atleast_1d(eta)
    c, s = np.cos(phi)[:, None], np.sin(phi)[:, None]
    nxt = np.roll(np.arange(y.size), -1)
    u = c * y - s * z  # (n_p, m)
    w = s * y + c * z
    dv = w[:, nxt] - w
    slope = (u[:, nxt] - u) / np.where(np.abs(dv) > 1e-12, dv, -1e-12)
    v = w[None] - (eta[:, :, None] if eta.ndim == 2 else eta[:, None, None])  # (n_e, n_p, m)
    over = np.maximum(v, 0.0)
    low = v - over
    ua = u[None] - over * slope[None]
    ub = u[None, :, nxt] - over[..., nxt] * slope[None]
    va, vb = low, low[..., nxt]
    dU = ub - ua
    vv2 = va * va + vb * vb
    P1 = np.sum((vv2 + va * vb) * dU, axis=-1) / 6  # −∫∫ (v − η) dA
    P2 = -np.sum((va + vb) * vv2 * dU, axis=-1) / 24  # ∫∫ (v − η)² dA / 2
    return P1, P2


def _natural_matrix(n_cells: int) -> np.ndarray:
    """The (n_cells + 3)² system of a uniform cubic B-spline interpolating n_cells + 1 node values with zero second
    derivative at both ends (rows: the two end conditions, then the nodes)."""
    n = n_cells + 3
    M = np.zeros((n, n))
    M[0, :3] = (1.0, -2.0, 1.0)
    M[1, n - 3:] = (1.0, -2.0, 1.0)
    for k in range(n_cells + 1):
        M[2 + k, k:k + 3] = (1 / 6, 4 / 6, 1 / 6)
    return M


def _periodic_matrix(n: int) -> np.ndarray:
    """The circulant system of a periodic uniform cubic B-spline through n node values (coefficient j centred on
    node j)."""
    M = np.zeros((n, n))
    for j in range(n):
        M[j, (j - 1) % n], M[j, j], M[j, (j + 1) % n] = 1 / 6, 4 / 6, 1 / 6
    return M


@dataclass(kw_only=True, frozen=True)
class SectionTables:
    """Cubic B-spline tables of P1 and P2 (module docstring) for every section of a hull.

    Attributes
    ----------
    deta : float
        Immersion step [m] (all sections).
    n_phi : int
        Heel nodes over the whole circle (even); the heel step is 2π / n_phi [rad].
    z_c : numpy.ndarray
        Each section's mid height (the origin of η') [m], shape (n,).
    eta0 : numpy.ndarray
        Each section's lowest grid level η' [m], shape (n,).
    n_cells : numpy.ndarray
        Each section's number of immersion cells, shape (n,).
    offset : numpy.ndarray
        Each section's first coefficient in ``coef`` (in pairs (P1, P2)), shape (n,).
    coef : numpy.ndarray
        All coefficients, flat: section, immersion row (n_cells + 3), heel column (n_phi / 2 + 1), table (P1, P2).
    key : str
        Content hash of the sections and grid (the cache key).
    build_s : float
        Seconds it took to build them (read from the cache: the stored build's own time).
    """

    deta: float
    n_phi: int
    z_c: np.ndarray
    eta0: np.ndarray
    n_cells: np.ndarray
    offset: np.ndarray
    coef: np.ndarray
    key: str = ""
    build_s: float = 0.0
    _mx: list = field(default_factory=list, compare=False, repr=False)

    @property
    def n_sections(self) -> int:
        return int(self.z_c.size)

    @property
    def n_cols(self) -> int:
        return self.n_phi // 2 + 1

    @property
    def dphi(self) -> float:
        """Heel step [rad]."""
        return 2 * np.pi / self.n_phi

    @property
    def nbytes(self) -> int:
        return int(self.coef.nbytes)

    def describe(self) -> str:
        return (f"sectional tables: cubic B-splines of each section's wetted integrals over immersion (step "
                f"{self.deta:g} m) and heel (step {np.degrees(self.dphi):g} deg, the whole circle), "
                f"{self.coef.size} coefficients ({self.nbytes / 1e6:.1f} MB) for {self.n_sections} sections")

    def __getstate__(self):  # the MX constant is made again where it is needed (a dask worker, the cache)
        state = dict(self.__dict__)
        state["_mx"] = []
        return state

    def constant(self) -> ca.MX:
        """The coefficients as one MX constant (made once per tables object)."""
        if not self._mx:
            self._mx.append(ca.MX(ca.DM(self.coef)))
        return self._mx[0]


def _key(y, z, deta, n_phi) -> str:
    h = hashlib.sha256()
    for a in (y, z):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    h.update(np.array([deta, n_phi], dtype=float).tobytes())
    with open(__file__, "rb") as f:  # the table code itself: a change rebuilds
        h.update(f.read())
    return h.hexdigest()[:20]


def build_section_tables(sec, *, deta_m: float = DEFAULT_DETA_M, dphi_deg: float = DEFAULT_DPHI_DEG) -> SectionTables:
    """The tables of every section of ``sec`` (:class:`prctl.model.wetted.HullSections`, port-starboard symmetric)
    on a grid of immersion step ``deta_m`` [m] and heel step ``dphi_deg`` [deg] (rounded to divide the circle into
    an even number of steps)."""
    if not (deta_m > 0 and np.isfinite(deta_m)) or not (0 < dphi_deg <= 30):
        raise DataError(f"sectional tables: the immersion step must be positive and the heel step 0-30 deg, got "
                        f"{deta_m!r} m and {dphi_deg!r} deg")
    t0 = time.perf_counter()
    n_phi = 2 * int(round(180.0 / dphi_deg))
    y, z = np.asarray(sec.y, float), np.asarray(sec.z, float)
    if np.abs(np.sort(y, axis=1) - np.sort(-y, axis=1)).max() > 1e-9 * max(1.0, np.abs(y).max()):
        raise DataError("sectional tables need port-starboard symmetric sections")
    phi = np.arange(n_phi // 2 + 1) * (2 * np.pi / n_phi)  # 0..π: the even half
    Mp = np.linalg.inv(_periodic_matrix(n_phi))
    z_c, eta0, n_cells, offset, blocks = [], [], [], [], []
    at = 0
    for yi, zi in zip(y, z, strict=True):
        zc = 0.5 * (zi.min() + zi.max())
        R = float(np.hypot(yi, zi - zc).max())
        nc = int(np.ceil(2 * R / deta_m)) + 2 * _MARGIN
        e0 = -0.5 * nc * deta_m
        levels = e0 + deta_m * np.arange(nc + 1)
        # the values at the nodes, η = η' + z_c cos φ; the whole circle by the symmetry P(η, −φ) = P(η, φ)
        P1h, P2h = _node_values(yi, zi, levels, phi, zc)
        full = [np.concatenate([P, P[:, -2:0:-1]], axis=1) for P in (P1h, P2h)]  # (nc + 1, n_phi)
        Mn = _natural_matrix(nc)
        rhs_rows = np.zeros((nc + 3, n_phi))
        out = []
        for P in full:
            D = P @ Mp.T  # along the heel: node values -> periodic coefficients, row by row
            rhs_rows[:] = 0.0
            rhs_rows[2:] = D
            C = np.linalg.solve(Mn, rhs_rows)  # along the immersion (natural ends)
            out.append(C[:, : n_phi // 2 + 1])
        blocks.append(np.stack(out, axis=-1))  # (nc + 3, n_cols, 2)
        z_c.append(zc)
        eta0.append(e0)
        n_cells.append(nc)
        offset.append(at)
        at += (nc + 3) * (n_phi // 2 + 1)
    coef = np.concatenate([b.ravel() for b in blocks])
    return SectionTables(deta=float(deta_m), n_phi=n_phi, z_c=np.array(z_c), eta0=np.array(eta0),
                         n_cells=np.array(n_cells), offset=np.array(offset), coef=coef,
                         key=_key(y, z, deta_m, n_phi), build_s=time.perf_counter() - t0)


def _node_values(y, z, levels, phi, zc):
    """P1, P2 at η = η' + z_c cos φ for the grid η' = ``levels`` and heels ``phi``: (n_e, n_p) each."""
    return exact_p(y, z, levels[:, None] + zc * np.cos(phi)[None, :], phi)


def cached_section_tables(sec, *, deta_m: float = DEFAULT_DETA_M, dphi_deg: float = DEFAULT_DPHI_DEG,
                          name: str = "hull") -> SectionTables:
    """:func:`build_section_tables`, kept in the hull cache folder (``PRCTL_HULL_CACHE_DIR``, else the user cache's
    ``prctl/hull``) under a hash of the sections, the grid and this module's code (a change of any rebuilds)."""
    from prctl._runtime.cache import cache_folder

    n_phi = 2 * int(round(180.0 / dphi_deg))
    key = _key(sec.y, sec.z, deta_m, n_phi)
    path = cache_folder("PRCTL_HULL_CACHE_DIR", "hull") / f"{name}-section-tables-{key}.pkl"
    if path.is_file():
        try:
            t = pickle.loads(path.read_bytes())
            if isinstance(t, SectionTables) and t.key == key:
                return t
        except Exception:  # a damaged or foreign file: build again and replace it
            pass
    t = build_section_tables(sec, deta_m=deta_m, dphi_deg=dphi_deg)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_bytes(pickle.dumps(t))
        os.replace(tmp, path)
    except OSError:
        pass  # a read-only cache: the tables are still returned
    return t


# ---------------------------------------------------------------------- evaluation
def _basis(t):
    """Uniform cubic B-spline weights on a cell at the fraction t, and their first and second derivatives in t (each
    set summing to 1, 0, 0: the second weight from the others)."""
    t2 = t * t
    t3 = t2 * t
    u = 1 - t
    u2 = u * u
    w0, w3 = u2 * u / 6, t3 / 6
    w1 = 2 / 3 - t2 + 0.5 * t3
    d0, d3 = -0.5 * u2, 0.5 * t2
    d1 = 1.5 * t2 - 2 * t
    e1 = 3 * t - 2
    return (w0, w1, 1 - (w0 + w1 + w3), w3), (d0, d1, -(d0 + d1 + d3), d3), (u, e1, -(u + e1 + t), t)


def cut_quantities(G, row, level, phi_eff, zc, eta0, n_cells, deta, dphi, col, cps, sps, second: bool,
                   third: bool, heel_weights=None):
    """The tuple of :func:`prctl.model.wetted._cut` (hull frame: the cut v ≤ ``level`` [m] at the heel ``phi_eff``
    [rad] whose cos and sin are ``cps``, ``sps``) of one section from its tables' block ``G`` (16 P1 coefficients,
    or with ``second`` the 32 of P1 and P2 interleaved: rows, columns, table) at immersion row ``row`` and heel
    column ``col`` (:func:`cell`); ``zc``, ``eta0``, ``n_cells`` the section's, ``deta``, ``dphi`` the grid's;
    ``heel_weights`` the heel cell's B-spline weights and their derivatives if computed once for all sections
    (:func:`heel_basis`, head seas: one heel), else from ``phi_eff`` and ``col``."""
    x = (level - zc * cps - eta0) / deta
    xc = ca.fmin(ca.fmax(x, 0.0), n_cells)
    delta = (x - xc) * deta  # beyond the grid's edge (a wholly dry or submerged section), else 0
    w, dw, ddw = _basis(xc - row)
    wb, dwb, ddwb = heel_weights if heel_weights is not None else _basis(phi_eff / dphi - col)
    step = 2 if second else 1

    def rows(tab, weights):
        return [sum(G[step * (4 * a + b) + tab] * weights[b] for b in range(4)) for a in range(4)]

    def dot(x, y):
        return sum(x[a] * y[a] for a in range(4))

    r1, r1p = rows(0, wb), rows(0, dwb)
    ie, ip = 1 / deta, 1 / dphi
    P1, a, chord = dot(w, r1), dot(dw, r1) * ie, dot(ddw, r1) * ie * ie
    P1p, P1ep = dot(w, r1p) * ip, dot(dw, r1p) * ie * ip
    if second:
        r2, r2p = rows(1, wb), rows(1, dwb)
        P2, P2p = dot(w, r2), dot(w, r2p) * ip
        P2 = P2 + delta * (P1 + 0.5 * delta * a)  # exact continuation: P2 quadratic, P1 linear in η
        P2p = P2p + delta * P1p
        if third:
            P2pp = dot(w, rows(1, ddwb)) * ip * ip
    P1 = P1 + delta * a
    P1p = P1p + delta * P1ep
    Su_p = -P1p  # about the mid height: u' = u + z_c sin φ
    Sv = -P1
    Su = Su_p - zc * sps * a
    chord_u = -P1ep - zc * sps * chord
    if not second:
        return a, Su, Sv, chord, chord_u
    Svv = 2 * P2
    Suv = P2p - zc * sps * Sv
    Suu = None
    if third:
        Suu_p = P2pp - (level - zc * cps) * P1 + 2 * P2
        Suu = Suu_p - 2 * zc * sps * Su_p + zc * zc * sps * sps * a
    return a, Su, Sv, chord, chord_u, Svv, Suv, Suu


def heel_basis(phi, dphi: float):
    """(col, weights): the heel cell's column floor(φ / Δφ) and its B-spline weights and their first and second
    derivatives (three 4-tuples) at the roll ``phi`` (SX or MX): shared by all sections when the cut's heel is the
    roll itself (waves along the hull)."""
    col = ca.floor(phi / dphi)
    return col, _basis(phi / dphi - col)


def cell(level, phi_eff, zc, eta0, n_cells, deta, dphi, cps):
    """(row, col) of a section's spline cell at the level η [m] and heel φ [rad] (SX or float): the immersion cell's
    first row (the level clamped to the grid) and the heel cell's column (unwrapped)."""
    x = (level - zc * cps - eta0) / deta
    xc = ca.fmin(ca.fmax(x, 0.0), n_cells)
    return ca.fmin(ca.floor(xc), n_cells - 1), ca.floor(phi_eff / dphi)


def heel_columns(col, n_phi: int) -> list:
    """Twice the stored heel columns (the flat index's heel part) of the cell ``col``: col − 1 .. col + 2 wrapped
    around the circle and reflected into the stored half (the tables are even in φ)."""
    out = []
    for db in (-1, 0, 1, 2):
        m = col + db
        m = m - n_phi * ca.floor(m / n_phi)
        out.append(2 * ca.fmin(m, n_phi - m))
    return out


def block_indices(offset, row, col, n_phi: int, n_cols: int, second: bool, cols=None) -> list:
    """The flat indices into the coefficients (:attr:`SectionTables.coef`) of a section's block at its cell ``row``,
    ``col`` (SX, MX or float; ``offset`` the section's first coefficient pair): 16 of P1, or with ``second`` 32 of P1
    and P2 interleaved; the heel columns col − 1 .. col + 2 wrapped around the circle and reflected into the stored
    half (the tables are even in φ); ``cols`` those columns (:func:`heel_columns`) if computed once."""
    cols = heel_columns(col, n_phi) if cols is None else cols
    q = 2 * (offset + row * n_cols)
    out = []
    for da in range(4):
        base = q + 2 * da * n_cols
        for db in range(4):
            k = base + cols[db]
            out += [k, k + 1] if second else [k]
    return out


def gather(tab: SectionTables, index) -> ca.MX:
    """MX: the coefficients at the flat indices ``index`` (MX, any shape), same shape."""
    return ca.reshape(tab.constant()[ca.vec(index)], index.shape[0], index.shape[1])
