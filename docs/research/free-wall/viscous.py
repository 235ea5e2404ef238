"""Free-wall ROM (rom.py) plus ONE Reynolds-dependent ingredient, and rigid-rod band sweeps.

Ingredients (each tested on its own, each with its own recalibrated preload):
  V0  rom.py as is (inertial only)                        -- check: reproduces rom.py
  V1  laminar (plane-Poiseuille) drop 12 mu l v / g^2 in series with 1/2 rho (v/Cd)^2 in each
      tip passage; the land sees the mean of the linear viscous drop
  V2  Re-dependent channel friction f(Re) (L_ch/D_h) 1/2 rho (q/A)^2 in each exit channel
      (laminar fRe/Re for a 10 x 2.8 mm duct, Blasius 0.316 Re^-0.25; the larger of the two)
Usage: python3 viscous.py > viscous_output.txt      (numpy only, ~20-40 s)"""
import time
import numpy as np

RHO, MU, A = 1.2, 1.81e-5, 2.8e-5          # air (textbook), channel area (Table II)
LPM = 1 / 6e4
MODELS = {'A': (0.080, 2.58e-5, 0.0391, 2.22e-4, [(30, 6), (60, 10)]),
          'B': (0.100, 4.03e-5, 0.0206, 1.96e-4, [(20, 10), (60, 19)]),
          'C': (0.120, 5.80e-5, 0.0173, 1.92e-4, [(20, 10), (60, 24)]),
          'D': (0.140, 7.90e-5, 0.0163, 2.57e-4, [(30, 21), (60, 35)])}
PHI_PSI = 0.90
Q1_CAL = 40.0                               # the ONE calibration target: lift-off at 40 L/min


def fre_rect(alpha):
    """Shah & London: laminar Darcy f*Re for a rectangular duct of aspect ratio alpha <= 1."""
    return 96 * (1 - 1.3553 * alpha + 1.9467 * alpha**2 - 1.7012 * alpha**3
                 + 0.9564 * alpha**4 - 0.2537 * alpha**5)


