"""FFT vs direct error on long demonstrations with large offsets (docs/numerics.md).

Run: python benches/fft_error.py [T ...]   (default 1e5 1e6)
"""
import sys

import numpy as np

import pfcs
rng=np.random.default_rng(3)
for T in [int(float(a)) for a in sys.argv[1:]] or [10**5, 10**6]:
  X=1e3+1e-3*np.cumsum(rng.standard_normal((T,3)),0)/np.sqrt(T)*30
  Y=X[T//3:T//3+500]+1e-5*rng.standard_normal((500,3))
  for metric in ['ccs','sse','cos']:
    d=pfcs.similarity(X,Y,metric,'direct'); f=pfcs.similarity(X,Y,metric,'fft')
    if metric=='ccs':
        scale=np.convolve(np.abs(X).sum(1), np.ones(500), 'valid')*np.abs(Y).max()  # upper-bound-ish of sum|y.x|
    elif metric=='sse':
        scale=-d
    else:
        scale=np.full_like(d, 499.0)
    r=np.abs(f-d)/scale
    print(T, metric, 'max|fft-direct|=%.3g'%np.abs(f-d).max(), 'max rel to sum|terms| %.3g'%r.max(), 'median %.3g'%np.median(r))
