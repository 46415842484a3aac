#!/bin/bash
# rows.sh SNAP OUT: every row of the README's robots table (G1 and H1)
SNAP=$1; OUT=$2; mkdir -p $OUT
cd $SNAP; source /work/main/.venv/bin/activate; export PYTHONPATH=$SNAP:$SNAP/.pp
r() { local tag=$1; shift; surena-sim run "$@" --no-video --out $OUT/$tag > $OUT/$tag.log 2>&1; }
r g1-qs-floor quiet-stance --robot unitree_g1 --set duration=10 &
r h1-qs-floor quiet-stance --robot unitree_h1 --set duration=10
wait
r g1-qs-lumber quiet-stance --robot unitree_g1 --set 'terrain.kind="lumber"' --set 'stance.support="right"' --set duration=10 &
r g1-qs-rock quiet-stance --robot unitree_g1 --set 'terrain.kind="rock"' --set 'stance.support="right"' --set duration=10
wait
r g1-paper-double-support paper-double-support --robot unitree_g1 --set robot.scale_push=true &
r h1-paper-double-support paper-double-support --robot unitree_h1 --set robot.scale_push=true
wait
r g1-paper-lumber paper-lumber --robot unitree_g1 --set robot.scale_push=true &
r g1-paper-rock paper-rock --robot unitree_g1 --set robot.scale_push=true
wait
for t in g1-qs-floor g1-qs-lumber g1-qs-rock g1-paper-double-support g1-paper-lumber g1-paper-rock h1-qs-floor h1-paper-double-support; do python3 -c "
import json,csv
s=json.load(open('$OUT/$t/summary.json'))
rows=list(csv.DictReader(open('$OUT/$t/trace.csv')))
print('$t', s['recovered'], s.get('failure'), 'maxcp', round(s['max_cp_error_m'],3), 'finalcp', round(s['final_cp_error_m'],4), 'maxtilt', round(s['max_torso_tilt_rad'],3), 'endtilt', round(float(rows[-1]['torso_tilt_rad']),3), 'foottilt', round(s.get('foot_tilt_rad') or 0,3), 'slip', round(s.get('foot_slip_m') or 0,5))
"; done > $OUT/rows.txt
echo done >> $OUT/rows.txt
