#!/usr/bin/env python3
"""Linear robustness analysis of the controller's loops (docs/ROBUSTNESS.md).

Linearizes, about hover and about the pushing equilibrium, one tilt axis (pitch with x), the yaw
axis and the horizontal loop around them, for the paper's printed DOB (`dob-paper`) and the
recommended one (`dob`), at each TRUE rotor time constant and motion-capture latency, the controller
keeping the robot file's nominal 30 ms. For each loop it gives
  - the closed loop's slowest pole (largest real part; > 0: unstable), with every delay as a
    third-order Pade approximant,
  - gain and phase margins of the loop broken at the plant input (attitude: the torque; horizontal:
    the attitude reference),
  - the DOB small-gain index sup_w |Delta| |T_n + Q (1 - T_n)| (the small-gain theorem; Shim and Jo, Automatica 2009;
    < 1 is sufficient for stability),
and writes a CSV and a figure. The gains are the experiments' calibration (crates/uam-run
calibration.rs over the defaults of crates/uam-control config.rs).

    python3 scripts/robustness/margins.py [--out DIR] [--grid out/robustness/grid]

With --grid (the folder of scripts/robustness/grid.sh) the figure and table put the simulated
success rates beside the margins.
"""
import argparse
import csv
import os
import sys

import numpy as np

# ---- The controller's calibration (uam-run calibration.rs over ControllerConfig::default) and the
# ---- robot file (nominal) ----
J = {"pitch": 0.03, "yaw": 0.05}          # kg m^2 (nominal inertia diagonal)
KP_ATT = {"pitch": 6.0, "yaw": 6.0}       # 1/s (yaw: the calibration's 6)
KP_RATE = {"pitch": 20.0, "yaw": 16.0}    # 1/s (yaw: the calibration's 16)
KI_RATE = {"pitch": 5.0, "yaw": 2.0}      # 1/s^2
EPS_F, EPS_U = 0.03, 0.2                  # s, Q-filter time constants (attitude, horizontal)
A0, A1 = 1.0, 2.0                         # Q = a0 / (eps^2 s^2 + a1 eps s + a0)
KP_X, KD_X = 4.0, 4.0                     # horizontal PD (1/s^2, 1/s)
EPS_V = 0.02                              # velocity filter 1 / (eps s + 1)^2
H_POS, H_ATT = 0.01, 0.004                # loop periods (s)
G = 9.81
TAU_N = 0.03                              # robot file's rotor time constant (s)
MOCAP_HALF_FRAME = 1.0 / 240.0            # mean hold of a 120 Hz motion-capture sample (s)
POSITION_DELAY_N = 0.011                  # dob.position_delay_s (nominal age of the position)
M_C = 2.51                                # kg, the robot file's vehicle with its arm

# ---- Rational transfer functions (numerator, denominator polynomials, highest power first) ----


class TF:
    def __init__(self, num, den):
        self.num = np.atleast_1d(np.array(num, dtype=float))
        self.den = np.atleast_1d(np.array(den, dtype=float))

    def __add__(self, o):
        o = tf(o)
        return TF(np.polyadd(np.polymul(self.num, o.den), np.polymul(o.num, self.den)),
                  np.polymul(self.den, o.den))

    __radd__ = __add__

    def __neg__(self):
        return TF(-self.num, self.den)

    def __sub__(self, o):
        return self + (-tf(o))

    def __rsub__(self, o):
        return tf(o) - self

    def __mul__(self, o):
        o = tf(o)
        return TF(np.polymul(self.num, o.num), np.polymul(self.den, o.den))

    __rmul__ = __mul__

    def __truediv__(self, o):
        o = tf(o)
        return TF(np.polymul(self.num, o.den), np.polymul(self.den, o.num))

    def __rtruediv__(self, o):
        return tf(o) / self

    def __call__(self, s):
        return np.polyval(self.num, s) / np.polyval(self.den, s)


def tf(x):
    return x if isinstance(x, TF) else TF([x], [1.0])


S = TF([1.0, 0.0], [1.0])


