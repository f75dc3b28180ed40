#!/usr/bin/env bash
# Reports of issues 10 and 11 (about 2 min on 2 cores): bifurcation diagrams, basins, the tank-equipped chart,
# the edge-experiment growth table and the early-warning evaluation.
set -euo pipefail
cd "$(dirname "$0")/.."
# the experiments' omega series (U = 5.4806 m/s) inside the tables, A_w = 1.5, 2.5, 3.5 m
prctl bifurcation --sweep omega --A-w 1.5,2.5,3.5 --quiet --out reports/bifurcation/omega
# tuning by speed at omega = 0.464 rad/s, U = 2.5-12 m/s (outside 4.66-7.67 m/s the coefficients are clamped)
prctl bifurcation --sweep U --lam-min 2.5 --lam-max 12 --A-w 1.5,2.5,3.5 --extrapolate --quiet \
  --out reports/bifurcation/speed_wide
# basins: inside the bistable band at A_w = 1.5 m (U = 7.5 m/s, inside the tables) and at experiment 1172
prctl basin --omega 0.464 --U 7.5 --A-w 1.5 --out reports/basin/bistable
prctl basin --exp 1172 --out reports/basin/1172
# the ship with the passive U-tank: omega_e/omega_0 1.5-2.6 at U = 5.4806 m/s (outside the omega band: clamped)
prctl chart --tank passive --sweep omega --tuning-min 1.5 --tuning-max 2.6 --A-max 4.5 --n-tuning 56 \
  --n-amp 19 --extrapolate --quiet --out reports/chart_tank
# Floquet verdicts and the growth-time table of the 22 experiments
prctl stability --out reports/stability
# early-warning monitor: evaluation on noisy simulated records, and the monitor on one record
prctl detect-eval --quiet --out reports/detect
prctl simulate --exp 1172 --h 0.5 --out reports/detect/input_1172 > /dev/null
prctl detect reports/detect/input_1172/simulation.csv --out reports/detect/record_1172
