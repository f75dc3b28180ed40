"""Writes offsets.csv of the container hull fitted to the paper's Table 1 and Table 12 (prctl.hull.fit).

Run from the repository: ``.venv/bin/python data/ships/container-2007-hull/make_offsets.py``. The numbers are the
paper's (Holden et al. 2007): L_pp 281 m, B 32.26 m, T 11.75 m, displacement 76,468 m3 (Table 1); A_wp = Z_z/(rho g)
with Z_z = 7.9882E7 N/m, x_f - x_G = -Z_theta/Z_z with Z_theta = 7.6622E8 N/rad, |dA_wp/dz| = |Z_zz|/(rho g) with
Z_zz = -3.0014E6 N/m^2 (Table 12), rho = 1025 kg/m3, g = 9.81 m/s2; the depth D = 24 m is an assumption (not in
the paper), and so is the LCB at 1 % L aft of midships (-2.81 m; the paper gives none).
"""

from pathlib import Path

from prctl.hull.fit import fit_container_hull

RG = 1025.0 * 9.81
off, rep = fit_container_hull(L=281.0, B=32.26, T=11.75, D=24.0, volume=76468.0, A_wp=7.9882e7 / RG,
                              xf_minus_lcb=-7.6622e8 / 7.9882e7, dA_dz=3.0014e6 / RG, lcb=-2.81,
                              name="container-2007-hull")
lines = ["# offsets of the container hull fitted to Holden et al. (2007) Table 1 and Table 12 (make_offsets.py)",
         "# fit: " + ", ".join(f"{k} = {v:.6g}" for k, v in rep.items()),
         "# x_m forward from midships, z_m above the keel, y_m half-breadth [m]", "x_m,z_m,y_m"]
for s in off.sections:
    lines += [f"{s.x:.4f},{z:.4f},{y:.4f}" for y, z in zip(s.y, s.z, strict=True)]
(Path(__file__).parent / "offsets.csv").write_text("\n".join(lines) + "\n")
print(rep)
