#!/usr/bin/env python3
"""Remez fit (mpmath, 50 digits) of the polynomials S and C of model/src/trig.rs: relative
error on |r| <= pi/4, each coefficient refitted after rounding the previous ones to f64;
prints the rounded fits error and the coefficients (decimal and hex).

    pip install mpmath && python3 model/tools/trig_remez.py
"""
from mpmath import mp, mpf, sin, cos, sqrt, pi, matrix, lu_solve, log, nstr, cos as mcos, findroot, diff
import struct
mp.dps = 50
def hexf(x): return '0x%016x' % struct.unpack('<Q', struct.pack('<d', x))[0]
L = (pi/4)**2 * mpf('1.0002')
fs = lambda z: (sin(sqrt(z))/sqrt(z) - 1)/z if z > 0 else mpf(-1)/6
fc = lambda z: (cos(sqrt(z)) - 1 + z/2)/z**2 if z > 0 else mpf(1)/24
# weight: relative error of the final function = w(z) * (P - f)
ws = lambda z: z * sqrt(z)*sqrt(z) / (sin(sqrt(z))/sqrt(z)) / sqrt(z)**2 if z > 0 else mpf(0)  # = z/sinc
wc = lambda z: z**2 / cos(sqrt(z))
def remez(f, w, n, a, b, iters=30):
    N = 4000
    grid = [a + (b - a) * mpf(i) / N for i in range(N + 1)]
    fg = [f(z) for z in grid]; wg = [w(z) for z in grid]
    # initial reference: chebyshev-ish
    m = n + 2
    ref = [a + (b - a) * (1 - mcos(pi * i / (m - 1))) / 2 for i in range(m)]
    ref[0] = grid[1]
    for it in range(iters):
        A = matrix(m, m); rhs = matrix(m, 1)
        for i, z in enumerate(ref):
            for j in range(n + 1):
                A[i, j] = z**j
            A[i, n + 1] = (-1)**i / w(z)
            rhs[i] = f(z)
        sol = lu_solve(A, rhs)
        c = [sol[j] for j in range(n + 1)]; E = sol[n + 1]
        err = [wg[i] * (sum(c[j] * grid[i]**j for j in range(n + 1)) - fg[i]) for i in range(N + 1)]
        # find extrema: split into sign-alternating segments
        ext = []
        i = 1
        segs = []
        cur = [1]
        for k in range(2, N + 1):
            if (err[k] > 0) == (err[cur[-1]] > 0): cur.append(k)
            else: segs.append(cur); cur = [k]
        segs.append(cur)
        pts = [max(s, key=lambda k: abs(err[k])) for s in segs]
        while len(pts) > m:
            # drop the smallest at an end
            if abs(err[pts[0]]) < abs(err[pts[-1]]): pts = pts[1:]
            else: pts = pts[:-1]
        if len(pts) < m: print('few extrema', len(pts)); break
        ref = [grid[k] for k in pts]
        mx = max(abs(e) for e in err)
    return c, E, mx
for name, f, w in [('S', fs, ws), ('C', fc, wc)]:
    c, E, mx = remez(f, w, 5, mpf(0), L)
    co = [float(x) for x in c]
    # evaluate with rounded coefficients
    worst = 0
    for i in range(1, 3001):
        x = sqrt(L) * i / 3000; z = x * x
        p = sum(mpf(cc) * z**j for j, cc in enumerate(co))
        if name == 'S': ap, g = x + x**3 * p, sin(x)
        else: ap, g = 1 - z/2 + z**2 * p, cos(x)
        worst = max(worst, abs(ap - g) / abs(g))
    print(name, nstr(log(abs(E), 2), 5), nstr(log(mx, 2), 5), 'rounded', nstr(log(worst, 2), 5))
    for cc in co: print('   ', repr(cc), hexf(cc))

print('--- with leading coefficients fixed to doubles, one after another')
for name, f, w in [('S', fs, ws), ('C', fc, wc)]:
    fixed = []
    for step in range(6):
        k = len(fixed)
        def fk(z, k=k, fixed=fixed):
            r = f(z) - sum(mpf(c) * z**j for j, c in enumerate(fixed))
            return r / z**k if z > 0 else None
        # limit at z=0 avoided: start grid at tiny
        def fk2(z, fk=fk):
            return fk(z) if z > 0 else fk(mpf('1e-20'))
        wk = lambda z, k=k: w(z) * z**k
        if k < 5:
            c, E, mx = remez(fk2, wk, 5 - k, mpf(0), L)
            fixed.append(float(c[0]))
        else:
            c, E, mx = remez(fk2, wk, 0, mpf(0), L)
            fixed.append(float(c[0]))
    co = fixed
    worst = 0
    for i in range(1, 3001):
        x = sqrt(L) * i / 3000; z = x * x
        p = sum(mpf(cc) * z**j for j, cc in enumerate(co))
        if name == 'S': ap, g = x + x**3 * p, sin(x)
        else: ap, g = 1 - z/2 + z**2 * p, cos(x)
        worst = max(worst, abs(ap - g) / abs(g))
    print(name, 'rounded', nstr(log(worst, 2), 5))
    for cc in co: print('   ', repr(cc), hexf(cc))
