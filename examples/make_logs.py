#!/usr/bin/env python3
"""examples/make_logs.py: writes the sample logs of examples/logs/ (the README's upload
examples use them), from known inputs, deterministically (Python 3 standard library only).

    python3 examples/make_logs.py [OUTDIR]      # default examples/logs

Every parameter is a constant below and is written into each file's header comment too.

surface.csv, surface.las (identify.surface)
    The README's identify.surface string (drill pipe 400 m 5 in x 2.8 in over collars 120 m
    8 in x 2.8 in, steel E = 210 GPa, 7800 kg/m3, distributed viscous damping 100 N s/m2,
    hook 23765 kg on 1e7 N/m and 40000 N s/m, sensor 10 m below the top) driven at the bit
    by a known periodic bit force: harmonics 1, 3 and 6 of 100 rpm with 2, 10 and 3 kN
    (phases 0, 40, 110 deg), compression positive. The sensor's dynamic force (hookload,
    kN, tension positive, the static weight removed) and acceleration (m/s2, downward
    positive) are the steady-state response of the exact bar model (thesis eq. 3.3, the
    same wave number k^2 = (rho A w^2 - i w c) / EA as the engine, DESIGN 3.1): the state
    [u, N] carried down the string by each section's exact transfer matrix, the hook
    impedance at the top and N = -F_bit at the bit. 12 s (20 periods) at 200 Hz.
    surface.las is the same record as LAS 2.0 (curves TIME s, HKLD kN, ACC m/s2).

bit-accelerometers.csv (identify.whirl, method accelerometers)
    Thesis eq. 7.1-7.2: the bit rotates at 2 Hz and its centre whirls at -6 Hz (backward)
    on a 3 mm circle; two radial accelerometers at R1 = 100 mm, 180 deg apart (ax1, ax2)
    and one tangential at the axis (ay) measure the acceleration projected on the rotating
    bit axes (eq. 7.8, 7.10), in g, with offsets 0.04, -0.03, 0.05 g, white noise 0.03 g
    and an unrelated 95 Hz vibration of 0.5 g (above the 50 Hz low-pass). 8 s at 500 Hz.

contact-sensors.csv (identify.whirl, method contact_sensors)
    The same motion (2 Hz rotation, -6 Hz whirl, 3 mm) of a 100 mm bit in a 104.5 mm hole;
    six gauges at 0, 55, 121, 178, 236, 301 deg in the bit frame give the gauge-to-wall
    distance along their ray (eq. 7.23 solved for the distance), in mm, with 0.01 mm
    noise. 4 s at 500 Hz.
"""
import cmath
import math
import os
import random
import sys

SEED = 20261217

# ---- surface log: the string and the bit force -----------------------------------------
E, RHO, C_VISC = 210e9, 7800.0, 100.0          # Pa, kg/m3, N s/m2
IN = 0.0254
SECTIONS = [(400.0, 5 * IN, 2.8 * IN), (120.0, 8 * IN, 2.8 * IN)]  # length, OD, ID (m)
HOOK_M, HOOK_K, HOOK_C = 23765.0, 1e7, 40000.0  # kg, N/m, N s/m
SENSOR_AT = 10.0                                # m below the top
RPM = 100.0
HARMONICS = [(1, 2e3, 0.0), (3, 10e3, 40.0), (6, 3e3, 110.0)]  # order, N, deg
SURF_FS, SURF_SECONDS = 200.0, 12.0

# ---- whirl logs --------------------------------------------------------------------------
ROT_HZ, WHIRL_HZ, WHIRL_R = 2.0, -6.0, 0.003    # Hz, Hz, m
R1 = 0.100                                      # accelerometer radius, m
G = 9.80665
ACC_OFFSETS_G = (0.04, -0.03, 0.05)
ACC_NOISE_G, VIB_HZ, VIB_G = 0.03, 95.0, 0.5
ACC_FS, ACC_SECONDS = 500.0, 8.0
BIT_R, HOLE_R = 0.100, 0.1045                   # m
GAUGE_DEG = (0, 55, 121, 178, 236, 301)
GAUGE_NOISE = 1e-5                              # m
CS_FS, CS_SECONDS = 500.0, 4.0


def area(od, idm):
    return math.pi / 4 * (od * od - idm * idm)


