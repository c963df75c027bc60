#!/usr/bin/env python3
"""The ceiling of any order of the candidates, from graspctl eval reports run with --pool-trials.

Per (class, task) and pooled: pairs, achievable pairs (a collision-free candidate held in the pool's
shake test, success rate >= the threshold, and the teacher judges it to satisfy the task), the
served top 1 held and satisfied, and the best of the served top 5.

Usage: ceiling.py [--method task:combined-rank] REPORT_JSON...
"""
import collections
import json
import sys

args = sys.argv[1:]
method = 'task:combined-rank'
if args[:1] == ['--method']:
    method, args = args[1], args[2:]
rows = collections.defaultdict(lambda: collections.Counter())
for path in args:
    report = json.load(open(path))
    threshold = report['config']['success_threshold']
    for cloud in report['clouds']:
        for task, per_method in cloud['tasks'].items():
            if 'achievable_candidates' not in per_method:
                sys.exit('%s: no achievable_candidates (run eval with --pool-trials)' % path)
            answer = per_method.get(method) or []
            ok = [g['success_rate'] >= threshold and g['satisfied'] for g in answer]
            for key in ((cloud['class'], task), ('all', '')):
                r = rows[key]
                r['pairs'] += 1
                r['achievable'] += per_method['achievable_candidates'] > 0
                r['held_possible'] += per_method['held_candidates'] > 0
                r['top1'] += bool(ok) and ok[0]
                r['top5'] += any(ok)
                r['top1_satisfied'] += bool(answer) and answer[0]['satisfied']
                r['top5_satisfied'] += any(g['satisfied'] for g in answer)

print('| class | task | pairs | with a held candidate | achievable (ceiling) | top-1 held and satisfied | best of top 5 | '
      'top-1 satisfied | any of top 5 satisfied |')
print('|---|---|---|---|---|---|---|---|---|')
for (cls, task), r in sorted(rows.items(), key=lambda kv: (kv[0][0] == 'all', kv[0])):
    n = r['pairs']
    pct = lambda k: '%.1f %%' % (100.0 * r[k] / n)
    print('| %s | %s | %d | %s | %d (%s) | %s | %s | %s | %s |' % (
        cls, task, n, pct('held_possible'), r['achievable'], pct('achievable'), pct('top1'), pct('top5'),
        pct('top1_satisfied'), pct('top5_satisfied')))