class Wall:
    def __init__(s, visc=False, fric=False, E=1e6, t=1.0e-3, L=9e-3, w=10e-3, leak_gap=0.125e-3,
                 cd=0.62, land=1.0e-3, l_ch=0.100, preload=0.0):
        s.visc, s.fric = visc, fric
        s.E, s.t, s.L, s.w, s.leak_gap, s.cd, s.land, s.l_ch = E, t, L, w, leak_gap, cd, land, l_ch
        s.slot = A / w
        s.h = s.slot / 2
        s.preload = preload
        hc = A / w                                            # channel height (2.8 mm)
        s.dh = 2 * w * hc / (w + hc)                          # channel hydraulic diameter
        s.fre = fre_rect(min(hc, w) / max(hc, w))

    def kf(s):
        return 8 * s.E * (s.w * s.t**3 / 12) / s.L**3

    # ---- pressure drops (Pa) of one path plenum -> ambient, for flow q (m^3/s), tip gap g (m)
    def parts(s, q, g):
        v = q / (s.w * g)                                     # mean gap velocity
        dp_in = 0.5 * RHO * (v / s.cd)**2                     # inertial orifice (vena contracta)
        dp_v = 12 * MU * s.land * v / g**2 if s.visc else 0 * v   # plane Poiseuille along the land
        V = q / A
        dp_ex = 0.5 * RHO * V**2                              # exit kinetic energy (rom.py A^-2)
        if s.fric:
            Re = np.maximum(RHO * V * s.dh / MU, 1e-9)
            f = np.maximum(s.fre / Re, 0.316 * Re**-0.25)
            dp_f = f * (s.l_ch / s.dh) * 0.5 * RHO * V**2
        else:
            dp_f = 0 * V
        return dp_in, dp_v, dp_ex, dp_f

    def dp(s, q, g):
        a, b, c, d = s.parts(q, g)
        return a + b + c + d

    def flows(s, Q, y):
        """split Q between the open and closed passages at lift(s) y (array): equal plenum P."""
        y = np.asarray(y, float)
        gc, go = s.leak_gap + y, s.leak_gap + s.slot - y
        lo, hi = np.zeros_like(y), np.full_like(y, Q)         # bracket on q_o
        for _ in range(55):
            qo = 0.5 * (lo + hi)
            pos = s.dp(qo, go) - s.dp(Q - qo, gc) > 0
            hi = np.where(pos, qo, hi); lo = np.where(pos, lo, qo)
        qo = 0.5 * (lo + hi)
        return qo, Q - qo, go, gc

    def loads(s, Q, y):
        """fluid load toward the centre (N) split into its terms, plus the flows."""
        qo, qc, go, gc = s.flows(Q, y)
        _, dvo, exo, dfo = s.parts(qo, go)
        _, dvc, exc, dfc = s.parts(qc, gc)
        face = s.w * (s.L - s.land) * (exo - exc)             # Bernoulli suction, rom.py
        land_in = s.w * s.land * (exc - exo)                  # land inertial hold, rom.py
        land_visc = s.w * s.land * 0.5 * (dvc - dvo)          # V1: mean of the linear drop
        fric = s.w * s.L * (dfc - dfo)                        # V2: raised static pressure upstream
        return dict(face=face, land_in=land_in, land_visc=land_visc, fric=fric,
                    total=face + land_in + land_visc + fric, qo=qo, qc=qc, go=go, gc=gc)

    def settle(s, Q, n=400):
        """flap thrown onto the seat (y=0) at each flip, follows the net force to the first
        equilibrium in [0, h] (rom.py's rule)"""
        ys = np.linspace(0, s.h, n + 1)
        net = s.loads(Q, ys)['total'] - s.kf() * (ys + s.preload)
        if net[0] <= 0:
            return 0.0
        neg = np.nonzero(net <= 0)[0]
        if len(neg) == 0:
            return s.h
        j = neg[0]
        return ys[j - 1] + (ys[j] - ys[j - 1]) * net[j - 1] / (net[j - 1] - net[j])

    def split(s, Q):
        y = s.settle(Q)
        ld = s.loads(Q, np.array([y]))
        qo, qc = ld['qo'][0], ld['qc'][0]
        return dict(y=y, lift=y / s.h, tf=(qo**2 - qc**2) / Q**2, qc=qc / Q)


def calibrated(**kw):
    """THE calibrated constant: preload y_p so that F_fluid(40 L/min, y=0) = K_f y_p."""
    w = Wall(**kw)
    F = w.loads(Q1_CAL * LPM, np.array([0.0]))['total'][0]
    # the calibration is a lower edge only if the seat load is rising with Q there
    F2 = w.loads((Q1_CAL + 0.5) * LPM, np.array([0.0]))['total'][0]
    w.preload = F / w.kf()
    w.rising = F2 > F
    return w


# ------------------------------------------------------------------ rigid rod (rom.py's model)
def theta_s(Q, l, k):
    return RHO * Q**2 * l / (A * k)


def psi(name, Q):
    l, I, k, c, pts = MODELS[name]
    (q0, p0), (q1, p1) = pts; ql = Q / LPM
    if q0 <= ql <= q1:
        return np.radians(p0 + (p1 - p0) * (ql - q0) / (q1 - q0))
    qe, pe = (q0, p0) if ql < q0 else (q1, p1)
    return np.radians(pe) + PHI_PSI * (theta_s(Q, l, k) - theta_s(qe * LPM, l, k))


