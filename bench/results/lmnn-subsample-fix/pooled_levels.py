#!/usr/bin/env python3
"""Top-1 success, satisfaction and held-and-satisfied (order task:combined-rank) pooled over the
(cloud, task) pairs of several graspctl eval reports, per task and overall, with a 95 % cluster
bootstrap over (set, object) (2000 resamples, seed 1). An empty answer counts as a failure.

Usage: pooled_levels.py REPORT_DIR...
"""
import json
import random
import sys

rows = []  # (cluster, task, success, satisfied, held_and_satisfied)
for k, path in enumerate(sys.argv[1:]):
    for cloud in json.load(open(path + '/report.json'))['clouds']:
        for task, answers in cloud.get('tasks', {}).items():
            top = answers.get('task:combined-rank') or []
            success = top[0]['success_rate'] if top else 0.0
            satisfied = 1.0 if (top and top[0]['satisfied']) else 0.0
            rows.append(((k, cloud['object']), task, success, satisfied, 1.0 if satisfied and success >= 0.5 else 0.0))


def summary(sel):
    clusters = {}
    for r in sel:
        clusters.setdefault(r[0], []).append(r)
    keys = sorted(clusters)
    means = [sum(r[j] for r in sel) / len(sel) for j in (2, 3, 4)]
    rng = random.Random(1)
    boots = [[], [], []]
    for _ in range(2000):
        pick = [r for c in (rng.choice(keys) for _ in keys) for r in clusters[c]]
        for j in range(3):
            boots[j].append(sum(r[2 + j] for r in pick) / len(pick))
    out = []
    for j in range(3):
        b = sorted(boots[j])
        out.append(f'{100 * means[j]:.1f} % ({100 * b[49]:.1f} to {100 * b[1949]:.1f})')
    return len(sel), len(keys), out


print('| tasks | pairs | objects | top-1 success | top-1 satisfied | held and satisfied |')
print('|---|---|---|---|---|---|')
for task in [None] + sorted({r[1] for r in rows}):
    n, c, (s, t, h) = summary([r for r in rows if task is None or r[1] == task])
    print(f'| {task or "all"} | {n} | {c} | {s} | {t} | {h} |')
