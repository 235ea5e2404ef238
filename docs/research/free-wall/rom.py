"""Free-wall reduced-order model (quasi-static flap + 3-path flow split) and rigid-rod sweeps.
Usage: python3 rom.py   -> prints tables used in model.md, writes band_chart.png"""
import numpy as np
RHO, A = 1.2, 2.8e-5
LPM = 1/6e4
MODELS = {'A': (0.080, 2.58e-5, 0.0391, 2.22e-4, [(30, 6), (60, 10)]),
          'B': (0.100, 4.03e-5, 0.0206, 1.96e-4, [(20, 10), (60, 19)]),
          'C': (0.120, 5.80e-5, 0.0173, 1.92e-4, [(20, 10), (60, 24)]),
          'D': (0.140, 7.90e-5, 0.0163, 2.57e-4, [(30, 21), (60, 35)])}
PHI_PSI = 0.90

class Wall:
    def __init__(s, E=1e6, t=1.0e-3, L=9e-3, w=10e-3, gap=None, leak_gap=0.125e-3,
                 leak_ratio=0.0, cd=0.62, land=1.0e-3, preload=None):
        s.E, s.t, s.L, s.w, s.leak_gap, s.leak_ratio, s.cd, s.land = E, t, L, w, leak_gap, leak_ratio, cd, land
        s.gap = A/w if gap is None else gap          # tip slot: latched open passage = one channel
        s.preload = PRELOAD if preload is None else preload
    def kf(s):                                       # uniform-load cantilever: F_total / tip deflection
        return 8*s.E*(s.w*s.t**3/12)/s.L**3
    def tip_deflection_uniform(s, p):
        return p*s.w*s.L**4/(8*s.E*(s.w*s.t**3/12))
    def flows(s, Q, y):
        ae = lambda a: 0.0 if a <= 0 else (1/(s.cd*a)**2 + 1/A**2)**-0.5
        ac, ao = s.w*(s.leak_gap+y), s.w*(s.leak_gap+s.gap-y)
        ec, eo, el = ae(ac), ae(ao), s.cd*s.leak_ratio*A
        tot = ec+eo+el
        qo, qc = Q*eo/tot, Q*ec/tot
        return qo, qc, Q-qo-qc, ao, ac
    def fluid_force(s, Q, y):                        # toward the centre (lifting), N
        qo, qc, _, ao, ac = s.flows(Q, y)
        face = s.w*(s.L-s.land)*0.5*RHO*((qo/A)**2-(qc/A)**2)
        vo = qo/(s.cd*ao) if ao > 0 else 0.0
        vc = qc/(s.cd*ac) if ac > 0 else 0.0
        land = s.w*s.land*0.5*RHO*(vo**2-vc**2)
        return face+land
    def net(s, Q, y):
        return s.fluid_force(Q, y) - s.kf()*(y+s.preload)
    def settle(s, Q, y=0.0, n=400):
        """quasi-static: from lift y follow the net force to the first equilibrium"""
        h = s.gap/2; dy = h/n
        if s.net(Q, y) > 0:
            while y < h and s.net(Q, min(y+dy, h)) > 0: y = min(y+dy, h)
            if y < h: y = bisect(lambda z: s.net(Q, z), y, y+dy)
        else:
            while y > 0 and s.net(Q, max(y-dy, 0)) < 0: y = max(y-dy, 0)
            if y > 0: y = bisect(lambda z: s.net(Q, z), y-dy, y)
        return y
    def split(s, Q, y=0.0):
        y = s.settle(Q, y); qo, qc, ql, _, _ = s.flows(Q, y)
        return dict(y=y, lift=y/(s.gap/2), qo=qo, qc=qc, ql=ql, tf=(qo**2-qc**2)/Q**2)
    def natural_freq(s, rho_s=1150.0):
        return 1.875**2/(2*np.pi)*np.sqrt(s.E*s.t**2/(12*rho_s*s.L**4))

def bisect(f, a, b, it=60):
    fa = f(a)
    for _ in range(it):
        m = 0.5*(a+b); fm = f(m)
        if (fm > 0) == (fa > 0): a, fa = m, fm
        else: b = m
    return 0.5*(a+b)

def calibrate_preload(Q1_lpm=40.0, **kw):
    """THE calibrated constant: flap preload (seat interference) so that lift-off is at Q1."""
    w = Wall(preload=0.0, **kw); Q = Q1_lpm*LPM
    return w.fluid_force(Q, 0.0)/w.kf()

def theta_s(Q, l, k): return RHO*Q**2*l/(A*k)
def psi(name, Q):
    l, I, k, c, pts = MODELS[name]
    (q0, p0), (q1, p1) = pts; ql = Q/LPM
    if q0 <= ql <= q1: return np.radians(p0+(p1-p0)*(ql-q0)/(q1-q0))
    qe, pe = (q0, p0) if ql < q0 else (q1, p1)
    return np.radians(pe) + PHI_PSI*(theta_s(Q, l, k)-theta_s(qe*LPM, l, k))

