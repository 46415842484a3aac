#!/bin/bash
SNAP=$1; SCEN=$2; OUT=$3; shift 3
cd $SNAP && source /work/main/.venv/bin/activate && PYTHONPATH=$SNAP:$SNAP/.pp surena-sim stress $SCEN --directions 16 --workers 1 --backend process --no-progress --out $OUT "$@" > $OUT.log 2>&1
echo done >> $OUT.log