def rod_batch(names, Qs, tfs, T=20.0, dt=0.5e-3, th0=1.0):
    """vectorised RK4 of I th'' + c th' + k th = s tf rho Q^2/A l with the +-Psi(Q) relay.
    sustains = at least 2 switch flips in the last quarter (t > 0.75 T)."""
    names = list(names); Qs = np.asarray(Qs, float); tfs = np.asarray(tfs, float)
    l = np.array([MODELS[n][0] for n in names]); I = np.array([MODELS[n][1] for n in names])
    k = np.array([MODELS[n][2] for n in names]); c = np.array([MODELS[n][3] for n in names])
    ps = np.array([psi(n, q) for n, q in zip(names, Qs)])
    M = tfs * RHO * Qs**2 / A * l
    th = np.full(len(Qs), th0); om = np.zeros(len(Qs)); s = -np.ones(len(Qs))
    late = np.zeros(len(Qs), int)
    n = int(round(T / dt)); i_late = int(0.75 * n)
    acc = lambda th, om: (s * M - c * om - k * th) / I
    for i in range(n):
        k1o = acc(th, om); k1t = om
        k2o = acc(th + 0.5 * dt * k1t, om + 0.5 * dt * k1o); k2t = om + 0.5 * dt * k1o
        k3o = acc(th + 0.5 * dt * k2t, om + 0.5 * dt * k2o); k3t = om + 0.5 * dt * k2o
        k4o = acc(th + dt * k3t, om + dt * k3o); k4t = om + dt * k3o
        th = th + dt / 6 * (k1t + 2 * k2t + 2 * k3t + k4t)
        om = om + dt / 6 * (k1o + 2 * k2o + 2 * k3o + k4o)
        up = (s < 0) & (th <= -ps); dn = (s > 0) & (th >= ps)
        flip = up | dn
        s = np.where(up, 1.0, np.where(dn, -1.0, s))
        if i >= i_late:
            late += flip
    return late >= 2


def stalled_ranges(qs, ok):
    out, start, prev = [], None, None
    for q, st in zip(qs, ok):
        if not st and start is None: start = q
        if st and start is not None: out.append((int(start), int(prev))); start = None
        prev = q
    if start is not None: out.append((int(start), int(prev)))
    return out


def classify(ranges, qmax=80):
    """the stop band near 40 L/min: first stalled range that starts at or above 30 L/min"""
    for a, b in ranges:
        if a >= 30:
            return f"{a}-{b} (closed)" if b < qmax else f"{a}->=80 (open-ended)"
    return "none"


