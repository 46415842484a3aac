#!/bin/bash
# leave-one-out.sh 'ANGLE:F1,F2;...': the realistic set (README, issue 10) on paper-rock, and the set less one
# factor at a time, at the given stress points (one run each, 2 processes; ../../2026-12-24-model-mass/tools/screen2.py).
# Run from the repository root with the package importable (PYTHONPATH=.:.pp where .pp/surena_controllers links controllers/).
G="sensors.gyro_noise=0.005 sensors.gyro_bias=0.002"; A="sensors.accel_noise=0.05"; E="sensors.encoder_resolution=3.835e-4"
F="sensors.force_noise=1.0 sensors.torque_noise=0.05"; D="sim.control_delay=0.002"; M="mismatch.mass_scale=1.05"; C="mismatch.com_offset=[0.01,0.0,0.0]"
SCREEN="$(dirname "$0")/../../2026-12-24-model-mass/tools/screen2.py"
python "$SCREEN" paper-rock "$1" \
  "all $G $A $E $F $D $M $C" "no-gyro $A $E $F $D $M $C" "no-accel $G $E $F $D $M $C" "no-enc $G $A $F $D $M $C" \
  "no-ft $G $A $E $D $M $C" "no-delay $G $A $E $F $M $C" "no-mass $G $A $E $F $D $C" "no-com $G $A $E $F $D $M"
