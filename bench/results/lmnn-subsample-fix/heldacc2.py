# heldacc2.py MODEL TASK WEIGHTS lambda... : held-out filter accuracy with the model's refs/standardizer/k/t, metric WEIGHTS shrunk by lambda
import os, sys; sys.path.insert(0, os.path.dirname(os.path.abspath(__file__))); from nn import *
m = load_model(sys.argv[1]); task = sys.argv[2]
w = np.loadtxt(sys.argv[3]) if sys.argv[3] != 'model' else m['w']
var = m['Z'].var(0, ddof=1)
def shrink(w, lam):
    if lam == 0: return w
    s = (w * var).sum(); c = var.sum() / s
    return (1 - lam) * c * w + lam
for lam in [float(a) for a in sys.argv[4:]]:
    ww = shrink(w, lam); E = m['Z'] * np.sqrt(ww); row = []
    for p in ['/tmp/heldout7x6b', '/tmp/heldout8x6', '/tmp/heldout9x6', '/tmp/heldout10x6']:
        Xq, yq, gq = load_csv(p + f'/train/{task}.csv', m['names'])
        Q = standardize(m, Xq) * np.sqrt(ww)
        d = (Q**2).sum(1)[:, None] + (E**2).sum(1)[None, :] - 2 * Q @ E.T
        nn = np.argsort(d, axis=1, kind='stable')[:, :5]; pred = m['y'][nn].sum(1) >= m['t']
        row.append((pred == (yq == 1)).mean())
    print(f'{sys.argv[3]} lambda {lam}: ' + ' '.join(f'{a:.3f}' for a in row) + f'  mean {np.mean(row):.3f}')
