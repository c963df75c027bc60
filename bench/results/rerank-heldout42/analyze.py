"""Rerank each answer's top 5 by the reconstruction's shake-test rate (ties: the served rank).
Usage: analyze.py RERANK_JSON [THRESHOLD=0.5] [PAIRS=answered]; PAIRS = every (cloud, task) pair
of the report (empty answers count 0), 264 for eval-heldout42."""
import json, sys, random, collections
d = json.load(open(sys.argv[1])); thr = float(sys.argv[2]) if len(sys.argv) > 2 else 0.5
def top1(rows, key):
    b = sorted(rows, key=key)[0]; return b['true'] >= thr, bool(b['satisfied'])
by_obj = collections.defaultdict(list)
for p in d:
    s = p['served']
    base = top1(s, lambda g: g['rank'])
    rr = top1(s, lambda g: (-g['hull'], g['rank']))
    # the best any order of the 5 could do ('hull' holds the reconstruction's rate, whatever model)
    oracle = max(g['true'] >= thr for g in s)
    by_obj[p['object']].append((base, rr, oracle, p['class'], p['task']))
pairs = [x for v in by_obj.values() for x in v]
n = len(pairs)
f = lambda i, j: sum(x[i][j] for x in pairs) / n
print(f'pairs {n}  served top-1 held {f(0,0):.3f} sat {f(0,1):.3f} | hull-reranked held {f(1,0):.3f} sat {f(1,1):.3f} | any of top5 held {sum(x[2] for x in pairs)/n:.3f}')
# cluster bootstrap of the paired difference (objects)
objs = list(by_obj); rng = random.Random(1); diffs = []
for _ in range(2000):
    pick = [rng.choice(objs) for _ in objs]; rows = [x for o in pick for x in by_obj[o]]
    diffs.append(sum(x[1][0] - x[0][0] for x in rows) / len(rows))
diffs.sort(); print(f'held: reranked - served {f(1,0)-f(0,0):+.3f} ({diffs[49]:+.3f} to {diffs[1949]:+.3f})')
# AUC of hull rate vs true outcome over all grasps
allg = [(g['hull'], g['true'] >= thr) for p in d for g in p['served']]
pos = [h for h, t in allg if t]; neg = [h for h, t in allg if not t]
auc = sum((a > b) + 0.5 * (a == b) for a in pos for b in neg) / max(1, len(pos) * len(neg))
print(f'grasps {len(allg)}  AUC(hull rate -> true held) {auc:.3f}')
per = collections.defaultdict(lambda: [0, 0, 0])
for b, rr, o, cl, t in pairs: per[cl][0] += 1; per[cl][1] += b[0]; per[cl][2] += rr[0]
for cl, (k, a, b) in sorted(per.items()): print(f'  {cl:8s} {k:3d}  served {a/k:.2f}  reranked {b/k:.2f}')
# On every (cloud, task) pair of the report (empty answers = 0), mean success rate of the top 1,
# as graspctl eval's "top-1 success".
total = int(sys.argv[3]) if len(sys.argv) > 3 else n
rate = lambda key: sum(sorted(p['served'], key=key)[0]['true'] for p in d) / total
print(f'top-1 success (mean rate, {total} pairs): served {rate(lambda g: g["rank"]):.3f} reranked {rate(lambda g: (-g["hull"], g["rank"])):.3f} oracle {sum(max(g["true"] for g in p["served"]) for p in d)/total:.3f}')
sat = lambda key: sum(bool(sorted(p['served'], key=key)[0]['satisfied']) for p in d) / total
print(f'top-1 satisfied ({total} pairs): served {sat(lambda g: g["rank"]):.3f} reranked {sat(lambda g: (-g["hull"], g["rank"])):.3f}')
