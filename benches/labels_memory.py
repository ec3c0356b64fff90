"""Peak-RSS growth of pfcs.labels vs pfcs.segment at T = 1e7, d = 3, five sub-tasks.

Run: python benches/labels_memory.py labels; python benches/labels_memory.py segment
(one fresh process each; the data is generated in chunks so it does not raise the peak).
"""
import sys, resource, time, numpy as np, pfcs
T=10_000_000
X=np.empty((T,3)); rng=np.random.default_rng(0); acc=np.zeros(3)
for a in range(0,T,100_000):
    c=np.cumsum(rng.standard_normal((100_000,3)),0)*1e-3+acc; X[a:a+100_000]=c; acc=c[-1]
Ys=[X[i*1_500_000:i*1_500_000+2000].copy() for i in range(5)]
base=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss/1024
t0=time.perf_counter()
if sys.argv[1]=='labels': z=pfcs.labels(X,Ys,metric='sse')
else: z=pfcs.segment(X,Ys,metric='sse').labels
dt=time.perf_counter()-t0
peak=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss/1024
print(sys.argv[1], 'time %.2fs'%dt, 'X %.0f MiB'%(X.nbytes/2**20), 'Q %.0f MiB'%(T*5*8/2**20), 'growth %.0f MiB'%(peak-base))
