#!/usr/bin/env bash
# Exceedance maps for the README and the report: JONSWAP (gamma 3.3) at Tp = 2 pi / 0.464 s (the experiments'
# peak wave frequency), Hs 2-12 m, the four tabulated speeds of the omega = 0.464 series (1172's is 5.4806 m/s),
# 400 realisations x 1 h each, 30 components, both band policies. About 3 min on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
TP=$(python -c "import math; print(2 * math.pi / 0.464)")
for band in extrapolate truncate; do
  prctl exceedance --Hs 2,3,4,5,6,7,8,9,10,11,12 --Tp "$TP" --U 4.6555,5.4806,6.5740,7.6675 \
    --hours 1 --realisations 400 --components 30 --band "$band" --convergence --restart --quiet \
    --out "reports/exceedance/$band"
done
