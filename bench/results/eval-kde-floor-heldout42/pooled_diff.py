#!/usr/bin/env python3
"""Paired B - A of top-1 success, satisfaction and held-and-satisfied over the (cloud, task) pairs
of several graspctl eval reports at once (order task:combined-rank), with a 95 % cluster bootstrap
over (set, object): 2000 resamples, seed 1. The objects of different held-out sets are different
instances, so each is its own cluster. An empty answer counts as a failure, as in eval-diff.

Usage: pooled_diff.py [--tasks cap,handover] A1 B1 [A2 B2 ...]   (report directories)
"""
import json
import random
import sys

METHOD = 'task:combined-rank'


def pairs(path, tasks):
    report = json.load(open(path + '/report.json'))
    out = {}
    for cloud in report['clouds']:
        for task, answers in cloud.get('tasks', {}).items():
            if tasks and task not in tasks:
                continue
            top = answers.get(METHOD) or []
            success = top[0]['success_rate'] if top else 0.0
            satisfied = 1.0 if (top and top[0]['satisfied']) else 0.0
            held_satisfied = 1.0 if (satisfied and success >= 0.5) else 0.0
            out[(cloud['cloud'], task)] = (cloud['object'], success, satisfied, held_satisfied)
    return out


def main(argv):
    tasks = None
    if argv and argv[0] == '--tasks':
        tasks, argv = set(argv[1].split(',')), argv[2:]
    if not argv or len(argv) % 2:
        sys.exit(__doc__)
    clusters = {}
    for i in range(0, len(argv), 2):
        a, b = pairs(argv[i], tasks), pairs(argv[i + 1], tasks)
        if a.keys() != b.keys():
            sys.exit(f'{argv[i]} and {argv[i + 1]} do not hold the same (cloud, task) pairs')
        for key, (obj, *va) in a.items():
            vb = b[key][1:]
            clusters.setdefault((i, obj), []).append([y - x for x, y in zip(va, vb)] + va)
    keys = list(clusters)

    def means(ks):
        rows = [r for k in ks for r in clusters[k]]
        return [sum(r[j] for r in rows) / len(rows) for j in range(6)], len(rows)

    point, n = means(keys)
    rng = random.Random(1)
    boots = [means([keys[rng.randrange(len(keys))] for _ in keys])[0] for _ in range(2000)]
    print(f'{n} pairs, {len(keys)} objects')
    for j, name in enumerate(['success', 'satisfied', 'held and satisfied']):
        v = sorted(b[j] for b in boots)
        print(f'{name}: A {100 * point[j + 3]:.1f} %, B - A {100 * point[j]:+.1f} pp '
              f'({100 * v[49]:+.1f} to {100 * v[1949]:+.1f})')


if __name__ == '__main__':
    main(sys.argv[1:])
