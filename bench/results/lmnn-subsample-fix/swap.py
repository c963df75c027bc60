# Which matters for held-out filter accuracy: the metric (LMNN weights) or the reference rows?
import os, sys; sys.path.insert(0, os.path.dirname(os.path.abspath(__file__))); from nn import *
models = {'ship': ('/tmp/zoo-if025/cap/1', '/tmp/graspd-zoo-data/train/cap.csv'),
          'dense': ('/tmp/zoo-cap70-if025/cap/1', '/tmp/graspd-zoo-data-rank/train/cap.csv'),
          'sub': ('/tmp/zoo-cap70sub/cap/1', '/tmp/cap70sub/train/cap.csv')}
M = {}
for k, (mp, csvp) in models.items():
    m = load_model(mp); X, y, g = load_csv(csvp, m['names'])
    assert len(y) == len(m['y']) and (y == m['y']).all(), k
    m['X'] = X; m['g'] = g; M[k] = m
def acc(metric, refs, Xq, yq, t=3, k=5, objvote=False):
    mm = M[metric]; R = M[refs]
    Zr = standardize(mm, R['X']); Zq = standardize(mm, Xq)
    E = embed(mm, Zr); Q = embed(mm, Zq)
    d = ((Q**2).sum(1)[:, None] + (E**2).sum(1)[None, :] - 2 * Q @ E.T)
    if objvote:
        # nearest row of each training object, then the k nearest objects vote with that row's label
        objs = np.unique(R['g']); best = np.zeros((len(Q), len(objs))); lab = np.zeros((len(Q), len(objs)))
        for j, o in enumerate(objs):
            idx = np.where(R['g'] == o)[0]; a = idx[np.argmin(d[:, idx], axis=1)]
            best[:, j] = d[np.arange(len(Q)), a]; lab[:, j] = R['y'][a]
        nn = np.argsort(best, axis=1)[:, :k]; votes = np.take_along_axis(lab, nn, 1).sum(1)
        ndist = np.full(len(Q), k)
    else:
        nn = np.argsort(d, axis=1, kind='stable')[:, :k]; votes = R['y'][nn].sum(1)
        ndist = np.array([len(set(R['g'][r])) for r in nn])
    pred = votes >= t
    return (pred == (yq == 1)).mean(), pred.mean(), ndist.mean()
for s in [7, 8, 9, 10]:
    path = {7: '/tmp/heldout7x6b', 8: '/tmp/heldout8x6', 9: '/tmp/heldout9x6', 10: '/tmp/heldout10x6'}[s] + '/train/cap.csv'
    Xq, yq, gq = load_csv(path, M['ship']['names'])
    print(f'seed {s}: {len(yq)} rows, {yq.mean():.3f} positive')
    for metric in ['ship', 'dense', 'sub']:
        for refs in ['ship', 'dense', 'sub']:
            a, pr, nd = acc(metric, refs, Xq, yq)
            ao, pro, _ = acc(metric, refs, Xq, yq, objvote=True)
            print(f'  metric {metric:5s} refs {refs:5s}: acc {a:.3f} accepted {pr:.3f} distinct objs in 5NN {nd:.2f} | object vote acc {ao:.3f} accepted {pro:.3f}')
