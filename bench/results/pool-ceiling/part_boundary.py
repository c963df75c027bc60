#!/usr/bin/python3
"""Offline check of two "part boundary near the pads" quantities on eval --pool-trials records.

For every pool candidate of the clouds of CLASS: the cloud's extent along the closing direction
within the finger length, in the pad span (|axis| <= w/2) and in the two strips beside it
(w/2 < |axis| < 3w/2). |left - right| is large where the pads sit at a step in the cross-section
(a screwdriver's handle next to its shaft); side / middle is small where the pads hold a narrow
part beside a wider one. Prints, per (object, view), the within-object AUC of -|left - right| and
of side / middle for the teacher's verdict on TASK. Needs the clouds at the report's paths (the
held-out set) and numpy.

Usage: part_boundary.py REPORT_JSON CLASS TASK
"""
import json,sys,numpy as np,collections
def read_pcd(path):
    data=open(path,'rb').read()
    i=data.index(b'DATA binary\n')+len(b'DATA binary\n')
    hdr=data[:i].decode()
    n=int([l for l in hdr.splitlines() if l.startswith('POINTS')][0].split()[1])
    arr=np.frombuffer(data[i:i+16*n],dtype=np.float32).reshape(n,4)
    return arr[:,:3].astype(np.float64)
def quat_to_R(x,y,z,w):
    return np.array([[1-2*(y*y+z*z),2*(x*y-z*w),2*(x*z+y*w)],[2*(x*y+z*w),1-2*(x*x+z*z),2*(y*z-x*w)],[2*(x*z-y*w),2*(y*z+x*w),1-2*(x*x+y*y)]])
W=0.02; L=0.04
r=json.load(open(sys.argv[1])); cls=sys.argv[2]; task=sys.argv[3]
rows=[]
for c in r['clouds']:
    if c['class']!=cls or 'pool' not in c: continue
    P=read_pcd(c['cloud'])
    P=P[np.isfinite(P).all(1)]
    P=P[P[:,2]>0.004]  # drop the table (world frame, table at z=0)
    for g in c['pool']:
        px,py,pz,qx,qy,qz,qw,w=g['pose']
        R=quat_to_R(qx,qy,qz,qw); q=(P-np.array([px,py,pz]))@R  # grasp frame: x closing, y axis, z approach
        inz=np.abs(q[:,2])<=L/2
        def ext(sel):
            s=q[sel&inz&(np.abs(q[:,0])<=w/2+0.01)]
            return (s[:,0].max()-s[:,0].min()) if len(s)>2 else 0.0
        wide=3*W
        a=ext((q[:,1]>-wide)&(q[:,1]<-W/2)); b=ext((q[:,1]>W/2)&(q[:,1]<wide)); m=ext(np.abs(q[:,1])<=W/2)
        rows.append((c['object'],c['view'],task in g['satisfied_tasks'],abs(a-b),min(a,b)/max(m,1e-3),g['success_rate']))
def auc(pos,neg):
    if not pos or not neg: return None
    s=sum((p>n)+0.5*(p==n) for p in pos for n in neg); return s/len(pos)/len(neg)
by=collections.defaultdict(list)
for o,v,sat,st,ratio,sr in rows: by[(o,v)].append((sat,st,ratio))
for k,v in sorted(by.items()):
    pos=[-x[1] for x in v if x[0]]; neg=[-x[1] for x in v if not x[0]]
    pos2=[x[2] for x in v if x[0]]; neg2=[x[2] for x in v if not x[0]]
    a=auc(pos,neg); b=auc(pos2,neg2)
    print(k,len(v),'sat',len(pos),'AUC(-|side diff|)',None if a is None else round(a,2),'AUC(side/mid)',None if b is None else round(b,2))
