# filteracc.py ZOO... : held-out k-NN filter accuracy (model's metric, references, k and vote threshold)
# per task and held-out set, on the labelled grasps of heldout/train/TASK.csv
import os, sys; sys.path.insert(0, os.path.dirname(os.path.abspath(__file__))); from nn import *
sets = [(int(a.split('=')[0]), a.split('=')[1]) for a in sys.argv[1:] if '=' in a and a[0].isdigit()]
zoos = [a for a in sys.argv[1:] if not (a[0].isdigit() and '=' in a)]
tasks = [t for t in ['cap', 'handover', 'lift_up', 'pouring', 'tool_use'] if all(__import__('os').path.exists(f'{z}/{t}/1/model.pb') for z in zoos)]
for task in tasks:
    for z in zoos:
        m = load_model(f'{z}/{task}/1'); E = embed(m, m['Z']); row = []
        for s, p in sets:
            Xq, yq, gq = load_csv(f'{p}/train/{task}.csv', m['names'])
            Q = embed(m, standardize(m, Xq))
            d = (Q**2).sum(1)[:, None] + (E**2).sum(1)[None, :] - 2 * Q @ E.T
            nn = np.argsort(d, axis=1, kind='stable')[:, :m['k']]; pred = m['y'][nn].sum(1) >= m['t']
            row.append(((pred == (yq == 1)).mean(), pred.mean(), (yq[pred] == 1).mean() if pred.any() else float('nan')))
        print(f'{task:9s} {z:28s} t={m["t"]} n={len(m["y"]):5d} acc ' + ' '.join(f'{a:.3f}' for a, _, _ in row) +
              f' | mean {np.mean([a for a, _, _ in row]):.3f} | precision ' + ' '.join(f'{p:.2f}' for _, _, p in row))
