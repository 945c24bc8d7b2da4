#!/usr/bin/env python3
"""The Cody-Waite reduction bound of model/src/trig.rs: for every k with |k pi/2| < 2^17, the
relative error of the reduced angle at the double nearest to k pi/2 (80 digits), the worst per
power of two of k.

    pip install mpmath && python3 model/tools/trig_reduction_bound.py
"""
from mpmath import mp, mpf, pi, log, nstr, floor, ldexp, frexp
mp.dps = 80
h = pi/2
def trunc_bits(x, bits):
    m, e = frexp(x)
    return ldexp(floor(ldexp(m, bits)), e - bits)
P1 = trunc_bits(h, 36); P2 = trunc_bits(h - P1, 36); P3 = mpf(float(h - P1 - P2))
T = abs(h - P1 - P2 - P3)
worst = {}
for k in range(1, 83445):
    v = k*h
    d = abs(v - mpf(float(v)))
    err = k*T + ldexp(k*P3, -53)
    rel = err/d
    b = int(log(k, 2))
    if rel > worst.get(b, (0,))[0]: worst[b] = (rel, k, d)
for b in sorted(worst):
    rel, k, d = worst[b]
    print(b, 'log2 rel', nstr(log(rel,2),4), 'k', k, 'R log2', nstr(log(d,2),4))
