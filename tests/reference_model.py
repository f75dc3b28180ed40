"""An independent NumPy implementation of the Holden et al. (2007) model, for tests and benchmarks.

Written from the paper's equations (2)-(6), (20)-(21), (31)-(35) without using prctl.model.third_order or
prctl.model.coefficients: coefficients are looked up directly in the table rows of one experiment, the mass matrix
is solved with numpy.linalg.solve, and the restoring terms are written as polynomials in matrix form.
"""

from __future__ import annotations

import numpy as np

from prctl.model.tables import ShipData


def table_coefficients(data: ShipData, exp: int) -> dict[str, float]:
    """Coefficients of experiment ``exp`` straight from the table rows (no interpolation)."""
    e = data.experiment(exp)
    out: dict[str, float] = {}
    for tab, key in ((data.added_mass, e.omega_e_table), (data.damping, e.omega_e_table),
                     (data.excitation, e.omega_e_table), (data.heave_wave, e.omega),
                     (data.roll_wave, e.omega), (data.pitch_wave, e.omega)):
        i = int(np.flatnonzero(np.isclose(tab.grid, key, rtol=0, atol=1e-9))[0])
        out.update(dict(zip(tab.columns, tab.values[i], strict=True)))
    out.update(data.restoring)
    out.update(data.rigid)
    return out


class ReferenceShip:
    """ẋ = f(t, x) for x = [z, φ, θ, ż, φ̇, θ̇], time-explicit wave cos(ω_e t)."""

    def __init__(self, data: ShipData, exp: int, omega_e: float, A_w: float | None = None):
        self._setup(table_coefficients(data, exp), omega_e, data.experiment(exp).A_w if A_w is None else A_w)

    @classmethod
    def from_coefficients(cls, k: dict, omega_e: float, A_w: float) -> ReferenceShip:
        """From a full coefficient dict (rigid, restoring, and F3, alpha3, F5, alpha5 or their Re/Im parts)."""
        self = cls.__new__(cls)
        k = dict(k)
        if "F3" not in k:
            for i in ("3", "5"):
                F = complex(k[f"F{i}_re"], k[f"F{i}_im"])
                k[f"F{i}"], k[f"alpha{i}"] = abs(F), np.angle(F)
        self._setup(k, omega_e, A_w)
        return self

    def _setup(self, k, omega_e, A_w):
        self.k = k
        self.we = omega_e
        self.Aw = A_w
        self.M = np.array([[k["m"] + k["A33"], 0.0, k["A35"]],
                           [0.0, k["I_x"] + k["A44"], 0.0],
                           [k["A53"], 0.0, k["I_y"] + k["A55"]]])
        self.Minv = np.linalg.inv(self.M)
        self.B = np.array([[k["B33"], 0.0, k["B35"]], [0.0, k["B44"], 0.0], [k["B53"], 0.0, k["B55"]]])
        # linear stiffness (31)
        self.C1 = np.array([[k["Z_z"], 0.0, k["Z_th"]], [0.0, k["K_ph"], 0.0], [k["M_z"], 0.0, k["M_th"]]])

    def restoring(self, s, t):
        k, A = self.k, self.Aw
        z, ph, th = s
        c, sn = np.cos(self.we * t), np.sin(self.we * t)
        lin = self.C1 @ s
        # hull-wave 2nd order (33): matrices multiplying s
        W = A * np.array([[k["Z_wz_c"] * c + k["Z_wz_s"] * sn, 0.0, k["Z_wth_c"] * c + k["Z_wth_s"] * sn],
                          [0.0, k["K_wph_c"] * c + k["K_wph_s"] * sn, 0.0],
                          [k["M_wz_c"] * c + k["M_wz_s"] * sn, 0.0, k["M_wth_c"] * c + k["M_wth_s"] * sn]])
        quad = np.array([
            0.5 * k["Z_zz"] * z * z + k["Z_zth"] * z * th + 0.5 * k["Z_phph"] * ph * ph + 0.5 * k["Z_thth"] * th * th,
            k["K_zph"] * z * ph + k["K_phth"] * ph * th,
            0.5 * k["M_zz"] * z * z + k["M_zth"] * z * th + 0.5 * k["M_phph"] * ph * ph + 0.5 * k["M_thth"] * th * th,
        ])
        cubic = np.array([
            k["Z_ththth"] * th**3 / 6 + 0.5 * k["Z_phphz"] * ph * ph * z + 0.5 * k["Z_phphth"] * ph * ph * th,
            k["K_phphph"] * ph**3 / 6 + 0.5 * k["K_zzph"] * z * z * ph + 0.5 * k["K_ththph"] * th * th * ph,
            k["M_ththth"] * th**3 / 6 + 0.5 * k["M_phphz"] * ph * ph * z + 0.5 * k["M_phphth"] * ph * ph * th,
        ])
        wave3 = A * ph * ph * np.array([k["Z_wphph_c"] * c + k["Z_wphph_s"] * sn, 0.0,
                                         k["M_wphph_c"] * c + k["M_wphph_s"] * sn])
        return lin + W @ s + quad + cubic + wave3

    def excitation(self, t):
        k, A = self.k, self.Aw
        return A * np.array([k["F3"] * np.cos(self.we * t + k["alpha3"]), 0.0,
                             k["F5"] * np.cos(self.we * t + k["alpha5"])])

    def __call__(self, t, x, K_u=0.0):
        s, sd = x[:3], x[3:6]
        damp = self.B @ sd + np.array([0.0, self.k["B44q"] * abs(sd[1]) * sd[1], 0.0])
        rhs = self.excitation(t) - damp - self.restoring(s, t) + np.array([0.0, K_u, 0.0])
        return np.concatenate([sd, self.Minv @ rhs])
