"""The wetted-hull forces as prctl computed them before the fused per-section function (issue 28/30 "speed"):
kept unchanged for benchmarks/bench_hull_rhs.py, which compares it with :mod:`prctl.model.wetted` in one process
(speed and equality). Not imported by prctl.

Pressure forces from the instantaneous wetted hull, by sections, as a CasADi expression.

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
  CasADi. The alternative of sectional B-spline tables over (immersion, heel) was refused: CasADi's B-spline
  interpolants do not enter SX graphs (the simulator's compiled RK4 batches), and a 2-D table per section costs
  more memory and loses exactness at the deck edge.
* The Smith decay e^{k_j min(Z, 0)} is taken at the centroid of each wetted section (the error is second order in
  k times the section's vertical spread: about 0.5 % of the dynamic pressure for the S175 in a wave of L_pp).
* In a trough the continued pressure does not vanish at the surface (ρ g ζ (e^{kζ} − 1) ≈ ρ g k ζ²); the lid term
  keeps the result equal to the integral over the hull surface alone.

Frames as :mod:`prctl.hull.hydrostatics`: hull frame x forward, y to port, z up from the keel; earth X forward,
Z up from the calm water level, G at X = Y = 0; roll φ starboard down, pitch θ bow up, R = R_y(−θ) R_x(φ); the
generalized forces Q = [Q_z (heave, downwards), Q_φ, Q_θ] with the weight included. The position X of a section in
the wave is taken at its keel-line abscissa cos θ (x − x_G) (the shift by its height times sin θ is dropped: under
1 % of a wavelength for |θ| < 5°).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from prctl.model.wetted import HullSections

__all__ = ["section_quantities", "wetted_forces"]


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
    n, m = y.shape
    Y, Zh = (ca.DM(y), ca.DM(z)) if isinstance(y, np.ndarray) else (y, z)
    c, s = ca.cos(phi), ca.sin(phi)
    u = c * Y - s * Zh  # (n, m)
    v = s * Y + c * Zh - ca.repmat(eta, 1, m)
    nxt = list(range(1, m)) + [0]
    uA, vA = u, v
    uB, vB = u[:, nxt], v[:, nxt]
    den = vA - vB
    safe = ca.if_else(ca.fabs(den) > 1e-12, den, 1e-12)
    tx = ca.fmin(ca.fmax(vA / safe, 0), 1)  # where the edge crosses v = 0
    inA, inB = vA <= 0, vB <= 0
    tA = ca.if_else(inA, 0, tx)
    tB = ca.if_else(inB, 1, tx)
    keep = ca.if_else(inA + inB > 0, 1, 0)
    du, dv = uB - uA, vB - vA
    ua, va = uA + tA * du, vA + tA * dv
    ub, vb = uA + tB * du, vA + tB * dv
    ua, ub, va, vb = ua * keep, ub * keep, va * keep, vb * keep
    ones = ca.DM.ones(m, 1)
    del n
    area = ((ua + ub) / 2 * (vb - va)) @ ones
    Su = ((ua * ua + ua * ub + ub * ub) / 6 * (vb - va)) @ ones
    Sv = -((va * va + va * vb + vb * vb) / 6 * (ub - ua)) @ ones
    chord = (ub - ua) @ ones
    chord_u = ((ub * ub - ua * ua) / 2) @ ones
    if not second:
        return area, Su, Sv, chord, chord_u
    Svv = -((va * va * va + va * va * vb + va * vb * vb + vb * vb * vb) / 12 * (ub - ua)) @ ones
    Suv = ((ua * ua * (3 * va + vb) + 2 * ua * ub * (va + vb) + ub * ub * (va + 3 * vb)) / 24 * (vb - va)) @ ones
    Suu = ((ua * ua * ua + ua * ua * ub + ua * ub * ub + ub * ub * ub) / 12 * (vb - va)) @ ones
    return area, Su, Sv, chord, chord_u, Svv, Suv, Suu


def section_function(m: int, second: bool = False) -> ca.Function:
    """``sec(y, z, phi, eta) -> (a, Su, Sv, chord, chord_u[, Svv, Suv])`` of one polygon of ``m`` vertices (column
    vectors): :func:`section_quantities` as one SX Function, to be mapped over the sections (compact generated
    code: the sections share one body instead of being unrolled)."""
    y, z = ca.SX.sym("y", 1, m), ca.SX.sym("z", 1, m)
    phi, eta = ca.SX.sym("phi"), ca.SX.sym("eta")
    out = section_quantities(y, z, phi, eta, second)
    names = ["a", "Su", "Sv", "chord", "chord_u"] + (["Svv", "Suv", "Suu"] if second else [])
    return ca.Function(f"hull_section_{m}{'_2' if second else ''}", [y.T, z.T, phi, eta], list(out),
                       ["y", "z", "phi", "eta"], names)


def wetted_forces(sec: HullSections, *, xG: float, KG: float, mass: float, rho: float, g: float, zG, phi, theta,
                  amplitude, k, phase, kx=None, ky=None, smith: bool = True, lateral: bool = False):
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

    Returns
    -------
    casadi.SX, (3, 1) (or (4, 1) with ``lateral``)
    """
    rg = rho * g
    ct, st = ca.cos(theta), ca.sin(theta)
    xb = ca.DM(sec.x - xG)
    X = ct * xb
    n = sec.n_sections
    kx = list(k) if kx is None else list(kx)
    ky = [0.0] * len(kx) if ky is None else list(ky)
    oblique = any(not (isinstance(v, (int, float)) and v == 0.0) for v in ky)
    zeta = ca.DM.zeros(n, 1)
    slope = ca.DM.zeros(n, 1)  # ∂ζ/∂Y at the centreline
    comps = []
    for A, kk, ps, kxj, kyj in zip(amplitude, k, phase, kx, ky, strict=True):
        arg = kxj * X + ps
        zj, sn = A * ca.cos(arg), A * ca.sin(arg)
        dzj, szj = -kxj * sn, -kyj * sn
        comps.append((kk, zj, dzj, szj))
        zeta = zeta + zj
        if oblique:
            slope = slope + szj
    if oblique:  # the cut: c_δ V − s_δ Y < h, a heel of φ − δ in the section
        r = ca.sqrt(ct**2 + slope**2)
        cd, sd = ct / r, slope / r
        phis = phi - ca.atan2(slope, ct)
    else:
        r, cd, sd, phis = ct, 1.0, 0.0, phi
    h = (zeta - zG - st * xb) / r  # the waterline's height above G, normal to it in the (tilted) section frame
    Yv, Zv = ca.DM(sec.y.T), ca.DM(sec.z.T)
    cps, sps = ca.cos(phis), ca.sin(phis)

    def region(hh, second=False):
        """Area a, first moments ∫∫ Y, ∫∫ (Z − Z_G), ∫∫ X dA (earth, about G), chord and the lid's ∫ Y dl,
        ∫ (Z − Z_G) dl of the section below the line at height hh; with ``second`` also ∫∫ (Z − Z_c)² dA,
        ∫∫ Y (Z − Z_c) dA and ∫∫ Y² dA."""
        lev = hh + KG * cps
        if isinstance(phi, ca.MX) or isinstance(hh, ca.MX) or isinstance(slope, ca.MX):
            ph = ca.repmat(phis, 1, n) if (not oblique or phis.shape[0] == 1) else phis.T
            out = section_function(sec.n_vertices, second).map(n)(Yv, Zv, ph, lev.T)
            out = [o.T for o in out]
        else:
            out = section_quantities(sec.y, sec.z, phis, lev, second)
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

    a, SY, SZ, SX, chord, lidY, lidZ = region(h)
    pL = -rg * zeta  # the pressure on the free surface inside the section (the lid), at the centreline
    pX = ca.DM.zeros(n, 1)  # ∂p/∂X without the decay
    pY = ca.DM.zeros(n, 1)  # ∂p/∂Y without the decay
    PY, PYZ, PYX = ca.DM.zeros(n, 1), ca.DM.zeros(n, 1), ca.DM.zeros(n, 1)
    if comps and smith:
        # the Smith decay acts below the calm water level only: the part of the section below the line at
        # min(0, ζ) (tilted as the surface; its wedge against the level Z = 0 in a crest is of order k S B/2),
        # where e^{kZ} is integrated to second order about its centroid Z_c (∫∫ e^{kZ} = e^{kZ_c} (a + k² V/2),
        # ∫∫ Y e^{kZ} = e^{kZ_c} (S_Y + k C), ∫∫ (Z − Z_G) e^{kZ} = e^{kZ_c} (S_Z + k V) with V, C the second
        # moments; ∫∫ Y² e^{kZ} to leading order)
        a0, SY0, SZ0, SX0, _, _, _, V0, C0, YY0 = region((ca.fmin(zeta, 0) - zG - st * xb) / r, second=True)
        Zc = zG + SZ0 / (a0 + 1e-9)
        PZ, PZY, PZX = -rg * a, -rg * SY, -rg * SX
        PXY, PXZ = ca.DM.zeros(n, 1), ca.DM.zeros(n, 1)
        for kk, zj, dzj, szj in comps:
            E = ca.exp(kk * ca.fmin(Zc, 0))
            IA, IY, IZ, IX = E * (a0 + kk**2 / 2 * V0), E * (SY0 + kk * C0), E * (SZ0 + kk * V0), E * SX0
            PZ = PZ + rg * kk * zj * IA
            PZY = PZY + rg * kk * zj * IY
            PZX = PZX + rg * kk * zj * IX
            PXY = PXY + rg * dzj * IY
            PXZ = PXZ + rg * dzj * IZ
            pL = pL + rg * zj * ca.exp(kk * ca.fmin(zeta, 0))
            pX = pX + rg * dzj
            if oblique:
                PZ = PZ + rg * kk * szj * IY
                PZY = PZY + rg * kk * szj * E * YY0
                PZX = PZX + rg * kk * szj * E * ct * xb * SY0
                PY, PYZ, PYX = PY + rg * szj * IA, PYZ + rg * szj * IZ, PYX + rg * szj * IX
                pY = pY + rg * szj
        # in a crest's layer above Z = 0 the pressure gradient has no decay
        PXY, PXZ = PXY + pX * (SY - SY0), PXZ + pX * (SZ - SZ0)
        if oblique:
            PY, PYZ, PYX = PY + pY * (a - a0), PYZ + pY * (SZ - SZ0), PYX + pY * (SX - SX0)
    else:
        for _, zj, dzj, szj in comps:
            pX = pX + rg * dzj
            pY = pY + rg * szj
            pL = pL + rg * zj
        PZ, PZY, PZX = -rg * a, -rg * SY, -rg * SX
        PXY, PXZ = pX * SY, pX * SZ
        if oblique:
            PY, PYZ, PYX = pY * a, pY * SZ, pY * SX
    w = ca.DM(sec.weights).T
    X_lid = ct * xb - st * h
    FZ = w @ (-PZ + pL * chord * cd)
    Mx = w @ (-PZY + pL * (cd * lidY + sd * lidZ))
    My = w @ (-PXZ + PZX - X_lid * pL * chord * cd)
    Mz = w @ PXY
    if oblique:
        Mx = Mx + w @ PYZ
        Mz = Mz - w @ (PYX + X_lid * pL * chord * sd)
    Qz = -(FZ - mass * g)
    Qphi = Mx * ct + Mz * st
    Qtheta = -My
    if lateral:
        FY = w @ (-PY - pL * chord * sd) if oblique else ca.DM.zeros(1, 1)
        return ca.vertcat(Qz, Qphi, Qtheta, FY)
    return ca.vertcat(Qz, Qphi, Qtheta)