def pade(T, order=3):
    """e^{-sT} as the Pade approximant of the given order (exact frequency response used too)."""
    if T <= 0:
        return tf(1.0)
    if order == 3:
        c = [1.0, T / 2, T * T / 10, T ** 3 / 120]
    else:
        c = [1.0, T / 2, T * T / 12]
    den = np.array(c[::-1])
    num = np.array([ci * (-1) ** i for i, ci in enumerate(c)][::-1])
    return TF(num, den)


def q_filter(eps):
    return TF([A0], [eps * eps, A1 * eps, A0])


def lag(tau):
    return tf(1.0) if tau <= 0 else TF([1.0], [tau, 1.0])


def poles_of_feedback(L):
    """Poles of 1 / (1 + L): roots of den + num (common factors at s = 0 removed)."""
    p = np.polyadd(L.den, L.num)
    p = np.trim_zeros(p, "b")  # factors s^k common to both
    return np.roots(p)


W = np.logspace(-1, 3, 4000)  # rad/s


def margins(Lw):
    """Gain margin (dB) at the first -180 deg crossing after the gain crossover, phase margin
    (deg) at the last gain crossover, from the loop's frequency response."""
    mag = np.abs(Lw)
    ph = np.unwrap(np.angle(Lw))
    pm = np.nan
    idx = np.where((mag[:-1] >= 1) & (mag[1:] < 1))[0]
    if len(idx):
        i = idx[-1]
        pm = np.degrees(ph[i]) % 360 - 180
        pm = pm if pm <= 180 else pm - 360
    gm = np.inf
    # Phase crossings of -180 (mod 360).
    k = np.floor((ph + np.pi) / (2 * np.pi))
    cross = np.where(np.diff(k) != 0)[0]
    for i in cross:
        g = -20 * np.log10(mag[i])
        if abs(g) < abs(gm):
            gm = g
    return gm, pm


def attitude_loop(axis, tau, robust, extra_delay=H_ATT / 2, k_neg=0.0):
    """Attitude channel: plant lag(tau) e^{-sT} / (J s^2 - k_neg) (k_neg: a negative stiffness, the
    push's yaw spring), P-PID outer loop, fully-actuated DOB with the nominal lag (robust) or none.
    Returns (L broken at the torque, T_att closed-loop from reference to angle, small-gain index)."""
    j, kp, kw, ki = J[axis], KP_ATT[axis], KP_RATE[axis], KI_RATE[axis]
    Q = q_filter(EPS_F)
    Ln = lag(TAU_N) if robust else tf(1.0)
    Ld = pade(extra_delay)
    P = lag(tau) * Ld / TF([j, 0.0, -k_neg], [1.0])
    pid = TF([kw, ki], [1.0, 0.0])          # K_w + K_i / s
    C_ref = j * pid * kp                    # from the reference
    C_fb = j * pid * (S + kp)               # from the angle (outer P + rate loop)
    den = 1 - Q * Ln
    K = (C_fb + Q * j * S * S) / den        # tau = C_ref/den r - K theta
    C1 = C_ref / den
    L = K * P
    T_att = (C1 * P) / (1 + L)
    # Small-gain index: nominal P_n = Ln / (J s^2) with the outer loop C_fb (no DOB), Delta = P/P_n - 1.
    s = 1j * W
    Pn = Ln(s) / (j * s * s)
    Pw = lag(tau)(s) * np.exp(-s * extra_delay) / (j * s * s - k_neg)
    Cw = C_fb(s)
    Tn = Cw * Pn / (1 + Cw * Pn)
    Qw = Q(s)
    Delta = Pw / Pn - 1
    sg = np.max(np.abs(Delta) * np.abs(Tn + Qw * (1 - Tn)))
    return L, T_att, sg


