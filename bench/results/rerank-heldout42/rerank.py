#!/usr/bin/env python3
"""Experiment (not part of graspd): does a shake test on a reconstruction of the sensor cloud
predict the true-object shake test of a method's top 5? For every answered (cloud, task) pair of
an eval report.json (per-grasp poses and true-mesh outcomes), `graspctl sim --cloud CLOUD
--remove-plane --cloud-model MODEL --trials 10 --seed 11` shake-tests the same 5 poses on the
cloud's reconstruction; analyze.py and interval.py rerank by that rate.
Usage: rerank.py REPORT_JSON GRASPCTL TARGET METHOD MODEL OUT_JSON
  e.g. rerank.py bench/results/eval-heldout42/report.json build/bin/graspctl 127.0.0.1:50072 \
       task:combined pieces pieces.json   (graspd on models/zoo at TARGET; ~2.5 min)"""
import json, subprocess, sys, concurrent.futures as cf
report, G, target, method, model = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5]
trials = 10
r = json.load(open(report))
jobs = []
for c in r['clouds']:
    for task, methods in c.get('tasks', {}).items():
        gs = methods.get(method) or []
        if gs: jobs.append((c, task, gs))
def hull(job):
    c, task, gs = job
    cmd = [G, '--target', target, '--timeout-ms', '600000', 'sim', '--cloud', c['cloud'], '--remove-plane',
           '--cloud-model', model, '--trials', str(trials), '--seed', '11', '--json']
    for g in gs: cmd += ['--grasp', ','.join(repr(float(v)) for v in g['pose'])]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0: return job, None, p.stderr.strip()[:300]
    res = json.loads(p.stdout)
    return job, [x.get('successRate', x.get('success_rate', 0.0)) for x in res['results']], None
out = []
with cf.ThreadPoolExecutor(2) as ex:
    for job, rates, e in ex.map(hull, jobs):
        c, task, gs = job
        if rates is None:
            print('fail', c['cloud'], task, e, file=sys.stderr); continue
        out.append({'object': c['object'], 'class': c['class'], 'cloud': c['cloud'], 'task': task,
                    'served': [{'rank': g['rank'], 'true': g['success_rate'], 'satisfied': g.get('satisfied'),
                                'hull': h} for g, h in zip(gs, rates)]})
json.dump(out, open(sys.argv[6], 'w'), indent=1)
