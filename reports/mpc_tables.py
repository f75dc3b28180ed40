"""Print the README's closed-loop tables from the committed results (reports/mpc/, reports/robust/).

Run:  .venv/bin/python reports/mpc_tables.py     (after bash reports/make_mpc_reports.sh and prctl mpc-robust)
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

R = Path(__file__).resolve().parent


def f(v, fmt="{:.2f}"):
    return "" if v is None else fmt.format(v)


def single():
    print("| actuator | mode | max roll [°] | uncontrolled [°] | final amplitude [°] | final U [m/s] "
          "| final max abs(mu) | crossed tongue | max tank angle [°] | fallbacks | solve median / p95 [ms] "
          "| estimator ω_e / A_w error [%] "
          "| extrapolated |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for a in ("tank", "utank", "speed", "heading", "speed+heading"):
        for m in ("prevention", "recovery"):
            p = R / "mpc" / f"1172_{a}_{m}" / "summary.json"
            if not p.exists():
                continue
            s = json.loads(p.read_text())
            st = s.get("solve_time_ms", {})
            e = s.get("estimator") or {}
            guided = a in ("speed", "heading", "speed+heading")
            cr = s.get("crossed_unstable_region")
            print(f"| {a} | {m} | {f(s['max_roll_deg'])} | {f(s['uncontrolled_max_roll_deg'])} | "
                  f"{f(s['final_roll_amplitude_deg'])} | {f(s['final_U_m_s'])} | "
                  f"{f(s['final_max_abs_multiplier'], '{:.3f}') if guided else ''} | "
                  f"{'' if cr is None else ('yes' if cr else 'no')} | {f(s.get('max_tank_angle_deg'), '{:.1f}')} | "
                  f"{s['failures']} | {f(st.get('median'), '{:.1f}')} / {f(st.get('p95'), '{:.1f}')} | "
                  f"{f(e.get('omega_e_error_pct_final'))} / {f(e.get('A_w_error_pct_final'))} | "
                  f"{'yes' if s['extrapolated'] else 'no'} |")


def compare():
    print("| mode | actuator | controller | mean / max of max roll [°] | mean / max final amplitude [°] | final < 5° | "
          "mean speed loss [m/s] | max tank angle [°] | ends max abs(mu) < 1 | crossed tongue | fallbacks | "
          "median solve [ms] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for m in ("prevention", "recovery"):
        p = R / "mpc" / f"compare_{m}" / "compare.json"
        if not p.exists():
            continue
        rows = json.loads(p.read_text())
        keys = []
        for r in rows:
            k = (r["actuator"], r["controller"])
            if k not in keys:
                keys.append(k)
        for a, c in keys:
            rs = [r for r in rows if r["actuator"] == a and r["controller"] == c]
            mx = np.array([r["max_roll_deg"] for r in rs])
            fa = np.array([r["final_roll_amplitude_deg"] for r in rs])
            tank = [r.get("max_tank_angle_deg") for r in rs if r.get("max_tank_angle_deg") is not None]
            med = [r["solve_median_ms"] for r in rs if r.get("solve_median_ms") is not None]
            guided = a in ("speed", "heading", "speed+heading")
            mu = sum(r["final_max_abs_multiplier"] < 1 for r in rs) if guided else None
            cr = sum(bool(r.get("crossed_unstable_region")) for r in rs) if guided else None
            name = "pump off (passive)" if (a == "utank" and c == "none") else c
            print(f"| {m} | {a} | {name} | {mx.mean():.2f} / {mx.max():.2f} | {fa.mean():.2f} / {fa.max():.2f} | "
                  f"{int((fa < 5).sum())}/{len(rs)} | {np.mean([r['speed_loss_m_s'] for r in rs]):.2f} | "
                  f"{f(max(tank) if tank else None, '{:.1f}')} | {'' if mu is None else f'{mu}/{len(rs)}'} | "
                  f"{'' if cr is None else f'{cr}/{len(rs)}'} | {sum(r['failures'] for r in rs)} | "
                  f"{f(float(np.median(med)) if med else None, '{:.1f}')} |")


if __name__ == "__main__":
    single()
    print()
    compare()
    print()
    print((R / "robust" / "robust.md").read_text())
