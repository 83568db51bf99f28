#!/usr/bin/env python3
"""Reproduces the constants of core/include/core/simd_math.h (needs mpmath).

- pi/2 split into three 33-bit parts and a 53-bit tail (Cody-Waite reduction for sin/cos);
- the atan polynomial: atan(t) = t + t^3 P(t^2) on |t| <= tan(pi/8), P of degree 10 from a
  Chebyshev fit at 60 digits, and its relative error with the coefficients rounded to double;
- k pi/4 (k = 0..4) as hi + lo for the octant of atan2.
Prints C++ hex-float literals; the header's values must match them.
"""
import mpmath as mp

mp.mp.dps = 80


def top_bits(v, bits):
    e = mp.floor(mp.log(v, 2))
    scale = mp.mpf(2) ** (bits - 1 - e)
    return mp.floor(v * scale) / scale


def main():
    half_pi = mp.pi / 2
    rest = half_pi
    for name in ("kPio2_1", "kPio2_2", "kPio2_3"):
        part = top_bits(rest, 33)
        rest -= part
        print(f"{name} = {float(part).hex()}")
    print(f"kPio2_3t = {float(rest).hex()}")
    print(f"kTwoOverPi = {float(2 / mp.pi).hex()}")

    mp.mp.dps = 60
    tan_pi8 = mp.tan(mp.pi / 8)
    s_max = tan_pi8 ** 2

    def g(s):
        if s == 0:
            return mp.mpf(-1) / 3
        r = mp.sqrt(s)
        return (mp.atan(r) - r) / (s * r)

    coefficients, _ = mp.chebyfit(g, [0, s_max], 11, error=True)
    ascending = [float(c) for c in reversed(coefficients)]
    for k, c in enumerate(ascending):
        print(f"p{k} = {c.hex()}")
    worst = mp.mpf(0)
    for i in range(1, 4001):
        t = tan_pi8 * i / 4000
        p = mp.mpf(0)
        for c in reversed(ascending):
            p = p * t * t + mp.mpf(c)
        worst = max(worst, abs((t + t ** 3 * p) - mp.atan(t)) / mp.atan(t))
    print(f"atan polynomial: worst relative error {mp.nstr(worst, 3)} on |t| <= tan(pi/8)")
    print(f"kTanPi8 = {float(tan_pi8).hex()}")
    for k in range(1, 5):
        v = k * mp.pi / 4
        hi = mp.mpf(float(v))
        print(f"q{k}_hi = {float(hi).hex()}, q{k}_lo = {float(v - hi).hex()}")


if __name__ == "__main__":
    main()
