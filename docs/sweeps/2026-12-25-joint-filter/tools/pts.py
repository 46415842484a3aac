import csv, sys
rows = list(csv.DictReader(open(sys.argv[1] + "/stress.csv")))
ratios = [float(x) for x in sys.argv[2].split(",")]
print(";".join(f"{float(r['angle_deg']):g}:" + ",".join(f"{q*float(r['bound_force_N']):.3f}" for q in ratios) for r in rows))
