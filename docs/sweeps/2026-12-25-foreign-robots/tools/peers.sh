#!/bin/bash
# peers.sh SNAP OUT: the README's peer-table sweeps on the G1 (0.1 s at the CoM; 0.15 s at the torso's CoM)
SNAP=$1; OUT=$2; mkdir -p $OUT
cd $SNAP && source /work/main/.venv/bin/activate && export PYTHONPATH=$SNAP:$SNAP/.pp
surena-sim stress quiet-stance --robot unitree_g1 --angles 0,90,180,270 --push-duration 0.1 --tolerance 5 --workers 2 --backend process --no-progress --out $OUT/com > $OUT/com.log 2>&1
surena-sim stress quiet-stance --robot unitree_g1 --angles 0,90,180,270 --push-duration 0.15 --push-body torso --push-point 0.00203,0.00034,0.18457 --tolerance 5 --workers 2 --backend process --no-progress --out $OUT/torso > $OUT/torso.log 2>&1
echo done > $OUT/done
