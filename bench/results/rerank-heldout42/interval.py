"""Paired difference reranked - served of top-1 success (mean rate) and satisfaction over every
(cloud, task) pair of the report (empty answers 0), with the 95 % cluster-bootstrap interval over
objects (2000 resamples, seed 1). Usage: interval.py REPORT_JSON RERANK_JSON"""
import json, sys, random, collections
rep = json.load(open(sys.argv[1])); d = json.load(open(sys.argv[2]))
idx = {(p['cloud'], p['task']): p for p in d}
by_obj = collections.defaultdict(list)  # object -> [(served rate, rr rate, served sat, rr sat)]
for c in rep['clouds']:
    for task in c.get('tasks', {}):
        p = idx.get((c['cloud'], task))
        if p is None: by_obj[c['object']].append((0, 0, 0, 0)); continue
        s = sorted(p['served'], key=lambda g: g['rank'])[0]; r = sorted(p['served'], key=lambda g: (-g['hull'], g['rank']))[0]
        by_obj[c['object']].append((s['true'], r['true'], bool(s['satisfied']), bool(r['satisfied'])))
objs = sorted(by_obj); rng = random.Random(1)
def stat(rows, i, j): return sum(x[j] - x[i] for x in rows) / len(rows)
rows = [x for o in objs for x in by_obj[o]]
for name, i, j in (('success', 0, 1), ('satisfied', 2, 3)):
    bs = sorted(stat([x for o in [rng.choice(objs) for _ in objs] for x in by_obj[o]], i, j) for _ in range(2000))
    print(f'{sys.argv[2]} {len(rows)} pairs, reranked - served {name}: {100*stat(rows, i, j):+.1f} pp ({100*bs[49]:+.1f} to {100*bs[1949]:+.1f})')