if __name__ == '__main__':
    t0 = time.time()
    QS = np.arange(20, 81)
    print("jetflex free-wall ROM + one Reynolds-dependent ingredient (viscous.py)")
    print(f"air: rho={RHO} kg/m3, mu={MU} Pa s; A={A} m2; calibration: flap lift-off at {Q1_CAL} L/min\n")

    # ---- V0 check: rom.py reproduced
    w0 = calibrated()
    print(f"V0 (rom.py, inertial only): preload = {w0.preload*1e3:.3f} mm (rom.py: 2.351 mm), "
          f"Kf = {w0.kf():.3f} N/m")
    for q in (45, 60, 80):
        sp = w0.split(q * LPM)
        print(f"   Q={q}: lift={sp['lift']:.3f} TF={sp['tf']:.3f}   (rom.py 45: 0.130/0.769, 60: 0.413/0.500, 80: 0.628/0.310)")

    # ---- diagnostics at the seat (y = 0), V1 and V2 terms
    w1 = calibrated(visc=True)
    w2 = calibrated(fric=True)
    print("\nDIAGNOSTICS AT THE SEAT (y = 0), default geometry")
    print("V1 closed tip gap g = 0.125 mm, land 1 mm: Re_g = rho v g/mu, Re_Dh = rho v 2g/mu,")
    print("   r = viscous share of the gap drop, L_e = developing length 0.011 Re_Dh 2g (vs land 1 mm)")
    print("   terms (mN, + = lift off the seat): face suction | land inertial | land viscous push; push/(face+land_in)")
    print("  Q   v_gap  Re_g  Re_Dh   r     L_e/land  qc/Q    face   land_in  land_visc  push/inertial")
    ratios = []
    for q in range(20, 81, 5):
        ld = w1.loads(q * LPM, np.array([0.0]))
        qc, gc = ld['qc'][0], ld['gc'][0]
        v = qc / (w1.w * gc)
        dpi, dpv, _, _ = w1.parts(qc, gc)
        Re_g = RHO * v * gc / MU; Re_dh = 2 * Re_g
        Le = 0.011 * Re_dh * 2 * gc
        inert = ld['face'][0] + ld['land_in'][0]
        ratios.append(ld['land_visc'][0] / inert)
        print(f"{q:3d}  {v:5.1f}  {Re_g:5.0f} {Re_dh:5.0f}  {dpv/(dpi+dpv):.3f}   {Le/w1.land:5.2f}   {qc/(q*LPM):.4f} "
              f"{ld['face'][0]*1e3:7.2f} {ld['land_in'][0]*1e3:7.2f}  {ld['land_visc'][0]*1e3:7.3f}     {ratios[-1]:.3f}")
    print(f"   push/inertial over 20-80 L/min: {max(ratios):.3f} -> {min(ratios):.3f} (both terms LIFT; ratio ~1/Q)")
    print(f"   calibrated preload V1 = {w1.preload*1e3:.3f} mm (load at 40 rising with Q: {w1.rising})")

    print("\nV2 channel friction, L_ch = 100 mm, D_h = %.2f mm, laminar fRe = %.1f" % (w2.dh * 1e3, w2.fre))
    print("   terms (mN): face suction | land inertial | friction (w L (dpf_c - dpf_o), - = hold)")
    print("  Q   Re_open Re_closed  f_open  fL/Dh    face   land_in   fric   fric/(face+land_in)")
    for q in range(20, 81, 5):
        ld = w2.loads(q * LPM, np.array([0.0]))
        Vo, Vc = ld['qo'][0] / A, ld['qc'][0] / A
        Reo, Rec = RHO * Vo * w2.dh / MU, RHO * Vc * w2.dh / MU
        fo = max(w2.fre / Reo, 0.316 * Reo**-0.25)
        inert = ld['face'][0] + ld['land_in'][0]
        print(f"{q:3d}  {Reo:6.0f}  {Rec:6.0f}    {fo:.4f}  {fo*w2.l_ch/w2.dh:.3f}  {ld['face'][0]*1e3:7.2f} "
              f"{ld['land_in'][0]*1e3:7.2f} {ld['fric'][0]*1e3:7.2f}   {ld['fric'][0]/inert:+.3f}")
    print(f"   calibrated preload V2 = {w2.preload*1e3:.3f} mm (load at 40 rising with Q: {w2.rising})")

    # ---- quasi-static lift and TF, default set
    print("\nQUASI-STATIC FLAP, default geometry (lift x = y/h, TF = (qo^2-qc^2)/Q^2)")
    print("  Q  | V0 x    TF   | V1 x    TF    qc/Q  | V2 x    TF    qc/Q")
    for q in range(20, 81, 5):
        a, b, c2 = w0.split(q * LPM), w1.split(q * LPM), w2.split(q * LPM)
        print(f"{q:3d}  | {a['lift']:.3f} {a['tf']:.3f} | {b['lift']:.3f} {b['tf']:.3f} {b['qc']:.4f} | "
              f"{c2['lift']:.3f} {c2['tf']:.3f} {c2['qc']:.4f}")

    # ---- rod bands: all variants in one vectorised batch
    cases = [('paper (TF=1)', None)]
    cases += [('V0 rom.py', w0), ('V1 viscous gap', w1), ('V2 channel friction', w2)]
    sweep = []
    for tag, kw in (('t=0.8mm', dict(t=0.8e-3)), ('t=1.2mm', dict(t=1.2e-3)),
                    ('L=7.5mm', dict(L=7.5e-3)), ('L=10.5mm', dict(L=10.5e-3))):
        for vname, vkw, wref in (('V1', dict(visc=True), w1), ('V2', dict(fric=True), w2)):
            sweep.append((f'{vname} {tag}', Wall(preload=wref.preload, **vkw, **kw)))
    allcases = cases + sweep
    names, qsb, tfb, keys = [], [], [], []
    tf_table = {}
    for label, w in allcases:
        tfq = {q: (1.0 if w is None else w.split(q * LPM)['tf']) for q in QS}
        lifts = {q: (0.0 if w is None else w.split(q * LPM)['lift']) for q in QS}
        tf_table[label] = (tfq, lifts)
        for m in MODELS:
            for q in QS:
                names.append(m); qsb.append(q * LPM); tfb.append(tfq[q]); keys.append((label, m, q))
    ok = rod_batch(names, qsb, tfb)
    res = {}
    for (label, m, q), o in zip(keys, ok):
        res.setdefault((label, m), []).append(bool(o))

    print("\nRIGID ROD, 20 s from theta0 = 1 rad, dt = 0.5 ms; sustains = >=2 flips in the last 5 s")
    print("stalled ranges (L/min, 1 L/min grid 20-80) and the stop band (first stalled range starting >= 30)")
    for label, w in allcases:
        tfq, lifts = tf_table[label]
        lo = [q for q in QS if lifts[q] > 1e-9]
        extra = '' if w is None else f"   [flap lift-off {lo[0] if lo else '>80'} L/min, preload {w.preload*1e3:.3f} mm, Kf {w.kf():.2f} N/m]"
        print(f"{label}{extra}")
        for m in MODELS:
            rr = stalled_ranges(QS, res[(label, m)])
            print(f"    {m}: stalled {rr}   band: {classify(rr)}")

    # ---- sensitivity, NOT the default set: what would it take? (each row recalibrated to 40)
    print("\nSENSITIVITY (not the default; preload recalibrated per row, so these are NOT predictions)")
    print("V1, land length l: the Q^2 seat load is face*(L-2l)/(L-l); it becomes a HOLD for l > L/2 = 4.5 mm")
    print("   l[mm]  F_seat(Q) at 20/40/60/80 L/min [mN, preload-free]   dF/dQ>0 at 40   lifted range (L/min)")
    sens = []
    for land in (1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3, 7e-3):
        w = calibrated(visc=True, land=land)
        Fs = [w.loads(q * LPM, np.array([0.0]))['total'][0] * 1e3 for q in (20, 40, 60, 80)]
        lifted = [q for q in QS if w.split(q * LPM)['lift'] > 1e-9]
        rng = stalled_ranges(QS, [not (q in lifted) for q in QS])
        print(f"   {land*1e3:.0f}     " + " ".join(f"{F:7.2f}" for F in Fs) + f"      {w.rising}        {rng}  (preload {w.preload*1e3:.3f} mm)")
        sens.append((land, w))
    print("V1, land length l, seat-load window extended to 600 L/min (preload-free seat load F(Q, y=0)")
    print("   against its calibrated value F(40)): the band could only close if F falls back below F(40)")
    qx = np.arange(20, 601, 1)
    for land in (1e-3, 4.5e-3, 5e-3, 6e-3, 7e-3, 8e-3):
        w = calibrated(visc=True, land=land)
        F = np.array([w.loads(q * LPM, np.array([0.0]))['total'][0] for q in qx])
        on = qx[F > w.preload * w.kf() * (1 + 1e-9)]
        top = on.max() if len(on) else None
        print(f"   l={land*1e3:.1f} mm: F peaks at {qx[np.argmax(F)]} L/min ({F.max()/(w.preload*w.kf()):.2f} x F(40)); "
              f"seat load above F(40) from {on.min() if len(on) else '-'} to {top if top is not None and top < 600 else '>=600'} L/min")
    print("V2, channel length L_ch: friction hold / (face + land) at the seat, 20 and 80 L/min, and lift-off")
    for lch in (0.05, 0.08, 0.10, 0.14):
        w = calibrated(fric=True, l_ch=lch)
        r = []
        for q in (20, 80):
            ld = w.loads(q * LPM, np.array([0.0]))
            r.append(ld['fric'][0] / (ld['face'][0] + ld['land_in'][0]))
        lifted = [q for q in QS if w.split(q * LPM)['lift'] > 1e-9]
        print(f"   L_ch={lch*1e3:4.0f} mm: ratio {r[0]:+.3f} (20) {r[1]:+.3f} (80); preload {w.preload*1e3:+.3f} mm; "
              f"lifted from {lifted[0] if lifted else '>80'} to {lifted[-1] if lifted else '-'}; rising at 40: {w.rising}")
    print(f"\nrun time {time.time()-t0:.1f} s")
