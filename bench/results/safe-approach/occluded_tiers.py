#!/usr/bin/env python3
"""The occluded share of the answers in graspctl eval reports against their shake-test outcomes, and
what re-sorting each answer's top K by it would have given (offline; the first look, 2026-12-24).

Usage: occluded_tiers.py REPORT_DIR...
"""
import json,sys
pairs=[]
for d in sys.argv[1:]:
    r=json.load(open(d+'/report.json'))
    for c in r['clouds']:
        for t,v in c.get('tasks',{}).items():
            gs=v.get('task:combined-rank')
            if gs: pairs.append((c['class'],t,gs))
def sr(g): n=sum(g['outcomes'].values()); return g['outcomes'].get('HELD',0)/n
def ev(pick):
    s=sat=hs=0
    for cl,t,gs in pairs:
        g=pick(gs); s+=sr(g); sat+=g['satisfied']; hs+=sr(g)*g['satisfied']
    n=len(pairs); return '%.3f %.3f %.3f'%(s/n,sat/n,hs/n)
print('top1      ',ev(lambda gs:gs[0]))
for th in [0,0.01,0.02,0.03,0.04]:
  for K in [2,3,5]:
    def pick(gs,th=th,K=K):
        for g in gs[:K]:
            if g['occluded_fraction']<=th+1e-12: return g
        return gs[0]
    print('occ<=%.2f K=%d'%(th,K),ev(pick))
print('oracle-succ', ev(lambda gs:max(gs,key=sr)))
print('oracle-hs', ev(lambda gs:max(gs,key=lambda g:sr(g)*g['satisfied'])))
print('n pairs',len(pairs), 'mean len', sum(len(g) for _,_,g in pairs)/len(pairs))
print('---- tiers')
def tierpick(key,K=5):
    def p(gs):
        best=None
        for i,g in enumerate(gs[:K]):
            k=(key(g),-i)
            if best is None or k>best[0]: best=(k,g)
        return best[1]
    return p
for name,key in [('occ0',lambda g:g['occluded_fraction']<=1e-12),
                 ('depth10',lambda g:g['grip_contact_depth_m']>=0.010),
                 ('depth8',lambda g:g['grip_contact_depth_m']>=0.008),
                 ('occ0+depth10',lambda g:(g['occluded_fraction']<=1e-12)+(g['grip_contact_depth_m']>=0.010)),
                 ('occ0,depth10 lex',lambda g:(g['occluded_fraction']<=1e-12,g['grip_contact_depth_m']>=0.010)),
                 ('depth10,occ0 lex',lambda g:(g['grip_contact_depth_m']>=0.010,g['occluded_fraction']<=1e-12)),
                 ('occ<=.02+depth10',lambda g:(g['occluded_fraction']<=0.02)+(g['grip_contact_depth_m']>=0.010)),
                 ]:
    for K in [3,5]:
        print('%-18s K=%d'%(name,K), ev(tierpick(key,K)))