def random_wave_poses(d, rng, n_poses: int):
    """``(pose, n_components, oblique, wave)`` of ``n_poses`` random poses of the hull model data ``d`` (heave
    ±3 m about the equilibrium, roll ±70°, pitch ±3°) each in a wave of 0, 1, 3 or 40 components in turn, along the
    hull or (3 and 40 components, every other time) across it; ``wave`` the keywords of ``wetted_forces``'s wave
    (amplitude, k, phase, kx, ky). The poses of the benchmarks that compare two force implementations."""
    for i in range(n_poses):
        pose = np.array([d.zG_eq + rng.uniform(-3, 3), np.radians(rng.uniform(-70, 70)),
                         d.theta_eq + np.radians(rng.uniform(-3, 3))])
        nc = (0, 1, 3, 40)[i % 4]
        oblique = nc > 1 and i % 8 >= 4
        kk = rng.uniform(0.01, 0.12, nc)
        chi = rng.uniform(0, 2 * np.pi, nc) if oblique else np.full(nc, np.pi)
        A = rng.uniform(0, 4.0 / max(1, np.sqrt(nc)), nc)
        ps = rng.uniform(0, 2 * np.pi, nc)
        ky = list(-kk * np.sin(chi)) if oblique else None
        yield pose, nc, oblique, dict(amplitude=list(A), k=list(kk), phase=list(ps), kx=list(-kk * np.cos(chi)),
                                      ky=ky)