def bar_matrix(length, a, w):
    """Exact transfer matrix of a uniform damped bar for the state [u, N] (N = EA u')."""
    ea = E * a
    k = cmath.sqrt((RHO * a * w * w - 1j * w * C_VISC) / ea) if w else 0
    if w == 0:
        return [[1, length / ea], [0, 1]]
    c, s = cmath.cos(k * length), cmath.sin(k * length)
    return [[c, s / (ea * k)], [-ea * k * s, c]]


def mat_mul(p, q):
    return [[p[0][0] * q[0][0] + p[0][1] * q[1][0], p[0][0] * q[0][1] + p[0][1] * q[1][1]],
            [p[1][0] * q[0][0] + p[1][1] * q[1][0], p[1][0] * q[0][1] + p[1][1] * q[1][1]]]


def chain(w, upto):
    """Transfer matrix from the top (x = 0) to depth upto."""
    t = [[1, 0], [0, 1]]
    x = 0.0
    for length, od, idm in SECTIONS:
        piece = min(length, upto - x)
        if piece <= 0:
            break
        t = mat_mul(bar_matrix(piece, area(od, idm), w), t)
        x += piece
    return t


def sensor_response(w):
    """(acceleration, tension) at the sensor per unit compressive bit force at frequency w."""
    total = sum(s[0] for s in SECTIONS)
    z = HOOK_K + 1j * w * HOOK_C - HOOK_M * w * w  # N(0) = z u(0)
    t = chain(w, total)
    u0 = -1.0 / (t[1][0] + t[1][1] * z)            # N(L) = -F_bit with F_bit = 1
    ts = chain(w, SENSOR_AT)
    us = ts[0][0] * u0 + ts[0][1] * z * u0
    ns = ts[1][0] * u0 + ts[1][1] * z * u0
    return -w * w * us, ns


def surface_rows():
    w0 = 2 * math.pi * RPM / 60
    resp = [(sensor_response(n * w0), amp, math.radians(ph)) for n, amp, ph in HARMONICS]
    rows = []
    for i in range(int(round(SURF_SECONDS * SURF_FS))):
        t = i / SURF_FS
        acc = force = bit = 0.0
        for (n, _, _), ((ha, hf), amp, ph) in zip(HARMONICS, resp):
            e = amp * cmath.exp(1j * (n * w0 * t + ph))
            acc += (ha * e).real
            force += (hf * e).real
            bit += e.real
        rows.append((t, force / 1e3, acc, bit))
    return rows


def header(kind, lines):
    out = ["# drilldyn sample log: %s, written by examples/make_logs.py (seed %d)" % (kind, SEED)]
    return out + ["# " + ln for ln in lines]


def write_surface(outdir):
    rows = surface_rows()
    desc = ["string: dp 400 m 5 in x 2.8 in over dc 120 m 8 in x 2.8 in, E 210 GPa, 7800 kg/m3,",
            "viscous damping 100 N s/m2, hook 23765 kg / 1e7 N/m / 40000 N s/m, sensor 10 m",
            "bit force (compression +): %s at %g rpm" %
            (", ".join("order %d %g kN %g deg" % (n, a / 1e3, p) for n, a, p in HARMONICS), RPM),
            "max |bit force| %.1f N; columns t (s), hookload (kN, dynamic, tension +), acc (m/s2, down +)"
            % max(abs(r[3]) for r in rows)]
    with open(os.path.join(outdir, "surface.csv"), "w") as f:
        f.write("\n".join(header("identify.surface", desc)) + "\n")
        f.write("t,hookload,acc\n")
        for t, hk, acc, _ in rows:
            f.write("%.3f,%.6f,%.6f\n" % (t, hk, acc))
    with open(os.path.join(outdir, "surface.las"), "w") as f:
        f.write("~Version information\n VERS.   2.0 : CWLS log ASCII standard version 2.0\n"
                " WRAP.   NO  : one line per depth step\n")
        f.write("~Well information\n STRT.s  0.000 : start\n STOP.s  %.3f : stop\n"
                " STEP.s  %.3f : step\n NULL.   -999.25 : null value\n"
                " WELL.   drilldyn example : well\n" % (rows[-1][0], 1 / SURF_FS))
        f.write("~Curve information\n TIME.s   : time\n HKLD.kN  : dynamic hookload, tension +\n"
                " ACC.m/s2 : axial acceleration at the sensor, down +\n")
        f.write("~Other\n" + "\n".join(" " + ln for ln in desc) + "\n")
        f.write("~ASCII\n")
        for t, hk, acc, _ in rows:
            f.write("%.3f %.6f %.6f\n" % (t, hk, acc))
    return max(abs(r[3]) for r in rows)


