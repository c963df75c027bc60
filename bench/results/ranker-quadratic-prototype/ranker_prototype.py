#!/usr/bin/python3
"""Offline prototype (not shipped): the within-object success ranker of trainer step 5d
(models/stats/pairwise_ranker.h), linear as shipped or on a quadratic expansion of its inputs,
trained on gen-data sets of different sizes and scored on the two 42-object held-out sets.

Model: z = clip((x - mean) / s, -6, 6) with s the pooled within-object sd of each of the 14
metrics; features E = z (linear) or [z, z^2, z_i z_j (i < j)] (quadratic, 119 columns),
standardized again the same way; weights w minimize the mean over within-object (held, dropped)
pairs of log(1 + exp(-w.(E_i - E_j))) + (l2 / 2) |w|^2 (Newton's method), as FitPairwiseRanker.

For each training set: grouped 5-fold CV over objects (training objects only) chooses the
expansion and l2 by out-of-fold within-object AUC; then every variant is refitted on the whole
set and scored on the held-out labelled grasps:
  - within-object AUC (pairs of grasps of one object with different shake-test outcomes);
  - top-1 proxy: per (cloud, task), among the labelled grasps the teacher judges task-positive,
    the shake-test success rate of the grasp the ranker puts first (the oracle takes the best).
Usage: ranker_prototype.py HELDOUT7_CSV HELDOUT8_CSV NAME=TRAIN_CSV...   (gen-data grasps.csv)
"""
import csv
import sys

import numpy as np

METRICS = ['point_arrangement', 'triangle_size', 'finger_extension', 'finger_spread', 'finger_limit',
           'grasp_energy', 'parallel_symmetry', 'skewness', 'volume_enclosed', 'wrench_space_volume',
           'perpendicular_symmetry', 'epsilon', 'pad_contact_cos', 'pad_contact_depth']
TASKS = ['pouring', 'handover', 'tool_use', 'lift_up', 'cap']
L2_GRID = [1e-3, 1e-2, 3e-2, 1e-1]


def load(path):
    rows = [r for r in csv.DictReader(open(path)) if r['success'] != '']
    return {
        'X': np.array([[float(r['m_' + m]) for m in METRICS] for r in rows]),
        'y': np.array([float(r['success']) for r in rows]),
        'group': np.array([r['object'] for r in rows]),
        'cloud': np.array([r['object'] + '_v' + r['view'] for r in rows]),
        'rate': np.array([float(r['success_rate']) for r in rows]),
        'task': {t: np.array([r['label_' + t] == '1' for r in rows]) for t in TASKS},
    }


def within_sd(X, g):
    dev = np.concatenate([X[g == k] - X[g == k].mean(0) for k in np.unique(g)])
    sd = np.sqrt((dev ** 2).mean(0))
    sd[sd < 1e-12] = 1.0
    return sd


def expand(Z, quadratic):
    if not quadratic:
        return Z
    cols = [Z, Z ** 2] + [(Z[:, i] * Z[:, j])[:, None] for i in range(Z.shape[1]) for j in range(i + 1, Z.shape[1])]
    return np.hstack(cols)


def pairs(y, g):
    out = []
    for k in np.unique(g):
        idx = np.where(g == k)[0]
        pos, neg = idx[y[idx] > 0.5], idx[y[idx] <= 0.5]
        out.extend((i, j) for i in pos for j in neg)
    return np.array(out)


def fit(X, y, g, quadratic, l2):
    mean, sd = X.mean(0), within_sd(X, g)
    features = lambda A: expand(np.clip((A - mean) / sd, -6, 6), quadratic)
    E = features(X)
    mean2, sd2 = E.mean(0), within_sd(E, g)
    P = pairs(y, g)
    D = ((E[P[:, 0]] - mean2) / sd2) - ((E[P[:, 1]] - mean2) / sd2)
    w = np.zeros(E.shape[1])
    for _ in range(100):
        p = 1.0 / (1.0 + np.exp(D @ w))
        grad = -(D * p[:, None]).mean(0) + l2 * w
        H = (D * (p * (1 - p))[:, None]).T @ D / len(D) + l2 * np.eye(len(w))
        step = np.linalg.solve(H, grad)
        w -= step
        if np.abs(step).max() < 1e-10:
            break
    return lambda A: ((features(A) - mean2) / sd2) @ w


def auc_within(score, y, g):
    concordant = total = 0.0
    for k in np.unique(g):
        i = g == k
        pos, neg = score[i][y[i] > 0.5], score[i][y[i] <= 0.5]
        for a in pos:
            concordant += (a > neg).sum() + 0.5 * (a == neg).sum()
            total += len(neg)
    return concordant / total


def top1(score, d):
    picked, best = [], []
    for c in np.unique(d['cloud']):
        i = np.where(d['cloud'] == c)[0]
        for t in TASKS:
            j = i[d['task'][t][i]]
            if len(j):
                picked.append(d['rate'][j[np.argmax(score[j])]])
                best.append(d['rate'][j].max())
    return np.mean(picked), np.mean(best), len(picked)


def main():
    held = [load(sys.argv[1]), load(sys.argv[2])]
    print('| training set | labelled grasps | objects | variant | grouped CV AUC within objects | seed 7: AUC within objects | top-1 proxy | seed 8: AUC within objects | top-1 proxy |')
    print('|---|---|---|---|---|---|---|---|---|')
    for arg in sys.argv[3:]:
        name, path = arg.split('=', 1)
        d = load(path)
        objects = np.unique(d['group'])
        perm = np.random.default_rng(1).permutation(objects)
        folds = [perm[i::5] for i in range(5)]
        variants = [(q, l2) for q in (False, True) for l2 in L2_GRID]
        cv = {}
        for q, l2 in variants:
            oof = np.zeros(len(d['y']))
            for f in folds:
                te = np.isin(d['group'], f)
                s = fit(d['X'][~te], d['y'][~te], d['group'][~te], q, l2)
                oof[te] = s(d['X'][te])
            cv[(q, l2)] = auc_within(oof, d['y'], d['group'])
        chosen = max(cv, key=cv.get)
        for q, l2 in variants:
            s = fit(d['X'], d['y'], d['group'], q, l2)
            cells = []
            for h in held:
                sc = s(h['X'])
                cells += ['%.3f' % auc_within(sc, h['y'], h['group']), '%.3f' % top1(sc, h)[0]]
            label = ('quadratic' if q else 'linear') + ' l2 %g' % l2 + (' **(CV choice)**' if (q, l2) == chosen else '')
            print('| %s | %d | %d | %s | %.3f | %s |' % (name, len(d['y']), len(objects), label, cv[(q, l2)], ' | '.join(cells)))
    for k, h in zip((7, 8), held):
        m, b, n = top1(np.zeros(len(h['y'])), h)
        print('seed %d: %d (cloud, task) pairs with a teacher-positive labelled grasp; oracle top-1 %.3f' % (k, n, b))


if __name__ == '__main__':
    main()
