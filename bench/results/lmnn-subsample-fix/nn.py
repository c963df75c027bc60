# Helpers for the analyses of this directory: read a task model (model.pb through the protoc Python
# classes), a gen-data table, standardize (clip +-3 sd) and embed rows as TaskPredictor does.
import sys, csv, numpy as np
import os
sys.path.insert(0, os.environ.get('PYPROTO', '/tmp/pyproto'))  # protoc -Iproto --python_out=$PYPROTO proto/grasp/v1/task_model.proto
from grasp.v1 import task_model_pb2 as tm

def load_model(path):
    m = tm.TaskModel(); m.ParseFromString(open(path + '/model.pb', 'rb').read())
    f = m.features
    D = len(f.names)
    Z = np.array(f.demonstrations.data).reshape(f.demonstrations.rows, f.demonstrations.cols)
    return dict(names=list(f.names), hist=np.array(f.histogram_mask), mean=np.array(f.mean), sd=np.array(f.sd),
                w=np.array(f.lmnn_diagonal), Z=Z, y=np.array(f.demonstration_labels), k=f.knn_k,
                t=f.knn_min_positive or (f.knn_k // 2 + 1), opts=dict(m.training_options))

def load_csv(path, names):
    r = csv.reader(open(path)); head = next(r); rows = list(r)
    idx = {h: i for i, h in enumerate(head)}
    X = np.array([[float(row[idx[n]]) for n in names] for row in rows])
    lab = np.array([int(float(row[idx['label']])) for row in rows])
    grp = np.array([int(float(row[idx['object_index']])) for row in rows])
    return X, lab, grp

def standardize(m, X):
    mean = np.where(m['hist'], 0.0, m['mean']); sd = np.where(m['hist'], 1.0, m['sd'])
    return np.clip((X - mean) / sd, -3, 3)

def embed(m, Z):
    return Z * np.sqrt(m['w'])

def knn(m, Zq, k=None):
    k = k or m['k']
    E = embed(m, m['Z']); Q = embed(m, Zq)
    d = ((Q[:, None, :] - E[None, :, :]) ** 2).sum(-1)
    nn = np.argsort(d, axis=1, kind='stable')[:, :k]
    return nn, d
