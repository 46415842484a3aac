#!/bin/bash
# g1rows.sh SNAP OUT: the README robots-table rows of the G1 on one foot
SNAP=$1; OUT=$2; mkdir -p $OUT
cd $SNAP; source /work/main/.venv/bin/activate; export PYTHONPATH=$SNAP:$SNAP/.pp
surena-sim run quiet-stance --robot unitree_g1 --set 'terrain.kind="lumber"' --set 'stance.support="right"' --set duration=10 --no-video --out $OUT/qs-lumber > $OUT/qs-lumber.log 2>&1
surena-sim run quiet-stance --robot unitree_g1 --set 'terrain.kind="rock"' --set 'stance.support="right"' --set duration=10 --no-video --out $OUT/qs-rock > $OUT/qs-rock.log 2>&1
surena-sim run paper-lumber --robot unitree_g1 --set robot.scale_push=true --no-video --out $OUT/paper-lumber > $OUT/paper-lumber.log 2>&1
surena-sim run paper-rock --robot unitree_g1 --set robot.scale_push=true --no-video --out $OUT/paper-rock > $OUT/paper-rock.log 2>&1
for r in qs-lumber qs-rock paper-lumber paper-rock; do python3 -c "
import json,csv,sys
s=json.load(open('$OUT/$r/summary.json'))
rows=list(csv.DictReader(open('$OUT/$r/trace.csv')))
print('$r', s['recovered'], s.get('failure'), 'maxcp', round(s['max_cp_error_m'],3), 'maxtilt', round(s['max_torso_tilt_rad'],3), 'endtilt', round(float(rows[-1]['torso_tilt_rad']),3), 'foottilt', round(s.get('foot_tilt_rad') or 0,3), 'slip', round(s.get('foot_slip_m') or 0,4))
"; done > $OUT/rows.txt
echo done >> $OUT/rows.txt
