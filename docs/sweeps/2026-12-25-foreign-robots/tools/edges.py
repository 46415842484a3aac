"""edges.py JOURNAL_DIR [BOUNDS_FROM_STRESS_JSON]: per direction, the largest recovered and smallest lost force so far."""
import json, sys
from collections import defaultdict
rows = [json.loads(l) for l in open(sys.argv[1] + "/journal.jsonl")][1:]
bounds = {}
if len(sys.argv) > 2:
    for d in json.load(open(sys.argv[2]))["directions"]:
        bounds[d["angle_deg"]] = d["bound_force_N"]
d = defaultdict(list)
for r in rows:
    d[r["angle_deg"]].append((r["force_N"], r["recovered"], (r.get("failure") or "")[:40]))
for a in sorted(d):
    ok = [f for f, rc, _ in d[a] if rc]
    bad = sorted((f, w) for f, rc, w in d[a] if not rc)
    b = bounds.get(a)
    mo = max(ok) if ok else 0
    print(f"{a:6.1f} ok {mo:7.1f}" + (f" ({mo / b:.3f})" if b else "") + (f"  bad {bad[0][0]:7.1f} {bad[0][1]}" if bad else ""))
