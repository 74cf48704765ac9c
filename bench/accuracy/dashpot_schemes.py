#!/usr/bin/env python3
"""Rebound restitution of one clamped Hertz impact under candidate dashpot schemes.

The dimensionless impact of engine/restitution.cc (m* = 1, (4/3) E* sqrt(R*) = 1,
v0 = 1: F = max(0, d^1.5 + c0 sqrt(1.5) d^0.25 v), v the closing rate), with c0
solved for each input e by RK4, is stepped by velocity Verlet at dt = t_c / N
from 8 contact phases; the worst |e_dt / e - 1| per scheme is printed:

  A  explicit: the dashpot sees the half-step velocity (the engine today)
  B  the half-step velocity plus dt/2 of the last step's acceleration
  C  implicit for the pair alone: v_end = (v_half - dt/2 F_el) / (1 + dt eta / 2)
  S  Strang split: the dashpot as an exact exponential decay over each half kick
  P  sub-cycled (engine/impact_cycle.h, the engine's scheme): the mean force of
     the pair's own motion over the half-step span, RK4 in 80 dt / t_c
     sub-steps, from the contact's own overlap (the positions' estimate plus
     the offset it keeps) and, when first seen touching, from the touch

Usage: python3 bench/accuracy/dashpot_schemes.py
"""
import math

T_C = 2.9432 * 1.25**0.4  # undamped Hertz duration in these units


def force(c0, d, v):
    return max(0.0, d**1.5 + c0 * math.sqrt(1.5) * d**0.25 * v) if d > 0 else 0.0


def rk4_step(c0, d, v, h):
    accel = lambda d, v: -force(c0, d, v)
    k1x, k1v = v, accel(d, v)
    k2x = v + 0.5 * h * k1v
    k2v = accel(d + 0.5 * h * k1x, k2x)
    k3x = v + 0.5 * h * k2v
    k3v = accel(d + 0.5 * h * k2x, k3x)
    k4x = v + h * k3v
    k4v = accel(d + h * k3x, k4x)
    return d + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x), v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)


def exact_restitution(c0, h=2e-4):
    d, v, first = 0.0, 1.0, True
    while True:
        nd, nv = rk4_step(c0, d, v, h)
        if nd <= 0 and not first:
            return -nv
        d, v, first = nd, nv, False


def solve_prefactor(e):
    lo, hi = 0.0, 1.0
    while exact_restitution(hi) > e:
        hi *= 2
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if exact_restitution(mid) > e else (lo, mid)
    return 0.5 * (lo + hi)


def verlet(c0, dt, phase, scheme):
    d, v, f = -phase * dt, 1.0, 0.0
    for n in range(100000):
        v_half = v - 0.5 * dt * f
        d += dt * v_half
        f = 0.0
        if d > 0:
            elastic, eta = d**1.5, c0 * math.sqrt(1.5) * d**0.25
            seen = {"A": v_half,
                    "B": v_half - 0.5 * dt * f_last if n else v_half,
                    "C": (v_half - 0.5 * dt * elastic) / (1 + 0.5 * dt * eta)}[scheme]
            f = max(0.0, elastic + eta * seen)
        f_last = f
        v = v_half - 0.5 * dt * f
        if d < 0 and n > 2 and v < 0:
            return -v


def split(c0, dt, phase):
    d, v, h = -phase * dt, 1.0, 0.5 * dt

    def half(d, v, damping_first):
        if d <= 0:
            return v
        elastic, eta = d**1.5, c0 * math.sqrt(1.5) * d**0.25
        if damping_first:  # the damping may not pull: its kick at most the elastic one
            return v + min(v * (math.exp(-eta * h) - 1), h * elastic) - h * elastic
        v -= h * elastic
        return v + min(v * (math.exp(-eta * h) - 1), h * elastic)

    for n in range(100000):
        v = half(d, v, True)
        d += dt * v
        v = half(d, v, False)
        if d < 0 and n > 2 and v < 0:
            return -v


def sub_cycled(c0, dt, phase):
    substeps = min(64, max(4, math.ceil(80 * dt / T_C)))
    d, v, offset = -phase * dt, 1.0, None  # d at t_n, v at t_n - dt/2
    for n in range(100000):
        f = 0.0
        if d > 0:
            if offset is None:  # touched at t_n - d/v: from there to t_n + dt/2
                span = min(1.5 * dt, 0.5 * dt + d / v)
                x, u = d - v * (span - 0.5 * dt), v
            else:
                span, x, u = dt, d - 0.5 * v * dt + offset, v
            for _ in range(substeps):
                x, u = rk4_step(c0, x, u, span / substeps)
            f = (v - u) / dt
            offset = x - (d + 0.5 * dt * u)
        else:
            offset = None
        v -= dt * f
        d += dt * v
        if d < 0 and n > 2 and v < 0:
            return -v


def main():
    print("worst |e_dt/e - 1| over 8 contact phases, % (dt = t_c/10 | t_c/20)")
    print(f"{'e':>7} {'c0':>6}" + "".join(f"{s + '10':>7}{s + '20':>7}" for s in "ABCSP"))
    for e in [0.05, 0.0799, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9]:
        c0 = solve_prefactor(e)
        row = f"{e:7.4f} {c0:6.3f}"
        for scheme in "ABCSP":
            for steps in (10, 20):
                dt = T_C / steps
                runs = [split(c0, dt, p / 8) if scheme == "S" else
                        sub_cycled(c0, dt, p / 8) if scheme == "P" else verlet(c0, dt, p / 8, scheme)
                        for p in range(8)]
                row += f"{100 * max(abs(x / e - 1) for x in runs):7.1f}"
        print(row)


if __name__ == "__main__":
    main()
