import json,sys
for p in sys.argv[1:]:
    d=json.load(open(p+'/stress.json'));r=d['directions']
    rs=[x['ratio'] for x in r]
    print(f"{p.split('/')[-1]:28s}", " ".join(f"{x:.2f}" for x in rs), f"min {min(rs):.3f} mean {sum(rs)/len(rs):.3f} runs {d['runs_executed']} {d['wall_s']/60:.0f}min")