def bit_motion(t):
    """Bit rotation angle and whirl centre (eq. 7.1) at time t."""
    thr = 2 * math.pi * ROT_HZ * t
    thw = 2 * math.pi * WHIRL_HZ * t + 0.3
    return thr, WHIRL_R * math.cos(thw), WHIRL_R * math.sin(thw), thw


def write_accelerometers(outdir, rng):
    w, W = 2 * math.pi * ROT_HZ, 2 * math.pi * WHIRL_HZ
    desc = ["rotation %g Hz, whirl %g Hz on a %g mm circle (eq. 7.1-7.2, 7.8, 7.10), R1 %g mm" %
            (ROT_HZ, WHIRL_HZ, WHIRL_R * 1e3, R1 * 1e3),
            "offsets %s g, noise %g g, %g Hz vibration %g g; columns time (s), ax1, ax2, ay (g)" %
            (ACC_OFFSETS_G, ACC_NOISE_G, VIB_HZ, VIB_G)]
    with open(os.path.join(outdir, "bit-accelerometers.csv"), "w") as f:
        f.write("\n".join(header("identify.whirl accelerometers", desc)) + "\n")
        f.write("time,ax1,ax2,ay\n")
        vph = rng.uniform(0, 2 * math.pi)
        for i in range(int(round(ACC_SECONDS * ACC_FS))):
            t = i / ACC_FS
            thr, _, _, thw = bit_motion(t)
            vals = []
            for rc, tc in ((R1, 0.0), (R1, math.pi), (0.0, 0.0)):
                ax = -WHIRL_R * W * W * math.cos(thw) - rc * w * w * math.cos(tc + thr)
                ay = -WHIRL_R * W * W * math.sin(thw) - rc * w * w * math.sin(tc + thr)
                vals.append((ax * math.cos(thr) + ay * math.sin(thr),
                             -ax * math.sin(thr) + ay * math.cos(thr)))
            vib = VIB_G * math.sin(2 * math.pi * VIB_HZ * t + vph)
            ax1 = vals[0][0] / G + ACC_OFFSETS_G[0] + rng.gauss(0, ACC_NOISE_G) + vib
            ax2 = vals[1][0] / G + ACC_OFFSETS_G[1] + rng.gauss(0, ACC_NOISE_G) - vib
            ay = vals[2][1] / G + ACC_OFFSETS_G[2] + rng.gauss(0, ACC_NOISE_G) + 0.5 * vib
            f.write("%.4f,%.5f,%.5f,%.5f\n" % (t, ax1, ax2, ay))


def write_contact(outdir, rng):
    desc = ["rotation %g Hz, whirl %g Hz on a %g mm circle; bit %g mm, hole %g mm (eq. 7.23)" %
            (ROT_HZ, WHIRL_HZ, WHIRL_R * 1e3, BIT_R * 1e3, HOLE_R * 1e3),
            "gauges at %s deg (columns s1..s%d, distance to the wall, mm), noise %g mm" %
            (", ".join(str(a) for a in GAUGE_DEG), len(GAUGE_DEG), GAUGE_NOISE * 1e3)]
    with open(os.path.join(outdir, "contact-sensors.csv"), "w") as f:
        f.write("\n".join(header("identify.whirl contact_sensors", desc)) + "\n")
        f.write("time," + ",".join("s%d" % (k + 1) for k in range(len(GAUGE_DEG))) + "\n")
        for i in range(int(round(CS_SECONDS * CS_FS))):
            t = i / CS_FS
            thr, bx, by, _ = bit_motion(t)
            out = []
            for deg in GAUGE_DEG:
                a = math.radians(deg) + thr
                ux, uy = math.cos(a), math.sin(a)
                bu = bx * ux + by * uy
                s = -bu + math.sqrt(bu * bu + HOLE_R * HOLE_R - WHIRL_R * WHIRL_R)
                out.append((s - BIT_R + rng.gauss(0, GAUGE_NOISE)) * 1e3)
            f.write("%.4f," % t + ",".join("%.4f" % d for d in out) + "\n")


def main():
    outdir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "logs")
    os.makedirs(outdir, exist_ok=True)
    rng = random.Random(SEED)
    peak = write_surface(outdir)
    write_accelerometers(outdir, rng)
    write_contact(outdir, rng)
    print("wrote %s (max |bit force| of surface.csv: %.1f N)" % (outdir, peak))


if __name__ == "__main__":
    main()