def horizontal_loop(tau, latency, robust, mu=1.0):
    """Pitch-x loop broken at the attitude reference: q_u'' = mu g theta (mu = m_c / (m_c + M): a
    structure of mass M pushed along), measured position delayed by the latency and the motion
    capture's hold, velocity filter, PD, horizontal DOB fed the commanded tilt (paper) or the
    measured tilt delayed by the nominal position delay (robust)."""
    _, T_att, _ = attitude_loop("pitch", tau, robust)
    Lm = pade(latency + MOCAP_HALF_FRAME)
    Zoh = pade(H_POS / 2)
    Qu = q_filter(EPS_U)
    Cpd = KP_X + KD_X * S / TF([EPS_V ** 2, 2 * EPS_V, 1.0], [1.0])
    X = mu * G * T_att / (S * S)            # theta_r -> q_u (true)
    Xm = X * Lm                             # -> measured
    if robust:
        # theta_r' = -(Cpd + Qu s^2) x_m / g + Qu e^{-s Dn} theta
        Dn = pade(POSITION_DELAY_N)
        L = Zoh * ((Cpd + Qu * S * S) * Xm / G - Qu * Dn * T_att)
    else:
        # theta_r' = -(Cpd + Qu s^2) x_m / (g (1 - Qu))
        L = Zoh * (Cpd + Qu * S * S) * Xm / (G * (1 - Qu))
    return L


def zeta_min(p):
    """Damping ratio of the least-damped oscillatory pole (|Im| > 0.5 rad/s); < 0: growing."""
    osc = p[np.abs(p.imag) > 0.5]
    return float(np.min(-osc.real / np.abs(osc))) if len(osc) else 1.0


def analyse(tau, latency):
    out = {}
    for name, robust in [("dob-paper", False), ("dob", True)]:
        for axis in ["pitch", "yaw"]:
            L, _, sg = attitude_loop(axis, tau, robust)
            p = poles_of_feedback(L)
            gm, pm = margins(L(1j * W))
            out[(name, f"att-{axis}")] = (max(p.real), gm, pm, sg, zeta_min(p))
        for label, mu in [("hover", 1.0), ("push-cart42", M_C / (M_C + 42.0))]:
            L = horizontal_loop(tau, latency, robust, mu)
            p = poles_of_feedback(L)
            gm, pm = margins(L(1j * W))
            out[(name, f"hor-{label}")] = (max(p.real), gm, pm, np.nan, zeta_min(p))
    return out


POINTS = [(0.02, 0.0), (0.03, 0.0), (0.04, 0.0), (0.05, 0.0), (0.06, 0.0), (0.03, 0.007),
          (0.03, 0.015), (0.03, 0.02), (0.03, 0.025), (0.04, 0.01), (0.045, 0.015), (0.06, 0.025)]


def label(tau, lat):
    t = f"{tau * 1000:g}ms"
    return f"{t}/0" if lat == 0 else f"{t}/{lat * 1000:g}ms"


