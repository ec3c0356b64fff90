"""Auto vs Direct vs Fft for one call of pfcs.similarity per sub-task (1 thread recommended).

Run: RAYON_NUM_THREADS=1 python benches/auto_grid.py   (prints auto / best-of per configuration)
"""
import numpy as np, pfcs, time
rng=np.random.default_rng(0)
def tm(f,r=5):
    f(); ts=[]
    for _ in range(r):
        t0=time.perf_counter(); f(); ts.append(time.perf_counter()-t0)
    return np.median(ts)
rows=[]
for T in [20000, 200000]:
  for d in [1,3,7]:
    X=np.cumsum(rng.standard_normal((T,d)),0)
    for t in [2,4,8,16,32,64,128]:
      Ys=[X[i*100:i*100+t].copy() for i in range(5)]
      dd=tm(lambda: [pfcs.similarity(X,Y,'sse','direct') for Y in Ys])
      ff=tm(lambda: [pfcs.similarity(X,Y,'sse','fft') for Y in Ys])
      aa=tm(lambda: [pfcs.similarity(X,Y,'sse','auto') for Y in Ys])
      rows.append((T,d,t,dd,ff,aa))
      print(T,d,t,'direct %.2f fft %.2f auto %.2f ms  auto/best %.2f'%(dd*1e3,ff*1e3,aa*1e3,aa/min(dd,ff)))
