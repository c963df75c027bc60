#!/usr/bin/env python3
"""Approach clearance of the answers in graspctl eval reports, against their shake-test outcomes,
and what re-sorting each answer's top K by safe-approach points would have given (offline).

Each REPORT_DIR needs its clearance CSV, written by the clearance tool (`clearance
REPORT_DIR/report.json > CSV`): REPORT_DIR/clearance.csv, or clearance/<name of REPORT_DIR>.csv
beside this script (those of ship11-14 in ../lmnn-subsample-fix are there). Finger clearance = the opened
fingers on the approach (GripperSim's protocol), palm = the swept palm, both to the prepared cloud.

Usage: clearance_tiers.py REPORT_DIR...
"""
import collections
import csv
import json
import os
import sys

METHOD = 'task:combined-rank'
pairs = []
for d in sys.argv[1:]:
    path = d + '/clearance.csv'
    if not os.path.exists(path):
        path = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'clearance', os.path.basename(d.rstrip('/')) + '.csv')
    clr = {(x['cloud'], x['task'], x['method'], int(x['rank'])): x for x in csv.DictReader(open(path))}
    for c in json.load(open(d + '/report.json'))['clouds']:
        for t, v in c.get('tasks', {}).items():
            gs = v.get(METHOD)
            if not gs:
                continue
            for g in gs:
                x = clr[(c['cloud'], t, METHOD, g['rank'])]
                g['cf'] = min(float(x['fleft']), float(x['fright']))
                g['cp'] = float(x['palm'])
            pairs.append((c['class'], t, gs))


def held(g):
    return g['outcomes'].get('HELD', 0) / sum(g['outcomes'].values())


def collided(g):
    return g['outcomes'].get('COLLIDED_ON_APPROACH', 0) / sum(g['outcomes'].values())


every = [g for _, _, gs in pairs for g in gs]
print('answer grasps (top 5) by finger clearance: collided / held share of their trials')
for lo, hi in [(0, .002), (.002, .004), (.004, .006), (.006, .008), (.008, .010), (.010, .012), (.012, 1)]:
    s = [g for g in every if lo <= g['cf'] < hi]
    if s:
        print('  [%4.1f, %4.1f) mm  n=%4d  collided %.3f  held %.3f' % (
            1e3 * lo, 1e3 * min(hi, .02), len(s), sum(map(collided, s)) / len(s), sum(map(held, s)) / len(s)))
print('top-1 grasps by finger clearance')
for lo, hi in [(0, .006), (.006, .008), (.008, .010), (.010, 1)]:
    s = [(cl, gs[0]) for cl, _, gs in pairs if lo <= gs[0]['cf'] < hi]
    if s:
        print('  [%4.1f, %4.1f) mm  n=%4d  collided %.3f  held %.3f  %s' % (
            1e3 * lo, 1e3 * min(hi, .02), len(s), sum(collided(g) for _, g in s) / len(s),
            sum(held(g) for _, g in s) / len(s), collections.Counter(cl for cl, _ in s).most_common()))


def score(pick):
    n = len(pairs)
    s = sat = hs = 0.0
    for _, _, gs in pairs:
        g = pick(gs)
        s += held(g)
        sat += g['satisfied']
        hs += held(g) * g['satisfied']
    return 'success %.3f  satisfied %.3f  held x satisfied %.3f' % (s / n, sat / n, hs / n)


def first_by(points, k):
    return lambda gs: max(enumerate(gs[:k]), key=lambda ig: (points(ig[1]), -ig[0]))[1]


print('answered pairs: %d; top-1 as served: %s' % (len(pairs), score(lambda gs: gs[0])))
for c in (0.008, 0.010):
    for k in (3, 5):
        print('  top %d re-sorted, clearance >= %.0f mm: %s' % (k, 1e3 * c, score(first_by(lambda g: g['cf'] >= c, k))))
        print('  top %d re-sorted, + unoccluded:       %s' % (
            k, score(first_by(lambda g: (g['cf'] >= c) + (g['occluded_fraction'] <= 0), k))))