def simulate(name, Q, tf, T=5.0, dt=0.5e-3, th0=1.0, psi_mode='law'):
    """rigid rod, RK4; relay thrust s*tf*rho Q^2/A*l; returns (sustained, amp_last_s, freq)"""
    l, I, k, c, _ = MODELS[name]
    F = tf*RHO*Q**2/A
    ps = psi(name, Q)
    if psi_mode == 'actual':   # Psi's thrust-equilibrium term follows the actual thrust
        ps += PHI_PSI*(tf-1.0)*theta_s(Q, l, k)
        ps = max(ps, 0.0)
    s = -1.0 if th0 > 0 else 1.0
    th, om = th0, 0.0
    f = lambda th, om: (s*F*l - c*om - k*th)/I
    n = int(T/dt); hist = np.empty(n); cross = []
    for i in range(n):
        k1t, k1o = om, f(th, om)
        k2t, k2o = om+0.5*dt*k1o, f(th+0.5*dt*k1t, om+0.5*dt*k1o)
        k3t, k3o = om+0.5*dt*k2o, f(th+0.5*dt*k2t, om+0.5*dt*k2o)
        k4t, k4o = om+dt*k3o, f(th+dt*k3t, om+dt*k3o)
        thn = th+dt/6*(k1t+2*k2t+2*k3t+k4t); om += dt/6*(k1o+2*k2o+2*k3o+k4o)
        if s < 0 and thn <= -ps and thn < 0: s = 1.0; cross.append(i*dt)
        elif s > 0 and thn >= ps and thn > 0: s = -1.0; cross.append(i*dt)
        th = thn; hist[i] = th
    last = hist[-int(1.0/dt):]
    amp = 0.5*(last.max()-last.min())
    late = [t for t in cross if t > T-1.0]
    sustained = amp >= ps and len(late) >= 2
    freq = (len(late)/2)/1.0 if sustained else 0.0
    return sustained, amp, freq

def bands(flags, qs):
    out, start = [], None
    for q, st in zip(qs, flags):
        if not st and start is None: start = q
        if st and start is not None: out.append((start, prev)); start = None
        prev = q
    if start is not None: out.append((start, prev))
    return out

PRELOAD = calibrate_preload(40.0)

if __name__ == '__main__':
    import sys
    w = Wall()
    h = w.gap/2
    print(f"Kf={w.kf():.3f} N/m  h={h*1e3:.2f} mm  preload={PRELOAD*1e3:.3f} mm  f1={w.natural_freq():.1f} Hz")
    print(f"tip deflection at 100 Pa: {w.tip_deflection_uniform(100)*1e3:.3f} mm")
    qs = np.arange(20, 81)
    print("\nquasi-static split (default wall)")
    print(" Q   lift   tf    qo/Q  qc/Q  ql/Q  F_net[N]")
    tfs = {}
    for ql in qs:
        sp = w.split(ql*LPM); tfs[ql] = sp['tf']
        if ql % 5 == 0:
            print(f"{ql:3d} {sp['lift']:.3f} {sp['tf']:.3f} {sp['qo']/(ql*LPM):.3f} {sp['qc']/(ql*LPM):.3f} {sp['ql']/(ql*LPM):.3f} {sp['tf']*RHO*(ql*LPM)**2/A:.4f}")
    for thr in (0.25, 0.5):
        on = [q for q in qs if w.split(q*LPM)['lift'] >= thr]
        print(f"lift >= {thr}: {('%d-%d L/min' % (on[0], on[-1])) if on else 'none'} (scan 20-80)")
    res = {}
    for mode in ('law', 'actual'):
        print(f"\nrod sweeps, Psi mode = {mode}")
        for name in MODELS:
            for label, tfun in (('paper (stiff)', lambda q: 1.0), ('free wall', lambda q: tfs[q])):
                fl = [simulate(name, q*LPM, tfun(q), psi_mode=mode)[0] for q in qs]
                res[(mode, name, label)] = fl
                print(f"  {name} {label:14s} stalled: {bands(fl, qs)}")
    print("\nModel B band vs thickness t (L=9 mm) and free length L (t=1 mm); preload fixed")
    rows = []
    for t in (0.6e-3, 0.8e-3, 1.0e-3, 1.2e-3, 1.4e-3, 1.6e-3):
        rows.append(('t', t, Wall(t=t)))
    for L in (6e-3, 7.5e-3, 9e-3, 10.5e-3, 12e-3):
        rows.append(('L', L, Wall(L=L)))
    sweep = []
    for kind, v, ww in rows:
        lo = [q for q in qs if ww.split(q*LPM)['lift'] > 1e-9]
        c5 = [q for q in qs if ww.split(q*LPM)['lift'] >= 0.5]
        fl = [simulate('B', q*LPM, ww.split(q*LPM)['tf'])[0] for q in qs]
        sweep.append((kind, v, lo[0] if lo else None, (c5[0], c5[-1]) if c5 else None, bands(fl, qs), ww.natural_freq()))
        print(f"  {kind}={v*1e3:.1f} mm  lift-off {lo[0] if lo else '>80'}  lift>=0.5 {sweep[-1][3]}  rod-B stalled {sweep[-1][4]}  f1={ww.natural_freq():.0f} Hz")
    import matplotlib; matplotlib.use('Agg'); import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for i, (kind, v, lo, c5, bl, f1) in enumerate(sweep):
        j = 0 if kind == 't' else 1
        for b in bl: ax[j].plot([v*1e3]*2, b, 'r-', lw=6, solid_capstyle='butt')
        if lo: ax[j].plot(v*1e3, lo, 'k^')
        if c5: ax[j].plot([v*1e3]*2, c5, 'b-', lw=2)
    for j, lab in enumerate(('flap thickness t [mm] (L = 9 mm)', 'free length L [mm] (t = 1 mm)')):
        ax[j].set_xlabel(lab); ax[j].set_ylabel('Q [L/min]'); ax[j].set_ylim(20, 80)
        ax[j].axhspan(40, 50, color='0.85', zorder=0)
    ax[0].set_title('Model B: red = rod stalls, blue = lift>=0.5, ^ = lift-off\n(grey = paper 40-50 L/min)', fontsize=9)
    fig.tight_layout(); fig.savefig('band_chart.png', dpi=110)
