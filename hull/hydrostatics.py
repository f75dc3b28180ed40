"""Pressure forces on a closed hull mesh at any position in calm water or a long-crested head wave.

The exact integral of Section 3 (eq. (23) in calm water, the Froude-Krylov pressure of eqs. (24)-(25) in a
wave): every triangle of the hull is clipped at the free surface (the level set f = Z − ζ(X) interpolated
linearly along its edges), and the pressure is integrated over the wetted part with the three-point edge-midpoint
rule, which is exact for a pressure linear in the position (calm water, the wave's hydrostatic pressure) and
accurate to O((k h)²) for the decaying pressure of a wave (h the panel size, k the wave number).

Frames and signs (those of the paper's model, eq. (2)):

* hull frame: x forward, y to port, z up from the keel [m] (:mod:`prctl.hull.geometry`);
* earth frame: X forward, Y to port, Z up from the calm water level; the centre of gravity G at X = Y = 0;
* the pose: the height Z_G of G [m], roll φ (starboard down positive) and pitch θ (bow up positive) [rad]; the
  body rotation is R = R_y(−θ) R_x(φ) (roll first, then pitch, as the ZYX Euler angles of the paper's model);
* generalized forces Q on the ship [N, N m, N m]: Q_z for the heave z (downwards positive, so z = −ΔZ_G), Q_φ
  the moment about G along the body x axis, Q_θ the moment about G along the earth's starboard axis (the axes
  conjugate to φ̇ and θ̇), weight included. The model's restoring vector is c_res = −Q (relative to equilibrium).

A wave is ζ(X) = A cos(k X + ψ) (eq. (8) with ψ = ω_e t), deep water (k = ω²/g). Its pressure under the surface
is ρ g (ζ(X) e^{k min(Z, 0)} − Z) (the Froude-Krylov pressure with the Smith effect, continued at the mean-level
value above Z = 0 so that it vanishes at a crest's surface), or ρ g (ζ(X) − Z) with ``smith=False`` (the
hydrostatic pressure under the wave profile: the 'GM in waves' convention of the IMO second-generation criteria).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from prctl.errors import DataError

from .geometry import Mesh

__all__ = ["Wave", "Pose", "Hydrostatics", "Equilibrium", "clip_below"]


@dataclass(kw_only=True, frozen=True)
class Wave:
    """A long-crested wave in the earth frame (X forward from G, Y to port): ζ = A cos(k X + ψ) in head seas
    (``heading`` None), or ζ = A cos(−k cos χ X − k sin χ Y + ψ) for waves travelling in the direction χ from the
    bow (``heading`` χ [rad]: π head seas, 0 following seas, π/2 travelling to port)."""

    amplitude: float
    k: float
    phase: float = 0.0
    smith: bool = True
    heading: float | None = None

    def elevation(self, X, Y=0.0):
        if self.heading is None:
            return self.amplitude * np.cos(self.k * X + self.phase)
        return self.amplitude * np.cos(-self.k * np.cos(self.heading) * X - self.k * np.sin(self.heading) * Y
                                       + self.phase)


@dataclass(frozen=True)
class Pose:
    """Height of G above the calm water level [m], roll φ and pitch θ [rad]."""

    zG: float
    phi: float = 0.0
    theta: float = 0.0


def _rotation(phi: float, theta: float) -> np.ndarray:
    c, s = np.cos(phi), np.sin(phi)
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    c, s = np.cos(-theta), np.sin(-theta)
    Ry = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return Ry @ Rx


def clip_below(tri: np.ndarray, f: np.ndarray) -> np.ndarray:
    """The parts of triangles ``tri`` (m, 3, 3) where the level function ``f`` (m, 3) is negative, as triangles
    (k, 3, 3) of the same orientation; f interpolated linearly along the edges."""
    sub = f < 0.0
    n = sub.sum(axis=1)
    out = [tri[n == 3]]
    for count, odd_is_wet in ((1, True), (2, False)):
        sel = np.flatnonzero(n == count)
        if sel.size == 0:
            continue
        t, ff, s = tri[sel], f[sel], sub[sel]
        i0 = np.argmax(s, axis=1) if odd_is_wet else np.argmin(s, axis=1)
        idx = (i0[:, None] + np.arange(3)[None, :]) % 3  # cyclic: orientation kept
        t = np.take_along_axis(t, idx[:, :, None], axis=1)
        ff = np.take_along_axis(ff, idx, axis=1)
        a, b, c = t[:, 0], t[:, 1], t[:, 2]
        fa, fb, fc = ff[:, 0:1], ff[:, 1:2], ff[:, 2:3]
        pab = a + (b - a) * (fa / (fa - fb))
        pac = a + (c - a) * (fa / (fa - fc))
        if odd_is_wet:
            out.append(np.stack([a, pab, pac], axis=1))
        else:
            out.append(np.stack([pab, b, c], axis=1))
            out.append(np.stack([pab, c, pac], axis=1))
    return np.concatenate(out, axis=0)


@dataclass(kw_only=True, frozen=True)
class Equilibrium:
    """Calm-water equilibrium of the loading condition: G's height [m], trim [rad], draughts [m]."""

    zG: float
    theta: float
    draught_mid_m: float
    draught_ap_m: float
    draught_fp_m: float
    volume_m3: float
    residual: tuple[float, float]


