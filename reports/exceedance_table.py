"""The README's exceedance table from reports/exceedance/*/exceedance.csv (python reports/exceedance_table.py)."""

import csv
from pathlib import Path

root = Path(__file__).parent / "exceedance"
U = 5.4806


def rows(band):
    return {float(r["Hs_m"]): r for r in csv.DictReader((root / band / "exceedance.csv").open())
            if abs(float(r["U_m_s"]) - U) < 1e-6}


ex, tr = rows("extrapolate"), rows("truncate")
print("| Hs [m] | P(>5°) extrapolate | P(>10°) extrapolate [95 % CI] | P(>20°) | P(>30°) | P(>10°) truncate "
      "| P(>20°) truncate |")
print("|---|---|---|---|---|---|---|")
for hs in sorted(ex):
    if hs < 6:
        continue
    e, t = ex[hs], tr[hs]
    f = lambda r, k: f"{float(r[k]):.3f}"  # noqa: E731
    print(f"| {hs:g} | {f(e, 'p_exceed_5deg')} | {f(e, 'p_exceed_10deg')} [{f(e, 'p_low_10deg')}-"
          f"{f(e, 'p_high_10deg')}] | {f(e, 'p_exceed_20deg')} | {f(e, 'p_exceed_30deg')} | "
          f"{f(t, 'p_exceed_10deg')} | {f(t, 'p_exceed_20deg')} |")
