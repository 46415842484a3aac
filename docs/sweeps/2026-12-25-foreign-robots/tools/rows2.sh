#!/bin/bash
SNAP=$1; OUT=$2; mkdir -p $OUT
cd $SNAP; source /work/main/.venv/bin/activate; export PYTHONPATH=$SNAP:$SNAP/.pp
r() { local tag=$1; shift; surena-sim run "$@" --no-video --out $OUT/$tag > $OUT/$tag.log 2>&1; }
r h1-qs-floor quiet-stance --robot unitree_h1 --set duration=10 &
r h1-paper-double-support paper-double-support --robot unitree_h1 --set robot.scale_push=true
wait
for t in h1-qs-floor h1-paper-double-support; do python3 -c "
import json,csv
s=json.load(open('$OUT/$t/summary.json'))
rows=list(csv.DictReader(open('$OUT/$t/trace.csv')))
print('$t', s['recovered'], s.get('failure'), 'maxcp', round(s['max_cp_error_m'],3), 'finalcp', round(s['final_cp_error_m'],4), 'maxtilt', round(s['max_torso_tilt_rad'],3), 'endtilt', round(float(rows[-1]['torso_tilt_rad']),3), 'foottilt', round(s.get('foot_tilt_rad') or 0,3), 'slip', round(s.get('foot_slip_m') or 0,5))
"; done
