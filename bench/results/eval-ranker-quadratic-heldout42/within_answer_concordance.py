import json,sys
# within-answer concordance of each score with success_rate, task:combined-rank answers only
for path in sys.argv[1:]:
    r=json.load(open(path)); res={}
    for key in ['success_rank','kde_log_likelihood','p_success']:
        con=dis=0
        for c in r['clouds']:
            for task,t in c['tasks'].items():
                g=t.get('task:combined-rank') or []
                for i in range(len(g)):
                    for j in range(i+1,len(g)):
                        a,b=g[i],g[j]
                        if a['success_rate']==b['success_rate'] or key not in a or key not in b: continue
                        s=(a[key]-b[key])*(a['success_rate']-b['success_rate'])
                        if s>0: con+=1
                        elif s<0: dis+=1
                        else: con+=.5; dis+=.5
        res[key]='%.3f (%d)'%(con/max(1,con+dis),con+dis)
    # rank-1 position stats: share of top-1 where top1 is ranker-best within the top5
    print(path,res)
