#!/usr/bin/env bash
# Regenerates reports/mpc/ (closed loops for experiment 1172 and the controller comparison tables), all with
# output feedback (IMU-grade sensors + EKF) on the paper's ship as plant; the robustness study against
# mismatched plants is reports/robust/ (prctl mpc-robust).
set -euo pipefail
cd "$(dirname "$0")/.."
P=${PRCTL:-.venv/bin/prctl}
for a in tank utank speed heading speed+heading; do
  $P mpc --exp 1172 --actuator "$a" --mode prevention --t-final 800 --quiet --out "reports/mpc/1172_${a}_prevention"
  $P mpc --exp 1172 --actuator "$a" --mode recovery --t-final 800 --t-engage 400 --quiet \
    --out "reports/mpc/1172_${a}_recovery"
done
$P mpc-compare --actuators tank,utank,speed --mode prevention --t-final 600 --quiet --out reports/mpc/compare_prevention
$P mpc-compare --actuators tank,utank,speed --mode recovery --t-final 800 --t-engage 400 --quiet \
  --out reports/mpc/compare_recovery
