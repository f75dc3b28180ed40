#!/usr/bin/env bash
# Regenerates reports/mpc/ (closed loops for experiment 1172 and the controller comparison tables).
set -euo pipefail
cd "$(dirname "$0")/.."
P=${PRCTL:-.venv/bin/prctl}
for a in tank utank speed heading speed+heading; do
  for m in prevention recovery; do
    $P mpc --exp 1172 --actuator "$a" --mode "$m" --t-final 800 --t-engage 400 --out "reports/mpc/1172_${a}_${m}"
  done
done
$P mpc-compare --actuators tank,utank,speed --mode prevention --t-final 600 --out reports/mpc/compare_prevention
$P mpc-compare --actuators tank,utank,speed --mode recovery --t-final 800 --t-engage 400 --out reports/mpc/compare_recovery
