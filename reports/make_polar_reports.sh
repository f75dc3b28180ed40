#!/usr/bin/env bash
# Regenerates reports/polar_s175/: the S175's polar chart of P(roll > 20 deg) in a JONSWAP sea whose peak wave is
# about the ship's length (Tp 10.6 s: lambda_p = 175 m), on the hull model (waves from every heading), and the
# nearest safe speed and heading from 6 m/s in head seas.
set -euo pipefail
cd "$(dirname "$0")/.."
P=${PRCTL:-.venv/bin/prctl}
$P polar --ship s175 --Hs 7 --Tp 10.6 --speeds 0,3,6,9,12 --headings 0,30,60,90,120,150,180 --hours 0.25 \
  --realisations 8 --threshold-deg 20 --seed 1 --at 6,180 --out reports/polar_s175
# the map of the supervisor's polar option in the S175's head-sea parametric-roll sea (Tp 10 s, the large-roll
# study's; 20 realisations x 0.5 h, seeds 1-20: its 1.5 m/s head-sea cell is that study's hull-model row), and the
# supervised study on the hull plant that orders the map's nearest safe speed (8 min on one core)
$P polar --ship s175 --Hs 7 --Tp 10 --speeds 1.5,4,6 --headings 150,180 --hours 0.5 --realisations 20 \
  --threshold-deg 20 --seed 1 --at 1.5,180 --out reports/polar_s175_tp10
$P supervise --ship s175 --model hull --Hs 7 --Tp 10 --U 1.5 --actuator speed --controller polar \
  --polar-map reports/polar_s175_tp10 --realisations 20 --hours 0.5 --scheduler serial \
  --out reports/supervise/s175_polar_speed_Hs7
