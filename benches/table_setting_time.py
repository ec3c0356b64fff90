"""Table-setting task: time per pfcs.segment call for each metric (fixed-cost check).

Run: RAYON_NUM_THREADS=1 python benches/table_setting_time.py
"""
import numpy as np, pfcs, time
from pfcs.io import load_table_setting
ts=load_table_setting(); X=ts.full_tasks['fetch_recorded_demo_1730997119']; Ys=ts.templates()
for m in ['ccs','sse','cos']:
    for meth in ['auto','fft']:
        pfcs.segment(X,Ys,metric=m,mode='gaps',method=meth)
        t0=time.perf_counter()
        for _ in range(200): pfcs.segment(X,Ys,metric=m,mode='gaps',method=meth)
        print(m, meth, '%.3f ms'%((time.perf_counter()-t0)/200*1e3))
x=np.ascontiguousarray(X)
t0=time.perf_counter()
for _ in range(200): pfcs._pfcs.segment(x,[np.ascontiguousarray(y) for y in Ys],None,'cos','gaps','fft',None)
print('raw binding cos', (time.perf_counter()-t0)/200*1e3)
