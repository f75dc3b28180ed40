"""Pressure forces from the instantaneous wetted hull, by sections, as a CasADi expression.

The hull model's restoring and Froude-Krylov forces (the large-roll model): at the ship's instantaneous pose
(heave, roll, pitch) and in any long-crested head-sea wave profile ζ(X, t) = Σ_j A_j cos(k_j X + ψ_j(t)), the
hydrostatic + incident-wave pressure

    p = ρ g (Σ_j ζ_j(X) e^{k_j min(Z, 0)} − Z)                       (Froude-Krylov with the Smith effect)

is integrated over the hull below the instantaneous free surface, the convention of
:meth:`prctl.hull.hydrostatics.Hydrostatics.generalized_forces` (the mesh integral it is checked against).

Method (chosen against two alternatives, by measurement; see the README's large-roll section):

* The hull is cut into sections (the offsets' stations and the midpoint of every interval, Simpson's rule per
  interval: exact for the volume of a hull that is linear between stations). The force is written as a volume
  integral, F = −∫_V ∇p dV + (the free-surface lid where p ≠ 0), so that per section only the wetted area a, its
  first moments and the waterline chord are needed. For a long-crested head wave p does not vary across the
  section, and these are **exact** for the polygon of the section cut by the (heeled) waterline: every edge of the
  polygon is clipped in closed form and the area integrals are edge sums by Green's theorem in the waterline frame
  (the waterline itself contributes nothing, so several chords of a non-convex section need no ordering). No
  table, no fit: exact at every heel, C¹ in the pose (the area's derivative is the chord), differentiable by
  CasADi. The alternative, sectional B-spline tables over (immersion, heel), is the option ``tables``
  (:mod:`prctl.model.sectional_tables`, ``hull_model_data(hull, wetted="tables")``): CasADi's own B-spline
  interpolants do not enter the SX section bodies, so the tables' 4 × 4 blocks are fetched by MX parametric
  indexing and the spline is SX arithmetic; measured on the S175 3.2x faster in simulation, within 0.03 % of these
  exact sections in GZ and 0.4 % in C44 (the study page's "Speed"); the exact clipping stays the default and the
  reference.
* The Smith decay e^{k_j min(Z, 0)} is taken at the centroid of each wetted section (the error is second order in
  k times the section's vertical spread: about 0.5 % of the dynamic pressure for the S175 in a wave of L_pp).
* In a trough the continued pressure does not vanish at the surface (ρ g ζ (e^{kζ} − 1) ≈ ρ g k ζ²); the lid term
  keeps the result equal to the integral over the hull surface alone.
* Evaluation (issue 28/30, measured by ``benchmarks/bench_hull_rhs.py``: the same forces within 1e-12 as before,
  the simulations 5-7x faster): each section is one SX function body (a few bodies, by polygon size, called once
  per section; compiled once in the simulator's batches) that rotates its polygon once for both cuts, clips every
  edge without divisions or selections (``_cut``), and takes the sums over the wave components before they
  multiply the section's moments; the polygons drop their collinear vertices (the same polygons); the
  components' phases are rotated from section to section (one sine and cosine per component and spacing); with
  the Smith effect a switch per section evaluates only the body for a crest or for a trough.

Frames as :mod:`prctl.hull.hydrostatics`: hull frame x forward, y to port, z up from the keel; earth X forward,
Z up from the calm water level, G at X = Y = 0; roll φ starboard down, pitch θ bow up, R = R_y(−θ) R_x(φ); the
generalized forces Q = [Q_z (heave, downwards), Q_φ, Q_θ] with the weight included. The position X of a section in
the wave is taken at its keel-line abscissa cos θ (x − x_G) (the shift by its height times sin θ is dropped: under
1 % of a wavelength for |θ| < 5°).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from prctl.errors import DataError
from prctl.model.sectional_tables import gather, heel_basis, heel_columns

__all__ = ["HullSections", "section_quantities", "wetted_forces"]


@dataclass(kw_only=True, frozen=True)
class HullSections:
    """A hull as closed section polygons along its length.

    Attributes
    ----------
    x : numpy.ndarray
        Station abscissae in the hull frame [m], shape (n,), increasing.
    weights : numpy.ndarray
        Quadrature weights along x [m], shape (n,) (Simpson per interval of the source stations).
    y, z : numpy.ndarray
        Vertices of each section's closed polygon, counter-clockwise in the (y, z) plane [m], shape (n, m): keel,
        port side up, deck, starboard side down (the last vertex joins the first).
    source : str
        Where the sections came from.
    """

    x: np.ndarray
    weights: np.ndarray
    y: np.ndarray
    z: np.ndarray
    source: str = ""

    def __post_init__(self):
        n = self.x.shape[0]
        if self.y.shape != self.z.shape or self.y.shape[0] != n or self.weights.shape != (n,):
            raise DataError("hull sections: x, weights, y and z do not agree in shape")
        if not (np.all(np.isfinite(self.y)) and np.all(np.isfinite(self.z))):
            raise DataError("hull sections: non-finite vertices")

    @property
    def n_sections(self) -> int:
        return int(self.x.shape[0])

    @property
    def n_vertices(self) -> int:
        return int(self.y.shape[1])

    @classmethod
    def from_rings(cls, x: np.ndarray, rings: np.ndarray, *, source: str = "") -> HullSections:
        """Sections from half-section rings ``(n_st, m, 2)`` of (y ≥ 0, z) from the keel up (a common
        parametrisation, as :meth:`prctl.hull.geometry.Offsets.mesh` uses), linear between stations: every
        interval gets its midpoint ring and Simpson weights."""
        x = np.asarray(x, dtype=float)
        rings = np.asarray(rings, dtype=float)
        if rings.ndim != 3 or rings.shape[0] != x.size or rings.shape[2] != 2 or x.size < 2:
            raise DataError("hull sections: rings must be (n_stations, m, 2) with n_stations = len(x) >= 2")
        xs, rs, ws = [x[0]], [rings[0]], [0.0]
        for i in range(x.size - 1):
            dx = x[i + 1] - x[i]
            xs += [0.5 * (x[i] + x[i + 1]), x[i + 1]]
            rs += [0.5 * (rings[i] + rings[i + 1]), rings[i + 1]]
            ws[-1] += dx / 6
            ws += [4 * dx / 6, dx / 6]
        R = np.array(rs)  # (n, m, 2)
        port = R  # keel (index 0) up the port side to the deck edge
        stbd = R[:, -1:0:-1, :] * np.array([-1.0, 1.0])  # from the deck edge down the starboard side, keel excluded
        y = np.concatenate([port[:, :, 0], stbd[:, :, 0]], axis=1)
        z = np.concatenate([port[:, :, 1], stbd[:, :, 1]], axis=1)
        return cls(x=np.array(xs), weights=np.array(ws), y=y, z=z, source=source)


def _pos(x):
    """max(x, 0), exactly, in three inlined operations (no call to the C library's fmax)."""
    return 0.5 * (x + ca.fabs(x))


def _edges(y, z, c, s):
    """What the cuts of polygons (n, m) at any level share at the heel (c, s) = (cos, sin): per vertex u = y c − z s
    (along the waterline, to port) and w = y s + z c (the height normal to it); per edge (vertex i to i + 1) its
    inverse slope du/dv (a level edge, |dv| ≤ 1e-12 m, as dv = −1e-12 m: wholly wet or wholly dry)."""
    Y, Z = (ca.DM(y), ca.DM(z)) if isinstance(y, np.ndarray) else (y, z)
    m = Y.shape[1]
    nxt = list(range(1, m)) + [0]
    u = c * Y - s * Z
    w = s * Y + c * Z
    dv = w[:, nxt] - w
    return u, w, (u[:, nxt] - u) / ca.if_else(ca.fabs(dv) > 1e-12, dv, -1e-12)


def _cut(edges, eta, second: bool = False, third: bool = False):
    """The integrals of :func:`section_quantities` of the polygons of ``edges`` (``_edges``) below v = w − η = 0.

    Every edge A → B is clipped in closed form: the ends of its wet part are its vertices moved along it down to
    the waterline, v → min(v, 0) and u → u − max(v, 0) du/dv (a wet vertex stays where it is). Every Green's-theorem
    field here vanishes where v = 0, so a dry edge (both ends moved onto the waterline) contributes nothing, wherever
    along it they land; only the chord (∫ du over the wet hull) is summed over the edges with a wet end.
    """
    u, w, slope = edges
    m = u.shape[1]
    nxt = list(range(1, m)) + [0]
    v = w - ca.repmat(eta, 1, m)
    over = _pos(v)  # max(v, 0): how far a vertex is above the waterline
    low = v - over  # min(v, 0)
    ua, ub = u - over * slope, u[:, nxt] - over[:, nxt] * slope
    va, vb = low, low[:, nxt]
    dU, dV, S, uu = ub - ua, vb - va, ua + ub, ua * ub
    vsq = va * va
    vv2 = vsq + vsq[:, nxt]  # v_a² + v_b²
    area = ca.sum2(S * dV) / 2
    Su = ca.sum2((S * S - uu) * dV) / 6  # (u_a² + u_a u_b + u_b²) dv / 6
    Sv = -ca.sum2((vv2 + va * vb) * dU) / 6
    wet = ca.if_else(ca.logic_or(over == 0, over[:, nxt] == 0), dU, 0)  # dU of the edges with a wet end
    chord = ca.sum2(wet)
    chord_u = ca.sum2(S * wet) / 2
    if not second:
        return area, Su, Sv, chord, chord_u
    ua2, ub2 = ua * ua, ub * ub
    Svv = -ca.sum2((va + vb) * vv2 * dU) / 12
    Suv = ca.sum2((ua2 * (3 * va + vb) + 2 * uu * (va + vb) + ub2 * (va + 3 * vb)) * dV) / 24
    Suu = ca.sum2(S * (ua2 + ub2) * dV) / 12 if third else None
    return area, Su, Sv, chord, chord_u, Svv, Suv, Suu


def section_quantities(y, z, phi, eta, second: bool = False):
    """Wetted-section integrals of polygons cut by the heeled waterline y sin φ + z cos φ = η.

    Parameters
    ----------
    y, z : numpy.ndarray, (n, m)
        Closed polygons (counter-clockwise) in the hull frame [m].
    phi : casadi.SX or float
        Heel [rad].
    eta : casadi.SX, (n, 1)
        Waterline level of each section in the heeled frame [m] (v = y sin φ + z cos φ).

    Returns
    -------
    a, Su, Sv, chord, chord_u : casadi.SX, (n, 1)
        Wetted area [m²]; ∫∫ u dA and ∫∫ (v − η) dA [m³] with u = y cos φ − z sin φ (along the waterline,
        positive to port) and v the height normal to it; the total waterline chord [m] and its first moment
        ∫ u dl [m²].
    Svv, Suv, Suu : casadi.SX, (n, 1)
        With ``second``: ∫∫ (v − η)² dA, ∫∫ u (v − η) dA and ∫∫ u² dA [m⁴] (Green's theorem with fields that
        vanish on, or move along, the waterline: −∮ (v − η)³/3 du, ∮ u² (v − η)/2 dv and ∮ u³/3 dv).
    """
    return _cut(_edges(y, z, ca.cos(phi), ca.sin(phi)), eta, second, second)


#: rows of the wave input of the per-section function, per component j (what the sections share, computed once)
_WAVE_ROWS = ("A", "cX", "k", "cZ1", "cZ2", "cZ3", "cD1", "cL", "cS", "cY0", "cY1", "cY2")


def _wave_rows(A, kk, kxv, kyv, rg, smith: bool, oblique: bool):
    """The wave input (rows ``_WAVE_ROWS`` as far as used, one column per component): A_j, −ρ g k_x,j A_j and
    the products of ρ g A_j with powers of k_j, k_x,j, k_y,j that the sections' sums take."""
    rgA = rg * A
    rows = [A, -rgA * kxv]
    if smith:
        rows += [kk, rgA * kk, rgA * kk**2, rgA * kk**3 / 2, -rgA * kk * kxv, rgA]
    if oblique:
        rows += [-A * kyv, -rgA * kyv, -rgA * kk * kyv, -rgA * kk**2 * kyv]
    return ca.vertcat(*rows)


def _phases(xb: np.ndarray, kxc, phase):
    """cos and sin of the components' phases k_x,j cos θ X_i + ψ_j at the sections X_i = ``xb``, one (n_comp, 1)
    pair per section: at the first section directly, then section by section as a rotation by k_x,j cos θ
    (X_i − X_i−1), one sine and cosine per component and distinct spacing of the sections (the rounding grows by
    about 1e-16 per section)."""
    arg = kxc * xb[0] + phase
    C, S = [ca.cos(arg)], [ca.sin(arg)]
    turns = {}
    for dx in np.diff(xb):
        key = next((d for d in turns if abs(d - dx) <= 1e-12 * max(1.0, abs(dx))), None)
        if key is None:
            key = float(dx)
            turns[key] = (ca.cos(kxc * key), ca.sin(kxc * key))
        c, s = turns[key]
        C.append(C[-1] * c - S[-1] * s)
        S.append(S[-1] * c + C[-2] * s)
    return C, S


def _between(a, p, b, tol: float) -> bool:
    """Whether the point p lies on the segment a-b within ``tol`` [m]."""
    d, q = b - a, p - a
    L2 = float(d @ d)
    if L2 == 0.0:
        return float(np.hypot(*q)) <= tol
    t = float(q @ d) / L2
    return abs(d[0] * q[1] - d[1] * q[0]) <= tol * np.sqrt(L2) and -1e-12 <= t <= 1 + 1e-12


def _polygons(sec: HullSections, tol: float = 1e-9, multiple: int = 4) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each section's polygon without its vertices that lie on the segment between their neighbours within ``tol``
    [m] (repeated points, points along straight sides, keels and decks: a third of the S175's): the same polygon,
    so the same integrals (within ``tol`` times its perimeter in area), from fewer edges. Padded by repeating the
    last vertex (an edge of no length contributes exactly nothing) to a multiple of ``multiple`` vertices, so
    that few polygon sizes (compiled function bodies) remain."""
    out = []
    for yi, zi in zip(sec.y, sec.z, strict=True):
        P = np.stack([yi, zi], axis=1)
        keep = []
        for p in P:
            while len(keep) >= 2 and _between(keep[-2], keep[-1], p, tol):
                keep.pop()
            keep.append(p)
        changed = True
        while changed and len(keep) > 3:  # the seam between the last vertex and the first
            changed = False
            if _between(keep[-2], keep[-1], keep[0], tol):
                keep.pop()
                changed = True
            elif _between(keep[-1], keep[0], keep[1], tol):
                keep.pop(0)
                changed = True
        Q = np.array(keep)
        pad = -len(Q) % multiple
        Q = np.concatenate([Q, np.repeat(Q[-1:], pad, axis=0)])
        out.append((Q[:, 0].copy(), Q[:, 1].copy()))
    return out


def _section_forces(m: int, n_comp: int, *, KG: float, rg: float, smith: bool, oblique: bool,
                    where: str = "", tables=None) -> ca.Function:
    """``sec(y, z, xb, w, cos, sin, zG, cphi, sphi, ct, st, wave) -> (FZ, Mx, My, Mz, FY)``: one section's share (its
    quadrature weight w included) of the sums of :func:`wetted_forces`, as one SX Function of a polygon of ``m``
    vertices in a wave of ``n_comp`` components (cos and sin of their phases at the section), called once per
    section.

    In one body: the wave at the section, both cuts (the wetted part, and below min(0, ζ) for the Smith decay)
    from one rotation of the polygon, their moments, and the pressure integrals, where the sums over the
    components are taken before the multiplication by the section's moments (the same terms, regrouped). With
    the Smith effect, the body for a section in a trough (``where="trough"``: ζ ≤ 0, so that min(0, ζ) = ζ) has
    one cut for both, the body for a section in a crest (``"crest"``: ζ > 0) takes min(0, ζ) = 0 (no decay on the
    lid); each equals the general body (``""``) there.

    With ``tables`` (:class:`prctl.model.sectional_tables.SectionTables`) the cuts come from the section's tables
    instead of its polygon: inputs ``Gh`` (16 P1 coefficients at the wetted cut), ``Gl`` (32 of P1 and P2 at the cut
    below min(0, ζ)), their rows ``rh``, ``rl`` and heel column ``col`` (:func:`_section_cells`), the section's
    ``zc``, ``eta0``, ``ncell``, and ``phi`` (the roll) in place of ``y``, ``z`` (``m`` is then unused)."""
    xb, wt, zG, cph, sph, ct, st = (ca.SX.sym(n) for n in ("xb", "w", "zG", "cphi", "sphi", "ct", "st"))
    Cs, Ss = ca.SX.sym("cos", n_comp), ca.SX.sym("sin", n_comp)
    W = ca.SX.sym("wave", 2 + 6 * smith + 4 * oblique, n_comp)
    if tables is None:
        y, z = ca.SX.sym("y", m), ca.SX.sym("z", m)
        geometry, names = [y, z], ["y", "z"]
    else:
        Gh, Gl, hw = ca.SX.sym("Gh", 16), ca.SX.sym("Gl", 32), ca.SX.sym("hw", 12)
        rh, rl, col, zc, e0, nc, phi = (ca.SX.sym(n) for n in ("rh", "rl", "col", "zc", "eta0", "ncell", "phi"))
        geometry, names = [Gh, Gl, rh, rl, col, zc, e0, nc, phi, hw], ["Gh", "Gl", "rh", "rl", "col", "zc", "eta0",
                                                                       "ncell", "phi", "hw"]
        # along the hull the cut's heel is the roll: its weights computed once for all sections (input hw)
        heel_w = None if oblique else (tuple(hw[0:4].nz), tuple(hw[4:8].nz), tuple(hw[8:12].nz))
    frame = _cut_frame(n_comp, xb, zG, cph, sph, ct, st, Cs, Ss, W, smith=smith, oblique=oblique, where=where,
                       phi=None if tables is None else phi)
    row, hb, zeta, pX, slope, pY, r, cd, sd, cps, sps, h, level, phi_eff = frame
    C, S = Cs.T, Ss.T
    if tables is None:
        edges = _edges(y.T, z.T, cps, sps)

        def cut(lev, second, third):
            return _cut(edges, lev, second, third)
    else:
        from prctl.model.sectional_tables import cut_quantities

        def cut(lev, second, third):
            return cut_quantities(Gl if second else Gh, rl if second else rh, lev, phi_eff, zc, e0, nc, tables.deta,
                                  tables.dphi, col, cps, sps, second, third, heel_w)

    def region(hh, second=False):
        """Area a, first moments ∫∫ Y, ∫∫ (Z − Z_G), ∫∫ X dA (earth, about G), chord and the lid's ∫ Y dl,
        ∫ (Z − Z_G) dl of the section below the line at height hh; with ``second`` also ∫∫ (Z − Z_c)² dA,
        ∫∫ Y (Z − Z_c) dA and ∫∫ Y² dA."""
        out = cut(hh + KG * cps, second, second and oblique)
        a, Su, Sv, chord, chord_u = out[:5]
        U1, V1 = Su + KG * sps * a, Sv + hh * a  # ∫∫ U', ∫∫ V' about G in the cut's frame
        SY, SV = cd * U1 - sd * V1, sd * U1 + cd * V1
        lU, lV = chord_u + KG * sps * chord, hh * chord
        lY, lVr = cd * lU - sd * lV, sd * lU + cd * lV
        first = (a, SY, st * xb * a + ct * SV, ct * xb * a - st * SV, chord, lY, st * xb * chord + ct * lVr)
        if not second:
            return first
        ia = 1 / (a + 1e-9)
        Ivv = out[5] - Sv**2 * ia
        Iuv = out[6] - Su * Sv * ia
        if not oblique:
            return (*first, ct**2 * Ivv, ct * Iuv, None)
        Iuu = out[7] - Su**2 * ia
        IVV = sd**2 * Iuu + 2 * sd * cd * Iuv + cd**2 * Ivv
        IYV = cd * sd * Iuu + (cd**2 - sd**2) * Iuv - sd * cd * Ivv
        IYY = cd**2 * Iuu - 2 * cd * sd * Iuv + sd**2 * Ivv
        return (*first, ct**2 * IVV, ct * IYV, IYY + SY**2 * ia)

    smith = bool(n_comp and smith)
    trough = smith and where == "trough"
    wetted = region(h, second=trough)
    a, SY, SZ, SX, chord, lidY, lidZ = wetted[:7]
    PZ, PZY, PZX = -rg * a, -rg * SY, -rg * SX
    PY = PYZ = PYX = 0.0
    if smith:
        # the Smith decay acts below the calm water level only: the part of the section below the line at
        # min(0, ζ) (tilted as the surface; its wedge against the level Z = 0 in a crest is of order k S B/2),
        # where e^{kZ} is integrated to second order about its centroid Z_c (∫∫ e^{kZ} = e^{kZ_c} (a + k² V/2),
        # ∫∫ Y e^{kZ} = e^{kZ_c} (S_Y + k C), ∫∫ (Z − Z_G) e^{kZ} = e^{kZ_c} (S_Z + k V) with V, C the second
        # moments; ∫∫ Y² e^{kZ} to leading order)
        below = wetted if trough else region(hb, second=True)
        a0, SY0, SZ0, SX0, _, _, _, V0, C0, YY0 = below
        Zc = zG + SZ0 / (a0 + 1e-9)
        E = ca.exp(row["k"] * ca.fmin(Zc, 0))
        q, t = C * E, S * E  # each component's cos, sin times its decay at the centroid

        def total(name, x):
            return ca.sum2(row[name] * x)

        Z1, D0, D1 = total("cZ1", q), total("cX", t), total("cD1", t)
        PZ = PZ + a0 * Z1 + V0 * total("cZ3", q)
        PZY = PZY + SY0 * Z1 + C0 * total("cZ2", q)
        PZX = PZX + SX0 * Z1
        # in a crest's layer above Z = 0 the pressure gradient has no decay
        PXY = SY0 * D0 + C0 * D1 + pX * (SY - SY0)
        PXZ = SZ0 * D0 + V0 * D1 + pX * (SZ - SZ0)
        lid = C if where == "crest" else C * ca.exp(row["k"] * level)
        pL = -rg * zeta + total("cL", lid)  # the lid's pressure (in a crest zero: ρ g (ζ − ζ))
        if tables is not None and where == "crest":
            pL = 0.0  # exactly (the chord is then not needed)
        if oblique:
            Y0, Y1, Y2 = total("cY0", t), total("cY1", t), total("cY2", t)
            PZ = PZ + SY0 * Y1 + C0 * Y2
            PZY = PZY + YY0 * Y1
            PZX = PZX + ct * xb * SY0 * Y1
            PY = a0 * Y0 + V0 * Y2 / 2 + pY * (a - a0)
            PYZ = SZ0 * Y0 + V0 * Y1 + pY * (SZ - SZ0)
            PYX = SX0 * Y0 + pY * (SX - SX0)
    else:  # the hydrostatic pressure under the profile: no pressure on the lid
        PXY, PXZ, pL = pX * SY, pX * SZ, 0.0
        if oblique:
            PY, PYZ, PYX = pY * a, pY * SZ, pY * SX
    X_lid = ct * xb - st * h
    FZ = -PZ + pL * chord * cd
    Mx = -PZY + pL * (cd * lidY + sd * lidZ) + PYZ
    My = -PXZ + PZX - X_lid * pL * chord * cd
    Mz = PXY - (PYX + X_lid * pL * chord * sd)
    FY = -PY - pL * chord * sd
    out = [wt * v for v in (FZ, Mx, My, Mz, FY)]
    size = m if tables is None else "tables"
    name = f"hull_section_forces_{size}_{n_comp}{'_smith' if smith else ''}{'_' + where if smith and where else ''}"
    return ca.Function(f"{name}{'_oblique' if oblique else ''}",
                       [*geometry, xb, wt, Cs, Ss, zG, cph, sph, ct, st, W], out,
                       [*names, "xb", "w", "cos", "sin", "zG", "cphi", "sphi", "ct", "st", "wave"],
                       ["FZ", "Mx", "My", "Mz", "FY"])


def _cut_frame(n_comp, xb, zG, cph, sph, ct, st, Cs, Ss, W, *, smith: bool, oblique: bool, where: str, phi=None):
    """What a section's cuts share (SX): the wave input's rows by name, the heights of the cut below min(0, ζ) and of
    the wetted cut ``h`` (both above G normal to the waterline in the tilted section frame), the wave ``zeta``, its
    gradients ``pX``, ``slope``, ``pY``, the tilt ``r``, ``cd``, ``sd``, the cut's heel ``cps``, ``sps``, the wetted
    cut ``h``, ``level`` = min(0, ζ) and, given the roll ``phi``, the cut's heel angle ``phi_eff``."""
    C, S = Cs.T, Ss.T  # (1, n_comp)
    n_rows = 2 + 6 * smith + 4 * oblique
    row = dict(zip(_WAVE_ROWS[:2] + (_WAVE_ROWS[2:8] if smith else ()) + (_WAVE_ROWS[8:] if oblique else ()),
                   (W[i, :] for i in range(n_rows)), strict=True))
    zeta = ca.sum2(row["A"] * C)
    pX = ca.sum2(row["cX"] * S)  # ∂p/∂X without the decay
    slope = pY = 0.0
    phi_eff = phi
    if oblique:  # the cut: c_δ V − s_δ Y < h, a heel of φ − δ in the section (tan δ = ∂ζ/∂Y / cos θ)
        slope = ca.sum2(row["cS"] * S)  # ∂ζ/∂Y at the centreline
        pY = ca.sum2(row["cY0"] * S)  # ∂p/∂Y without the decay
        r = ca.sqrt(ct**2 + slope**2)
        cd, sd = ct / r, slope / r
        cps, sps = cph * cd + sph * sd, sph * cd - cph * sd
        if phi is not None:
            phi_eff = phi - ca.atan2(slope, ct)
    else:
        r, cd, sd, cps, sps = ct, 1.0, 0.0, cph, sph
    h = (zeta - zG - st * xb) / r  # the waterline's height above G, normal to it in the (tilted) section frame
    level = 0.0 if where == "crest" else ca.fmin(zeta, 0)  # min(0, ζ)
    below = (level - zG - st * xb) / r
    return row, below, zeta, pX, slope, pY, r, cd, sd, cps, sps, h, level, phi_eff


def wetted_forces(sec: HullSections, *, xG: float, KG: float, mass: float, rho: float, g: float, zG, phi, theta,
                  amplitude, k, phase, kx=None, ky=None, smith: bool = True, lateral: bool = False, tables=None):
    """Generalized forces Q = [Q_z, Q_φ, Q_θ] [N, N m, N m] of the pressure on the wetted hull, weight included.

    Parameters
    ----------
    sec : HullSections
    xG, KG : float
        Centre of gravity in the hull frame [m].
    mass, rho, g : float
        Ship mass [kg], water density [kg/m³], gravity [m/s²].
    zG, phi, theta : casadi.SX or float
        Height of G above the calm water level [m], roll and pitch [rad] (absolute, not from equilibrium).
    amplitude, k, phase : sequence of casadi.SX or float
        The wave's components: amplitude A_j [m], wave number k_j [1/m], phase ψ_j [rad]; empty sequences for calm
        water.
    kx, ky : sequence, optional
        The components' wave-number vectors in the ship's frame [1/m]: ζ_j = A_j cos(k_x,j X + k_y,j Y + ψ_j), X from
        G forward, Y to port; for waves travelling in the direction χ from the bow, k_x = −k cos χ, k_y = −k sin χ.
        Default: head seas (k_x = k, k_y = 0). Across each section the surface is taken as its tangent plane at the
        centreline (exact along the hull; the curvature across the beam, of relative order (k_y B/2)²/2, is
        dropped), and the dynamic pressure as linear in Y there: the wetted polygon is cut by that tilted line in
        closed form, and the lateral pressure gradient gives the Froude-Krylov roll moment of oblique seas.
    smith : bool
        The Froude-Krylov pressure with the Smith effect (default), or the hydrostatic pressure under the wave
        profile ρ g (ζ − Z) (``False``: the 'GM in waves' convention).
    lateral : bool
        Also return the sway force F_Y [N] (to port) as a fourth row (not part of the 3-DOF model; for checks).
    tables : prctl.model.sectional_tables.SectionTables, optional
        The sections' tables (:func:`prctl.model.sectional_tables.build_section_tables` of ``sec``): the cuts from
        their splines instead of the polygons' closed form (the same formulas otherwise); MX or numeric arguments.

    Returns
    -------
    casadi.SX, (3, 1) (or (4, 1) with ``lateral``): SX for SX or numeric arguments, MX for MX ones (then the
    sections are calls of one ``_section_forces``); with ``tables`` MX, or DM for numeric arguments.
    """
    if tables is not None:
        return _tabled_forces(sec, tables, xG=xG, KG=KG, mass=mass, rho=rho, g=g, zG=zG, phi=phi, theta=theta,
                              amplitude=amplitude, k=k, phase=phase, kx=kx, ky=ky, smith=smith, lateral=lateral)
    n_comp, smith, oblique, rg, ct, st, xb, A, C, S, wave = _wave_inputs(sec, xG, theta, amplitude, k, phase, kx, ky,
                                                                         rho, g, smith)
    if not n_comp:
        C = S = [ca.DM.zeros(0, 1)] * sec.n_sections
    polygons = _polygons(sec)
    sizes = sorted({y.size for y, _ in polygons})

    def body(m, where=""):
        return _section_forces(m, n_comp, KG=KG, rg=rg, smith=smith, oblique=oblique, where=where)

    shared = (zG, ca.cos(phi), ca.sin(phi), ct, st, wave)
    args = [(y, z, xb[i], sec.weights[i], C[i], S[i], *shared) for i, (y, z) in enumerate(polygons)]
    # one call per section, of a few function bodies (for MX arguments: compiled once, the shared arguments not
    # copied); with the Smith effect and MX arguments, the body for a section in a crest or in a trough (a switch:
    # only the branch taken is evaluated)
    if smith and any(isinstance(v, ca.MX) for v in shared):
        f = {m: ca.Function.conditional(f"hull_section_switch_{m}_{n_comp}{'_oblique' if oblique else ''}",
                                        [body(m, "crest")], body(m, "trough")) for m in sizes}
        parts = [f[a[0].size](ca.dot(A, a[4]) <= 0, *a) for a in args]
    else:
        f = {m: body(m) for m in sizes}
        parts = [f[a[0].size](*a) for a in args]
    return _generalised(*(sum(p[j] for p in parts) for j in range(5)), mass=mass, g=g, ct=ct, st=st, lateral=lateral)


def _tabled_forces(sec: HullSections, tab, *, xG, KG, mass, rho, g, zG, phi, theta, amplitude, k, phase, kx, ky,
                   smith, lateral):
    """:func:`wetted_forces` with the cuts from the sections' tables: all sections at once (MX): their cells (one SX
    body mapped over the sections), the tables' blocks there (one parametric gather each), the forces (one SX body
    mapped over the sections; with the Smith effect a switch per section between crest and trough)."""
    args = [zG, phi, theta, *amplitude, *k, *phase, *(kx or []), *(ky or [])]
    if any(isinstance(v, ca.SX) for v in args):
        raise DataError("the sectional tables' forces take MX or numeric arguments (CasADi's parametric indexing)")
    if tab.n_sections != sec.n_sections:
        raise DataError(f"the tables have {tab.n_sections} sections, the hull {sec.n_sections}")
    if not any(isinstance(v, ca.MX) for v in args):  # numeric: evaluate the MX expression
        q = ca.MX.sym("q", 3)
        out = _tabled_forces(sec, tab, xG=xG, KG=KG, mass=mass, rho=rho, g=g, zG=q[0], phi=q[1], theta=q[2],
                             amplitude=amplitude, k=k, phase=phase, kx=kx, ky=ky, smith=smith, lateral=lateral)
        return ca.Function("Q", [q], [out])(ca.vertcat(zG, phi, theta))
    n_comp, smith, oblique, rg, ct, st, xb, A, C, S, wave = _wave_inputs(sec, xG, theta, amplitude, k, phase, kx, ky,
                                                                         rho, g, smith)
    n = sec.n_sections
    C, S = (ca.horzcat(*C), ca.horzcat(*S)) if n_comp else (ca.DM.zeros(0, n), ca.DM.zeros(0, n))
    shared = (zG, ca.cos(phi), ca.sin(phi), ct, st, wave)
    per = [ca.DM(v).T for v in (tab.z_c, tab.eta0, tab.n_cells.astype(float))]
    cells = _section_cells(n_comp, tab, KG=KG, smith=smith, oblique=oblique).map(n)
    cols = ca.DM.zeros(4, 1) if oblique else ca.vertcat(*heel_columns(ca.floor(phi / tab.dphi), tab.n_phi))
    rh, rl, col, index = cells(ca.DM(xb).T, C, S, *per, ca.DM(tab.offset.astype(float)).T, phi, cols, *shared)
    G = gather(tab, index)
    Gh = G[:16, :]
    Gl = G[16:, :] if smith else ca.DM.zeros(32, n)
    if oblique:
        hw = ca.DM.zeros(12, 1)
    else:
        col0, wts = heel_basis(phi, tab.dphi)
        hw = ca.vertcat(*wts[0], *wts[1], *wts[2])
        col = ca.repmat(col0, 1, n)
    geometry = (Gh, Gl, rh, rl, col, *per, phi, hw)
    rest = (ca.DM(xb).T, ca.DM(sec.weights).T, C, S, *shared)

    def body(where=""):
        return _section_forces(0, n_comp, KG=KG, rg=rg, smith=smith, oblique=oblique, where=where, tables=tab)

    if smith:
        f = ca.Function.conditional(f"hull_section_switch_tables_{n_comp}{'_oblique' if oblique else ''}",
                                    [body("crest")], body("trough"))
        parts = f.map(n)(ca.mtimes(A.T, C) <= 0, *geometry, *rest)
    else:
        parts = body().map(n)(*geometry, *rest)
    return _generalised(*(ca.sum2(p) for p in parts), mass=mass, g=g, ct=ct, st=st, lateral=lateral)


def _wave_inputs(sec: HullSections, xG, theta, amplitude, k, phase, kx, ky, rho, g, smith):
    """What both ways of :func:`wetted_forces` take of the wave: ``(n_comp, smith, oblique, ρg, cos θ, sin θ, x_b,
    A, C, S, wave)`` with the sections' phase lists ``C``, ``S`` (None without components) and the wave rows."""
    amplitude, k, phase = list(amplitude), list(k), list(phase)
    kx = list(k) if kx is None else list(kx)
    ky = [0.0] * len(kx) if ky is None else list(ky)
    oblique = any(not (isinstance(v, (int, float)) and v == 0.0) for v in ky)
    n_comp = len(amplitude)
    smith = bool(smith and n_comp)
    rg = rho * g
    ct, st = ca.cos(theta), ca.sin(theta)
    xb = sec.x - xG
    if not n_comp:
        return n_comp, smith, oblique, rg, ct, st, xb, None, None, None, ca.DM.zeros(2, 0)
    A, kk, ps, kxv, kyv = (ca.vertcat(*v) for v in (amplitude, k, phase, kx, ky))
    C, S = _phases(xb, kxv * ct, ps)
    return n_comp, smith, oblique, rg, ct, st, xb, A, C, S, _wave_rows(A.T, kk.T, kxv.T, kyv.T, rg, smith, oblique)


def _generalised(FZ, Mx, My, Mz, FY, *, mass, g, ct, st, lateral):
    """Q = [Q_z, Q_φ, Q_θ] (and the sway force with ``lateral``) of the summed section forces and moments."""
    Qz = -(FZ - mass * g)
    Qphi = Mx * ct + Mz * st
    Qtheta = -My
    if lateral:
        return ca.vertcat(Qz, Qphi, Qtheta, FY)
    return ca.vertcat(Qz, Qphi, Qtheta)


def _section_cells(n_comp: int, tab, *, KG: float, smith: bool, oblique: bool) -> ca.Function:
    """``cells(xb, cos, sin, zc, eta0, ncell, offset, phi, cols, zG, cphi, sphi, ct, st, wave) -> (rh, rl, col,
    index)``: one section's
    spline cells (rows of the wetted cut and of the cut below min(0, ζ), heel column) in its tables and the flat
    indices of their blocks, from the same expressions as :func:`_section_forces`."""
    from prctl.model.sectional_tables import block_indices, cell

    xb, zG, cph, sph, ct, st, zc, e0, nc, off, phi = (ca.SX.sym(v) for v in ("xb", "zG", "cphi", "sphi", "ct", "st",
                                                                               "zc", "eta0", "ncell", "offset", "phi"))
    Cs, Ss, cols = ca.SX.sym("cos", n_comp), ca.SX.sym("sin", n_comp), ca.SX.sym("cols", 4)
    W = ca.SX.sym("wave", 2 + 6 * smith + 4 * oblique, n_comp)
    _, hb, _, _, _, _, _, _, _, cps, sps, h, _, phi_eff = _cut_frame(n_comp, xb, zG, cph, sph, ct, st, Cs, Ss, W,
                                                                     smith=smith, oblique=oblique, where="", phi=phi)
    rh, col = cell(h + KG * cps, phi_eff, zc, e0, nc, tab.deta, tab.dphi, cps)
    rl, _ = cell(hb + KG * cps, phi_eff, zc, e0, nc, tab.deta, tab.dphi, cps)
    # along the hull the heel columns are the roll's, shared by all sections (input cols)
    heel = heel_columns(col, tab.n_phi) if oblique else list(cols.nz)
    index = block_indices(off, rh, col, tab.n_phi, tab.n_cols, False, heel)
    if smith:
        index += block_indices(off, rl, col, tab.n_phi, tab.n_cols, True, heel)
    return ca.Function(f"hull_section_cells_{n_comp}{'_smith' if smith else ''}{'_oblique' if oblique else ''}",
                       [xb, Cs, Ss, zc, e0, nc, off, phi, cols, zG, cph, sph, ct, st, W],
                       [rh, rl, col, ca.vertcat(*index)])
