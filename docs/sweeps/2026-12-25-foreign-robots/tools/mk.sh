#!/bin/bash
# mk.sh ANGLE FORCE -> prints toml path (floor, both feet, 0.05 s at 1 s, 5 s settle)
A=$1; F=$2; P=/work/s32/h1/p${A}_${F}.toml
python3 - "$A" "$F" "$P" <<'PY'
import math,sys
a=float(sys.argv[1]);f=float(sys.argv[2])
fx=f*math.cos(math.radians(a));fy=f*math.sin(math.radians(a))
open(sys.argv[3],'w').write(f'''name = "h1-{a:g}-{f:g}"
description = "floor push"
duration = 6.05
[terrain]
kind = "floor"
[stance]
support = "both"
[[push]]
start = 1.0
duration = 0.05
force = [{fx:.4f}, {fy:.4f}, 0.0]
[controller]
name = "cp_mpc"
[sim]
plant = "mujoco"
''')
PY
echo $P
