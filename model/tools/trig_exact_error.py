#!/usr/bin/env python3
"""A replica of model/src/trig.rs in Python floats (the same operations in the same order),
compared with exact values (mpmath, 50 digits) and with glibc (math.sin, math.cos) on random
angles and angles near multiples of pi/2: the largest ulp errors of both, and how many differ.

    pip install mpmath && python3 model/tools/trig_exact_error.py
"""
import struct, math, random
from mpmath import mp, mpf, sin as msin, cos as mcos
mp.dps = 50
f = lambda h: struct.unpack('<d', struct.pack('<Q', h))[0]
bits = lambda x: struct.unpack('<Q', struct.pack('<d', x))[0]
TWO_OVER_PI=f(0x3fe45f306dc9c883); SHIFT=6755399441055744.0
P1=f(0x3ff921fb54440000); P2=f(0x3d868c234c4c0000); P3=f(0x3b298a2e03707345)
S=[f(h) for h in [0xbfc5555555555548,0x3f811111110f730 | 0x3f80000000000000 if False else 0x3f8111111110f730,0xbf2a01a019be9217,0x3ec71de35552b526,0xbe5ae5e4b83e3879,0x3de5d8b55940e6c9]]
C=[f(h) for h in [0x3fa555555555554b,0xbf56c16c16c15013,0x3efa01a019c8ed07,0xbe927e4f7f1410db,0x3e21ee9db8e2ef60,0xbda8fa65e911bece]]
def k_(x):
    t = x*TWO_OVER_PI + SHIFT; k = t - SHIFT
    r = x - k*P1; w = k*P2; a = r - w; b = a - r
    ae = (r - (a - b)) - (w + b); tail = ae - k*P3
    hi = a + tail; lo = (a - hi) + tail
    z = hi*hi; hz = 0.5*z
    ps = S[0] + z*(S[1] + z*(S[2] + z*(S[3] + z*(S[4] + z*S[5]))))
    s = hi + (lo + (z*hi*ps - hz*lo))
    pc = C[0] + z*(C[1] + z*(C[2] + z*(C[3] + z*(C[4] + z*C[5]))))
    om = 1.0 - hz
    c = om + (((1.0 - om) - hz) + (z*z*pc - hi*lo))
    n = bits(t) & 3
    return [(s, c), (c, -s), (-s, -c), (-c, s)][n]
def ulperr(v, exact):
    e = mpf(exact); u = math.ulp(float(e))
    return abs((mpf(v) - e)/u)
random.seed(1)
xs = [random.uniform(-2*math.pi, 2*math.pi) for _ in range(150000)]
xs += [random.uniform(-131072, 131072) for _ in range(30000)]
xs += [k*math.pi/2 + d*math.ulp(k*math.pi/2) for k in range(-3000, 3000, 7) for d in (-2, -1, 0, 1, 2)]
worst = [0, 0, 0, 0]; diff = [0, 0]
for x in xs:
    s, c = k_(x)
    es, ec = msin(mpf(x)), mcos(mpf(x))
    gs, gc = math.sin(x), math.cos(x)
    worst[0] = max(worst[0], ulperr(s, es)); worst[1] = max(worst[1], ulperr(c, ec))
    worst[2] = max(worst[2], ulperr(gs, es)); worst[3] = max(worst[3], ulperr(gc, ec))
    diff[0] += s != gs; diff[1] += c != gc
print(len(xs), 'ours sin/cos max ulp vs exact', [float(w) for w in worst[:2]], 'glibc', [float(w) for w in worst[2:]], 'differ', diff)