class Hydrostatics:
    """Pressure forces on a hull mesh with a given loading condition.

    Parameters
    ----------
    mesh : Mesh
        Closed hull surface in the hull frame [m].
    mass : float
        Ship mass [kg] (its weight balances the buoyancy at equilibrium).
    xG, KG : float
        Centre of gravity in the hull frame: x [m] and height above the keel [m] (on the centreline).
    rho, g : float
        Water density [kg/m³] and gravity [m/s²].
    """

    def __init__(self, mesh: Mesh, *, mass: float, xG: float, KG: float, rho: float = 1025.0, g: float = 9.81):
        self.mesh = mesh
        self.mass, self.xG, self.KG, self.rho, self.g = float(mass), float(xG), float(KG), float(rho), float(g)
        self._r = mesh.vertices - np.array([self.xG, 0.0, self.KG])  # body coordinates about G
        lo, hi = mesh.bounds()
        self.x_aft, self.x_fwd, self.depth = float(lo[0]), float(hi[0]), float(hi[2] - lo[2])
        self.z_keel = float(lo[2])

    # ------------------------------------------------------------------ geometry at a pose
    def earth_triangles(self, pose: Pose) -> np.ndarray:
        R = _rotation(pose.phi, pose.theta)
        V = self._r @ R.T + np.array([0.0, 0.0, pose.zG])
        return V[self.mesh.faces]

    def wetted(self, pose: Pose, wave: Wave | None = None) -> np.ndarray:
        """Wetted triangles (k, 3, 3) in the earth frame: below Z = 0, or below the wave surface."""
        T = self.earth_triangles(pose)
        f = T[:, :, 2] - (wave.elevation(T[:, :, 0], T[:, :, 1]) if wave is not None else 0.0)
        return clip_below(T, f)

    # ------------------------------------------------------------------ forces
    @staticmethod
    def _quadrature(W: np.ndarray):
        """Edge midpoints (k, 3, 3) and outward area vectors (k, 3) of triangles."""
        mid = 0.5 * (W + np.roll(W, -1, axis=1))
        S = 0.5 * np.cross(W[:, 1] - W[:, 0], W[:, 2] - W[:, 0])
        return mid, S

    @staticmethod
    def _generalized(F: np.ndarray, Mo: np.ndarray, theta: float) -> np.ndarray:
        """[Q_z (heave down), Q_φ (body x), Q_θ (bow up)] from an earth force and moment about G (last axis 3)."""
        ax = np.array([np.cos(theta), 0.0, np.sin(theta)])  # R_y(−θ) e_x
        return np.stack([-F[..., 2], Mo @ ax, -Mo[..., 1]], axis=-1)

    def pressure(self, X, Z, wave: Wave | None, Y=0.0):
        rg = self.rho * self.g
        if wave is None:
            return -rg * Z
        zeta = wave.elevation(X, Y)
        decay = np.exp(wave.k * np.minimum(Z, 0.0)) if wave.smith else 1.0
        return rg * (zeta * decay - Z)

    def generalized_forces(self, pose: Pose, wave: Wave | None = None) -> np.ndarray:
        """Q = [Q_z, Q_φ, Q_θ] [N, N m, N m] at ``pose``: buoyancy (and the wave's pressure) plus weight."""
        W = self.wetted(pose, wave)
        mid, S = self._quadrature(W)
        p = self.pressure(mid[..., 0], mid[..., 2], wave, mid[..., 1])  # (k, 3)
        F = -(p.mean(axis=1)[:, None] * S).sum(axis=0)
        arm = mid - np.array([0.0, 0.0, pose.zG])  # moments about G
        Mo = -(np.cross(arm, S[:, None, :]) * p[:, :, None]).sum(axis=(0, 1)) / 3.0
        F[2] -= self.mass * self.g
        return self._generalized(F, Mo, pose.theta)

    def linear_fk(self, pose: Pose, k: np.ndarray, *, smith: bool = True) -> np.ndarray:
        """Generalized Froude-Krylov force per unit wave amplitude (complex, (n_k, 3)) on the hull wetted in calm
        water at ``pose``: Q with the pressure ρ g e^{kZ} e^{i k X} (eq. (25); ζ = Re[A e^{i(kX + ψ)}]), i.e. the
        derivative of :meth:`generalized_forces` with respect to A at A = 0 (the pressure vanishes at the calm
        waterline, so the moving boundary does not contribute)."""
        W = self.wetted(pose)
        mid, S = self._quadrature(W)
        k = np.atleast_1d(np.asarray(k, dtype=float))
        w = (mid[..., 2] + 1j * mid[..., 0]) if smith else 1j * mid[..., 0]
        p = self.rho * self.g * np.exp(k[:, None, None] * w[None])  # e^{kZ} e^{ikX}, (n_k, m, 3)
        rxs = np.cross(mid - np.array([0.0, 0.0, pose.zG]), S[:, None, :]).reshape(-1, 3)  # about G
        ps, pf = p.sum(axis=2), p.reshape(len(k), -1)

        def cmul(a, b):  # complex (n, m) @ real (m, 3) as two real products
            return a.real @ b + 1j * (a.imag @ b)

        F = -cmul(ps, S) / 3.0
        Mo = -cmul(pf, rxs) / 3.0
        return self._generalized(F, Mo, pose.theta)

    # ------------------------------------------------------------------ calm-water quantities
    def volume_and_centre(self, pose: Pose) -> tuple[float, np.ndarray]:
        """Immersed volume [m³] and centre of buoyancy in the *body* frame about G [m] (calm water), by the
        divergence theorem over the wetted surface (the waterplane lid lies at Z = 0 and adds nothing)."""
        W = self.wetted(pose)
        mid, S = self._quadrature(W)
        nz = S[:, 2]
        Zm = mid[..., 2]
        vol = float((Zm.mean(axis=1) * nz).sum())
        if vol <= 0:
            return 0.0, np.zeros(3)
        cx = float(((mid[..., 0] * Zm).mean(axis=1) * nz).sum()) / vol
        cy = float(((mid[..., 1] * Zm).mean(axis=1) * nz).sum()) / vol
        # ∫ Z dV = ∮ ½ Z² n_Z dS: ½Z² is quadratic, the midpoint rule is exact
        cz = float((0.5 * (Zm**2).mean(axis=1) * nz).sum()) / vol
        R = _rotation(pose.phi, pose.theta)
        c_body = R.T @ (np.array([cx, cy, cz]) - np.array([0.0, 0.0, pose.zG]))
        return vol, c_body

    def waterplane(self, pose: Pose, eps: float = 1e-4) -> dict:
        """Waterplane area [m²], centre of flotation x_f (hull frame) [m], transverse and longitudinal second
        moments about the centroid [m⁴], from the volume's derivatives at ``pose`` (upright)."""
        v = [self.volume_and_centre(Pose(pose.zG - d, pose.phi, pose.theta)) for d in (-eps, eps)]
        A = (v[1][0] - v[0][0]) / (2 * eps)
        # first moment of the waterplane about G's x: d(V x_B)/dz
        mx = (v[1][0] * v[1][1][0] - v[0][0] * v[0][1][0]) / (2 * eps)
        return {"A_wp": A, "x_f": mx / A + self.xG}

    def equilibrium(self, draught_guess: float) -> Equilibrium:
        """Free-floating calm-water equilibrium (heave and trim; upright), or :class:`DataError` if the hull
        cannot carry the mass."""
        W = self.mass / self.rho
        z_top = self.z_keel + self.depth
        vmax, _ = self.volume_and_centre(Pose(self.KG - z_top))  # deck edge at the water level
        if vmax < W:
            raise DataError(f"the hull cannot float at the given displacement: {W:.1f} m3 of water is needed, "
                            f"the hull displaces {vmax:.1f} m3 with the deck edge at the water level")
        try:  # the upright balance in heave and trim, from the given draught
            zG, th = self.balance(0.0, (self.KG - self.z_keel - draught_guess, 0.0))
        except DataError:
            raise DataError("no calm-water equilibrium found for the loading condition (trim or sinkage diverge)") \
                from None
        Q = self.generalized_forces(Pose(zG, 0.0, th))
        vol, _ = self.volume_and_centre(Pose(zG, 0.0, th))
        d = self.draughts(Pose(zG, 0.0, th))
        return Equilibrium(zG=zG, theta=th, draught_mid_m=d[0], draught_ap_m=d[1], draught_fp_m=d[2], volume_m3=vol,
                           residual=(float(Q[0]), float(Q[2])))

    def draughts(self, pose: Pose) -> tuple[float, float, float]:
        """Draught at the middle, aft end and forward end of the hull [m] (keel at the hull's lowest z)."""
        out = []
        for x in (0.5 * (self.x_aft + self.x_fwd), self.x_aft, self.x_fwd):
            # earth height of the keel line point (x, 0, z_keel) at the pose
            r = np.array([x - self.xG, 0.0, self.z_keel - self.KG])
            Z = (_rotation(pose.phi, pose.theta) @ r)[2] + pose.zG
            out.append(-float(Z))
        return tuple(out)

    def gm(self, pose: Pose, wave: Wave | None = None, dphi: float = np.radians(0.25)) -> float:
        """Transverse metacentric height at ``pose`` [m]: −∂Q_φ/∂φ / (m g) by a central difference (the roll
        stiffness about G of the exact integral; in calm water = KB + BM − KG)."""
        qp = self.generalized_forces(Pose(pose.zG, pose.phi + dphi, pose.theta), wave)[1]
        qm = self.generalized_forces(Pose(pose.zG, pose.phi - dphi, pose.theta), wave)[1]
        return float(-(qp - qm) / (2 * dphi) / (self.mass * self.g))

    def balance(self, phi: float, start: tuple[float, float], wave: Wave | None = None,
                free_trim: bool = True) -> tuple[float, float]:
        """(Z_G, θ) with zero heave force (and pitch moment if ``free_trim``) at heel φ, by Newton from ``start``."""
        zG, th = start
        W = self.mass * self.g
        for _ in range(60):
            Q = self.generalized_forces(Pose(zG, phi, th), wave)
            if abs(Q[0]) < 1e-9 * W and (not free_trim or abs(Q[2]) < 1e-9 * W * self.depth):
                return zG, th
            dz, dt = 1e-3, 1e-5
            Qz = self.generalized_forces(Pose(zG + dz, phi, th), wave)
            if free_trim:
                Qt = self.generalized_forces(Pose(zG, phi, th + dt), wave)
                J = np.array([[(Qz[0] - Q[0]) / dz, (Qt[0] - Q[0]) / dt],
                              [(Qz[2] - Q[2]) / dz, (Qt[2] - Q[2]) / dt]])
                step = np.linalg.lstsq(J, -Q[[0, 2]], rcond=None)[0]
                zG, th = zG + float(np.clip(step[0], -1.0, 1.0)), th + float(np.clip(step[1], -0.02, 0.02))
            else:
                zG += float(np.clip(-Q[0] / ((Qz[0] - Q[0]) / dz), -1.0, 1.0))
        raise DataError(f"no balanced position at heel {np.degrees(phi):.1f} deg (sinkage/trim iteration diverged)")

    def gz_curve(self, eq: Equilibrium, heel_deg: np.ndarray) -> np.ndarray:
        """GZ [m] at the heels given [deg], at constant displacement with free sinkage and trim."""
        from prctl._runtime.cache import Ticker

        out = []
        start = (eq.zG, eq.theta)
        heels = np.asarray(heel_deg, dtype=float)
        tick = Ticker("GZ", len(heels), "heel angles")  # silent unless it takes longer than a heartbeat
        for i, h in enumerate(heels):
            phi = np.radians(h)
            start = self.balance(phi, start)
            Q = self.generalized_forces(Pose(start[0], phi, start[1]))
            out.append(-Q[1] / (self.mass * self.g))
            tick(i + 1)
        return np.array(out)