def read_grid(folder):
    res = {}
    if not folder:
        return res
    for s in ["cart", "door"]:
        f = os.path.join(folder, s, "summary.csv")
        if not os.path.exists(f):
            continue
        for r in csv.DictReader(open(f)):
            res.setdefault((s, r["truth"], r["controller"]), float(r["success_rate"]))
    return res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="out/robustness")
    ap.add_argument("--grid", default="")
    ap.add_argument("--figure", default="docs/figures/robustness-margins.png")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    grid = read_grid(a.grid)
    rows = []
    for tau, lat in POINTS:
        r = analyse(tau, lat)
        for (ctrl, loop), (pmax, gm, pm, sg, z) in r.items():
            rows.append(dict(point=label(tau, lat), tau_s=tau, latency_s=lat, controller=ctrl,
                             loop=loop, max_pole_real=pmax, gain_margin_db=gm,
                             phase_margin_deg=pm, small_gain=sg, zeta_min=z))
    with open(os.path.join(a.out, "margins.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)

    # Markdown table: per point and controller, the loops' phase margin / slowest pole, and the
    # simulated success.
    loops = ["att-pitch", "att-yaw", "hor-hover", "hor-push-cart42"]
    print("| point | controller | " + " | ".join(f"{l}: PM deg, least damping" for l in loops)
          + " | att-pitch small-gain | cart success | door success |")
    print("|---|---|" + "---|" * (len(loops) + 3))
    for tau, lat in POINTS:
        p = label(tau, lat)
        for ctrl in ["dob-paper", "dob"]:
            cells = []
            for l in loops:
                r = next(x for x in rows if x["point"] == p and x["controller"] == ctrl
                         and x["loop"] == l)
                st = "" if r["max_pole_real"] < 0 else " **unstable**"
                cells.append(f"{r['phase_margin_deg']:.0f}, {r['zeta_min']:+.2f}{st}")
            sg = next(x for x in rows if x["point"] == p and x["controller"] == ctrl
                      and x["loop"] == "att-pitch")["small_gain"]
            sc = grid.get(("cart", p, ctrl))
            sd = grid.get(("door", p, ctrl))
            fmt = lambda v: "-" if v is None else f"{100 * v:.0f} %"
            print(f"| {p} | {ctrl} | " + " | ".join(cells) + f" | {sg:.2f} | {fmt(sc)} | {fmt(sd)} |")

    # Figure: phase margin of the attitude and horizontal loops against the true rotor time
    # constant (latency 0) and against the latency (30 ms rotors), with the simulated success.
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), sharex="col")
    taus = np.linspace(0.015, 0.07, 23)
    lats = np.linspace(0.0, 0.035, 15)
    styles = {"dob-paper": ("tab:red", "--"), "dob": ("tab:blue", "-")}
    def z(L):
        return zeta_min(poles_of_feedback(L))

    for ctrl, robust in [("dob-paper", False), ("dob", True)]:
        c, ls = styles[ctrl]
        z_att = [z(attitude_loop("pitch", t, robust)[0]) for t in taus]
        z_yaw = [z(attitude_loop("yaw", t, robust)[0]) for t in taus]
        z_h = [z(horizontal_loop(t, 0.0, robust)) for t in taus]
        axes[0][0].plot(taus * 1000, z_att, color=c, ls=ls, label=f"{ctrl}: attitude (pitch)")
        axes[0][0].plot(taus * 1000, z_yaw, color=c, ls=ls, alpha=0.4, lw=3,
                        label=f"{ctrl}: attitude (yaw)")
        axes[0][0].plot(taus * 1000, z_h, color=c, ls=":", label=f"{ctrl}: horizontal")
        z_hl = [z(horizontal_loop(0.03, l, robust)) for l in lats]
        z_al = [z(attitude_loop("pitch", 0.03, robust)[0]) for l in lats]
        axes[0][1].plot(lats * 1000, z_hl, color=c, ls=":", label=f"{ctrl}: horizontal")
        axes[0][1].plot(lats * 1000, z_al, color=c, ls=ls, label=f"{ctrl}: attitude (pitch)")
    for ax in axes[0]:
        ax.axhline(0, color="k", lw=0.8)
        ax.set_ylabel("least damping ratio of the linearized loop")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    axes[0][0].set_title("true rotor time constant (latency 0; nominal 30 ms)")
    axes[0][1].set_title("motion-capture latency (rotors 30 ms)")
    for s, mk in [("cart", "o"), ("door", "s")]:
        for ctrl in ["pid", "dob-paper", "dob"]:
            c = styles.get(ctrl, ("tab:green", "-"))[0]
            xs, ys = [], []
            for tau, lat in POINTS:
                if lat == 0 and (s, label(tau, lat), ctrl) in grid:
                    xs.append(tau * 1000)
                    ys.append(100 * grid[(s, label(tau, lat), ctrl)])
            lw = 5 if ctrl == "pid" else 1.5
            if xs:
                axes[1][0].plot(xs, ys, marker=mk, color=c, lw=lw, alpha=0.8, label=f"{ctrl} {s}")
            xs, ys = [], []
            for tau, lat in POINTS:
                if tau == 0.03 and (s, label(tau, lat), ctrl) in grid:
                    xs.append(lat * 1000)
                    ys.append(100 * grid[(s, label(tau, lat), ctrl)])
            if xs:
                axes[1][1].plot(xs, ys, marker=mk, color=c, lw=lw, alpha=0.8, label=f"{ctrl} {s}")
    for ax in axes[1]:
        ax.set_ylabel("simulated success [% of seeds]")
        ax.set_ylim(-5, 105)
        ax.axhline(95, color="0.6", lw=0.8, ls="--")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[1][0].set_xlabel("true rotor time constant [ms]")
    axes[1][1].set_xlabel("motion-capture latency [ms]")
    fig.tight_layout()
    os.makedirs(os.path.dirname(a.figure), exist_ok=True)
    fig.savefig(a.figure, dpi=110)
    print(f"\nwrote {a.out}/margins.csv and {a.figure}", file=sys.stderr)


if __name__ == "__main__":
    main()
