"""Figures (matplotlib, Agg backend). Degrees at this edge only."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["plot_time_series", "plot_figure24"]


def plot_time_series(res, path, *, other=None, title="") -> Path:
    """Heave [m], roll [deg], pitch [deg] against time, like the paper's Figures 2-23."""
    fig, ax = plt.subplots(3, 1, figsize=(8, 6.5), sharex=True)
    conv = [(0, 1.0, "heave z [m]"), (1, 180 / np.pi, "roll φ [deg]"), (2, 180 / np.pi, "pitch θ [deg]")]
    for a, (i, k, lab) in zip(ax, conv, strict=True):
        a.plot(res.time, k * res.states[:, i], "b-", lw=0.8, label=f"sim. {res.method}")
        if other is not None:
            a.plot(other.time, k * other.states[:, i], "r--", lw=0.6, label=f"sim. {other.method}")
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
    ax[0].legend(loc="upper right", fontsize=8)
    ax[-1].set_xlabel("time [s] (full scale)")
    c = res.condition
    fig.suptitle(f"{title}  U={c.U:.4f} m/s, ω={c.omega:.4f} rad/s, A_w={c.A_w:g} m  [{res.status}]")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)


def plot_figure24(result, path) -> Path:
    """Max roll against ω_e/ω_0 for A_w = 2.5 m, ω = 0.4640 rad/s (paper Figure 24), and all 22 cases."""
    rows = [r for r in result.rows if abs(r.A_w - 2.5) < 1e-9 and abs(r.omega - 0.464) < 1e-9]
    rows.sort(key=lambda r: r.tuning)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot([r.tuning for r in rows], [r.max_roll_deg for r in rows], "b-o", label="sim. (A_w=2.5 m, ω=0.464)")
    ax.plot([r.tuning_table for r in rows], [r.max_roll_exp_deg for r in rows], "r--s",
            label="exp. (Table 8 tuning)")
    others = [r for r in result.rows if r not in rows]
    ax.scatter([r.tuning for r in others], [r.max_roll_deg for r in others], c="c", marker="^",
               label="sim., other A_w / ω")
    ax.scatter([r.tuning_table for r in others], [r.max_roll_exp_deg for r in others], c="m", marker="x",
               label="exp., other A_w / ω")
    ax.set_xlabel("ω_e / ω_0")
    ax.set_ylabel("max |φ| [deg]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return Path(path)
