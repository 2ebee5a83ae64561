#!/usr/bin/env python3
"""Analytic reference of examples/zoo/moon_landing.toml (standard library only).

Fuel-optimal soft landing (Meditch 1964; Evans, "An Introduction to Mathematical Optimal
Control Theory", sec. 4.4.2): h' = v, v' = -g + u/m, m' = -k u, 0 <= u <= umax, free tf,
min int u dt. The optimal thrust is bang-bang with one switch: free fall (u = 0) for t1,
then full thrust for tau. With a = k umax / m0 and W = 1 - a tau, the phases give in
closed form
    v(tf) = v0 - g (t1 + tau) - ln(W) / k,
    h(tf) = h1 + v1 tau - g tau^2 / 2 + (W ln W - W + 1) / (k a),
    h1 = h0 + v0 t1 - g t1^2 / 2,  v1 = v0 - g t1,
and J = umax tau. This script solves h(tf) = v(tf) = 0 for (t1, tau) by Newton's method
(finite-difference Jacobian, to machine precision) and prints the values.
Usage: python3 bench/reference/moon_landing.py
"""
import math

H0, V0, M0, G, K, UMAX = 10.0, -2.0, 1.0, 1.0, 0.5, 3.0


def ends(t1, tau):
    a = K * UMAX / M0
    w = 1.0 - a * tau
    h1 = H0 + V0 * t1 - G * t1 ** 2 / 2
    v1 = V0 - G * t1
    v = v1 - G * tau - math.log(w) / K
    h = h1 + v1 * tau - G * tau ** 2 / 2 + (w * math.log(w) - w + 1.0) / (K * a)
    return h, v


def solve(t1=2.5, tau=0.6):
    for _ in range(100):
        h, v = ends(t1, tau)
        if abs(h) + abs(v) < 1e-15:
            break
        d = 1e-7
        h1, v1 = ends(t1 + d, tau)
        h2, v2 = ends(t1, tau + d)
        a11, a12, a21, a22 = (h1 - h) / d, (h2 - h) / d, (v1 - v) / d, (v2 - v) / d
        det = a11 * a22 - a12 * a21
        t1 -= (a22 * h - a12 * v) / det
        tau -= (-a21 * h + a11 * v) / det
    return t1, tau


if __name__ == "__main__":
    t1, tau = solve()
    print(f"switch t1 = {t1:.15f}, burn tau = {tau:.15f}, tf = {t1 + tau:.15f}, J = umax tau = {UMAX * tau:.15f}")
    print("residual h(tf), v(tf) =", ends(t1, tau))
