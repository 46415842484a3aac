"""bracket.py JOURNAL BOUNDCSV: per direction [best OK, lowest lost]/bound, run counts."""
import csv, json, sys
from collections import defaultdict
runs = defaultdict(list)
for line in open(sys.argv[1]):
    r = json.loads(line)
    if r.get("type") == "run":
        runs[r["angle_deg"]].append(r)
bound = {float(row["angle_deg"]): float(row["bound_force_N"]) for row in csv.DictReader(open(sys.argv[2]))}
lows = []
for a in sorted(runs):
    ok = [r["force_N"] for r in runs[a] if r["recovered"]]
    bad = [r for r in runs[a] if not r["recovered"]]
    b = bound[a]
    lo = max(ok) / b if ok else 0.0
    hi = min(r["force_N"] for r in bad) / b if bad else float("inf")
    why = min(bad, key=lambda r: r["force_N"])["failure"][:70] if bad else ""
    lows.append(lo)
    print(f"{a:6.1f} n={len(runs[a]):2d} ok {lo:.3f} lost {hi:.3f}  {why}")
print("min lower", min(lows), "mean lower", sum(lows) / len(lows))
