"""partial_ratios.py MAP_DIR [BOUND_DIR]: per direction of a running (or stopped) map, the largest recovered / smallest lost force so far, and with BOUND_DIR the recovered ratios."""
import json, sys, collections
rows = [json.loads(l) for l in open(sys.argv[1] + "/journal.jsonl")][1:]
best = collections.defaultdict(float); n = collections.Counter(); lost = collections.defaultdict(lambda: 1e9)
for r in rows:
    a = r["angle_deg"]; n[a] += 1
    if r["recovered"]: best[a] = max(best[a], r["force_N"])
    else: lost[a] = min(lost[a], r["force_N"])
print(" ".join(f"{a:g}:{best[a]:.0f}/{lost[a]:.0f}({n[a]})" for a in sorted(n)))
if len(sys.argv) > 2:
    d = json.load(open(sys.argv[2] + "/stress.json"))
    b = {x["angle_deg"]: x["bound_force_N"] for x in d["directions"]}
    r = [best[a] / b[a] for a in sorted(n)]
    print(" ".join(f"{v:.2f}" for v in r), f"min {min(r):.3f} mean {sum(r)/len(r):.3f}")
