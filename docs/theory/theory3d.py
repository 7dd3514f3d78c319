#!/usr/bin/env python3
"""Reference values for d = 3 (smooth inelastic hard spheres), the companion of
theory.py (d = 2); theory.py imports this file and stores its numbers under the
key "d3" of the JSON it writes.  `python3 theory3d.py` prints them alone.

Conventions as in theory.py, with d = 3: sigma = m = k_B = 1, T = m<v^2>/d,
T(0) = 1 (so <v^2>/2 = 3/2 per particle at t = 0), tau = binary collisions / N
(each collision counted once), Haff's law T = T0 exp(-2 zeta_tau tau),
lambda_H = 1/(sqrt(2) pi n sigma^2), packing fraction phi = pi n / 6.

What is derived here (see theory.md, section "d = 3"):
  - exact Sonine-ansatz collision integrals in d dimensions (sympy): nu/nu_M,
    zeta*, the moments M2, M4 and nu_eta*; for d = 3 they check the
    van Noije-Ernst a2, zeta* = (d+2)/(4d)(1-al^2)(1+3a2/16) and
    nu_eta* = 3/(4d)(1-al+2d/3)(1+al)(1-a2/32) (BDKS units nu0 = nT/eta0);
  - the collision-angle kernel of two velocities in d = 3 (quadrature), its
    a2 weight, and a Monte Carlo of collisions (angle, impact parameter);
  - Enskog (Carnahan-Starling g0, Garzo-Dufty 1999 viscosity) at n = 0.02, 0.1.
"""
import math

import numpy as np
import sympy as sp
from scipy.integrate import quad

ALPHA = 0.9
L_OVER_LAMBDA = 80.0
DENSITIES = (0.02, 0.1)  # sigma^-3
al_s, a2_s = sp.symbols("alpha a2", real=True)


# ---------------------------------------------------------------------------
# Exact Sonine collision integrals in d dimensions (sympy)
# ---------------------------------------------------------------------------
# Units n = sigma = v0 = 1 (T = 1/2, m = 1); f = pi^{-d/2} e^{-c^2}[1 + a2 S2(c^2)],
# S2(x) = x^2/2 - (d+2)x/2 + d(d+2)/8.  v1 = G + g/2, v2 = G - g/2 (Jacobian 1),
# sigma-hat fixed to x-hat by rotation invariance (surface |S^{d-1}| = 2 pi^{d/2}/Gamma(d/2)),
# the normal component g1 on the half line g1 > 0.
def _gint(expr, G, g, d):
    p = sp.Poly(sp.expand(expr * g[0]), *G, *g)
    two = sp.Integer(2)
    tot = 0
    for exps, c in p.terms():
        eG, eg = exps[:d], exps[d:]
        if any(k % 2 for k in eG) or any(k % 2 for k in eg[1:]):
            continue
        I = 1
        for k in eG:  # weight e^{-2x^2} over R
            I *= sp.gamma(sp.Rational(k + 1, 2)) / two ** sp.Rational(k + 1, 2)
        for k in eg[1:]:  # weight e^{-x^2/2} over R
            I *= sp.gamma(sp.Rational(k + 1, 2)) * two ** sp.Rational(k + 1, 2)
        k = eg[0]  # normal component, half line
        I *= sp.gamma(sp.Rational(k + 1, 2)) * two ** sp.Rational(k + 1, 2) / 2
        tot += c * I
    surface = 2 * sp.pi ** sp.Rational(d, 2) / sp.gamma(sp.Rational(d, 2))
    return sp.expand(surface / sp.pi ** d * tot)


def nu0_bdks(d):
    """nu0 = n T / eta0 at n = sigma = 1, T = 1/2, eta0 = (d+2)Gamma(d/2)/(8 pi^((d-1)/2)) sqrt(mT)."""
    T = sp.Rational(1, 2)
    eta0 = (d + 2) * sp.gamma(sp.Rational(d, 2)) / (8 * sp.pi ** sp.Rational(d - 1, 2)) * sp.sqrt(T)
    return sp.simplify(T / eta0)


def nu_boltzmann(d):
    """Maxwellian collision frequency per particle 2 pi^((d-1)/2)/Gamma(d/2) n sigma^(d-1) sqrt(T/m), T = 1/2."""
    return sp.simplify(2 * sp.pi ** sp.Rational(d - 1, 2) / sp.gamma(sp.Rational(d, 2)) * sp.sqrt(sp.Rational(1, 2)))


def sonine_collision_integrals(d):
    G = sp.symbols("G1:%d" % (d + 1), real=True)
    g = sp.symbols("g1:%d" % (d + 1), real=True)
    v1 = [G[i] + g[i] / 2 for i in range(d)]
    v2 = [G[i] - g[i] / 2 for i in range(d)]
    kick = (1 + al_s) / 2 * g[0]
    v1p = [v1[0] - kick] + v1[1:]
    v2p = [v2[0] + kick] + v2[1:]
    sq = lambda v: sum(x * x for x in v)
    S2 = lambda x: x ** 2 / 2 - sp.Rational(d + 2, 2) * x + sp.Rational(d * (d + 2), 8)
    h1, h2 = 1 + a2_s * S2(sq(v1)), 1 + a2_s * S2(sq(v2))
    nu0, nuM = nu0_bdks(d), nu_boltzmann(d)
    out = {"nu0_over_nuM": sp.nsimplify(sp.simplify(nu0 / nuM))}
    out["nu_over_nuM"] = sp.factor(sp.simplify(_gint(h1 * h2, G, g, d) / nuM))
    M2 = _gint(h1 * h2 * (sq(v1p) + sq(v2p) - sq(v1) - sq(v2)) / 2, G, g, d)
    M4 = _gint(h1 * h2 * (sq(v1p) ** 2 + sq(v2p) ** 2 - sq(v1) ** 2 - sq(v2) ** 2) / 2, G, g, d)
    dnT = sp.Rational(d, 2)  # d n T with n = 1, T = 1/2
    out["zeta_star"] = sp.factor(sp.simplify(-M2 / dnT / nu0))  # BDKS units (per nu0)
    out["M2"], out["M4"] = M2, M4

    # shear viscosity, trial function f_M D_ij, operator linearized about f0 = f_M (1 + a2 S2)
    def Dt(v):
        return [[v[i] * v[j] - (sq(v) / d if i == j else 0) for j in range(d)] for i in range(d)]

    con = lambda A, B: sum(A[i][j] * B[i][j] for i in range(d) for j in range(d))
    D1, D2, D1p = Dt(v1), Dt(v2), Dt(v1p)
    diff = [[D1p[i][j] - D1[i][j] for j in range(d)] for i in range(d)]
    I = _gint(h1 * con(D2, diff) + h2 * con(D1, diff), G, g, d)
    den = sp.Rational((d - 1) * (d + 2), 4)  # sum_ij int f_M D_ij D_ij = (1 - 1/d) <v^4>_M
    out["nu_eta_star"] = sp.factor(sp.simplify(-I / den / nu0))
    return out


def a2_schemes(CI, d):
    """HCS condition M4 = (d+2)(1 + a2) M2 (the v^2 and v^4 moments of the scaled equation)."""
    M2, M4 = sp.expand(CI["M2"]), sp.expand(CI["M4"])
    M20, M21 = M2.coeff(a2_s, 0), M2.coeff(a2_s, 1)
    M40, M41 = M4.coeff(a2_s, 0), M4.coeff(a2_s, 1)
    k = d + 2
    s = {"vNE": sp.factor(sp.solve(M40 + a2_s * M41 - k * M20 - k * a2_s * (M20 + M21), a2_s)[0])}
    s["alt"] = sp.factor(sp.solve((M40 + a2_s * (M41 - M40)) - k * (M20 + a2_s * M21), a2_s)[0])
    s["quadratic_poly"] = sp.expand(M4 - k * (1 + a2_s) * M2)
    return s


# ---------------------------------------------------------------------------
# closed forms (d general; the Rust module implements these)
# ---------------------------------------------------------------------------
def a2_vNE(al, d):
    return 16 * (1 - al) * (1 - 2 * al ** 2) / (9 + 24 * d - al * (41 - 8 * d) + 30 * al ** 2 * (1 - al))


def a2_alt(al, d):
    return 16 * (1 - al) * (1 - 2 * al ** 2) / (25 + 24 * d - al * (57 - 8 * d) - 2 * al ** 2 * (1 - al))


def zeta_bdks(al, a2, d):
    return (2 + d) / (4 * d) * (1 - al ** 2) * (1 + 3 * a2 / 16)


def zeta_tau(al, a2, d):
    """per binary collision in tau (Maxwellian collision rate): nu0/nu_M = 4/(d+2) times zeta_bdks."""
    return (1 - al ** 2) / d * (1 + 3 * a2 / 16)


def nu_eta(al, a2, d):
    return 3 / (4 * d) * (1 - al + 2 * d / 3) * (1 + al) * (1 - a2 / 32)


def lc_prefactor(d):
    Cd = 2 * math.sqrt(2) if d == 2 else math.pi * math.sqrt(2)
    return Cd * (2 + d) * math.gamma(d / 2) / (2 * math.pi ** ((d - 3) / 2))


def g0_cs(phi):
    return (1 - phi / 2) / (1 - phi) ** 3


def s0_cs(phi):
    """S(0) = [d(beta p)/dn]^-1 from Z_CS = (1+phi+phi^2-phi^3)/(1-phi)^3, by a central difference."""
    Z = lambda e: (1 + e + e * e - e ** 3) / (1 - e) ** 3
    h = 1e-7
    return 1.0 / (Z(phi) + phi * (Z(phi + h) - Z(phi - h)) / (2 * h))


def enskog_eta(al, a2, phi, chi, d):
    """Garzo & Dufty 1999 (d = 3), d-general form of Garzo 2005 / Garzo, Dufty & Hrenya 2007;
    BDKS units (eta0, nu0 of the dilute gas)."""
    z = chi * zeta_bdks(al, a2, d)
    ne = chi * nu_eta(al, a2, d)
    eta_k = (1 - 2 ** (d - 2) / (d + 2) * (1 + al) * (1 - 3 * al) * phi * chi) / (ne - z / 2)
    gamma = 2 ** (2 * d + 1) / (math.pi * (d + 2)) * phi ** 2 * chi * (1 + al) * (1 - a2 / 16)
    return eta_k * (1 + 2 ** (d - 1) / (d + 2) * phi * chi * (1 + al)) + d / (d + 2) * gamma, z


# ---------------------------------------------------------------------------
# collision angle of the two velocities, d = 3
# ---------------------------------------------------------------------------
def K3(phi, a2=0.0):
    """unnormalized collision-weighted density of the angle phi between v1 and v2 (d = 3):
    sin(phi) int_0^{pi/2} sin^2 u sqrt(1 - cos(phi) sin u) [1 + a2 (23/8 - 63 sin^2 u/16)] du"""
    c = math.cos(phi)
    f = lambda u: math.sin(u) ** 2 * math.sqrt(max(0.0, 1 - c * math.sin(u))) * (
        1 + a2 * (23 / 8 - 63 * math.sin(u) ** 2 / 16))
    return math.sin(phi) * quad(f, 0, math.pi / 2, epsabs=1e-13, epsrel=1e-12, limit=200)[0]


def phi_stats3(a2=0.0):
    Z = quad(lambda p: K3(p, a2), 0, math.pi, epsabs=1e-12, limit=200)[0]
    m1 = quad(lambda p: p * K3(p, a2), 0, math.pi, epsabs=1e-12, limit=200)[0] / Z
    return Z, m1


def mc_collisions3(nsamp, rng, a2=0.0):
    """MC of collisions in an uncorrelated gas, d = 3: pairs weighted by |g| (and the Sonine
    factor), sin(chi) with density 2 s on [0, 1] (flux cos(chi) dOmega)."""
    c1 = rng.normal(0, math.sqrt(0.5), (nsamp, 3))
    c2 = rng.normal(0, math.sqrt(0.5), (nsamp, 3))
    gn = np.linalg.norm(c1 - c2, axis=1)
    S2 = lambda x: x * x / 2 - 5 * x / 2 + 15 / 8
    w = gn * (1 + a2 * S2((c1 ** 2).sum(1))) * (1 + a2 * S2((c2 ** 2).sum(1)))
    sinchi = np.sqrt(rng.uniform(0, 1, nsamp))
    cosphi = (c1 * c2).sum(1) / (np.linalg.norm(c1, axis=1) * np.linalg.norm(c2, axis=1))
    phi = np.arccos(np.clip(cosphi, -1, 1))
    W = w.sum()
    mean = lambda x: (w * x).sum() / W
    wn2 = gn ** 2 * (1 - sinchi ** 2)
    return {
        "phi_mean_over_pi": mean(phi) / math.pi,
        "phi_err_over_pi": math.sqrt(mean(phi ** 2) - mean(phi) ** 2) / math.sqrt(nsamp) / math.pi,
        "b_mean_abs": 0.5 * sinchi.mean(),
        "b2_mean": (0.25 * sinchi ** 2).mean(),
        "wn2_over_4T": mean(wn2) / 2.0,  # 4T/m = 2 v0^2 = 2
    }


def section(rng, quick=False, P=print):
    """All d = 3 numbers, as a dict (stored under "d3" by theory.py)."""
    out = {}
    al, d = ALPHA, 3
    P("=" * 78)
    P("d = 3: smooth inelastic hard spheres (alpha = %.2f)" % al)
    P("=" * 78)
    CI = sonine_collision_integrals(d)
    P("  exact Sonine-ansatz collision integrals (sympy, d=3, BDKS units nu0 = nT/eta0):")
    P("    nu0/nu_M =", CI["nu0_over_nuM"], "   nu/nu_M =", CI["nu_over_nuM"])
    P("    zeta*    =", CI["zeta_star"])
    P("    nu_eta*  =", CI["nu_eta_star"])
    lin = lambda e: sp.expand(sp.series(e, a2_s, 0, 2).removeO())
    zl = sp.simplify(lin(CI["zeta_star"]) - sp.Rational(5, 12) * (1 - al_s ** 2) * (1 + 3 * a2_s / 16))
    nl = sp.simplify(lin(CI["nu_eta_star"]) - sp.Rational(1, 4) * (3 - al_s) * (1 + al_s) * (1 - a2_s / 32))
    fl = sp.simplify(lin(CI["nu_over_nuM"]) - (1 - a2_s / 16))
    assert zl == 0 and nl == 0 and fl == 0, (zl, nl, fl)
    assert CI["nu0_over_nuM"] == sp.Rational(4, 5)
    sch = a2_schemes(CI, d)
    at = lambda e: float(e.subs(al_s, sp.Rational(9, 10)))
    assert abs(at(sch["vNE"]) - a2_vNE(al, d)) < 1e-14 and abs(at(sch["alt"]) - a2_alt(al, d)) < 1e-14
    roots = sp.Poly(sch["quadratic_poly"].subs(al_s, sp.Rational(9, 10)), a2_s).nroots()
    a2q = min((float(sp.re(r)) for r in roots if abs(sp.im(r)) < 1e-12), key=abs)
    a2v, a2a = a2_vNE(al, d), a2_alt(al, d)
    out.update(a2_vNE=a2v, a2_alt=a2a, a2_quadratic=a2q)
    out["zeta0_tau"] = zeta_tau(al, 0, d)
    out["zeta0_bdks"] = zeta_bdks(al, 0, d)
    out["zeta_sonine_tau_vNE"] = zeta_tau(al, a2v, d)
    out["zeta_sonine_bdks_vNE"] = zeta_bdks(al, a2v, d)
    out["zeta_eff_per_actual_collision_vNE"] = zeta_tau(al, a2v, d) / (1 - a2v / 16)
    out["nu_over_nuM_vNE"] = 1 - a2v / 16
    P("  a2: vNE %.6f, alternative %.6f, a2^2 kept %.6f" % (a2v, a2a, a2q))
    P("  zeta per collision (tau): lowest (1-al^2)/3 = %.6f, first Sonine %.6f, per actual collision %.6f"
      % (out["zeta0_tau"], out["zeta_sonine_tau_vNE"], out["zeta_eff_per_actual_collision_vNE"]))
    P("  zeta* in BDKS units (nu0 = nT/eta0 = 4/5 nu_M): %.6f (lowest), %.6f (vNE)"
      % (out["zeta0_bdks"], out["zeta_sonine_bdks_vNE"]))

    pre = out["lc_prefactor"] = lc_prefactor(d)
    kstar = out["kstar_L80"] = pre / L_OVER_LAMBDA
    P("  L_c prefactor 5 sqrt(2) pi^(3/2)/4 = %.6f ; k* = prefactor/80 = %.6f" % (pre, kstar))
    P("  %-22s %9s %9s %9s %9s %10s" % ("variant", "zeta*_B", "nu_eta*", "eta*", "Lc/lamH", "s_perp(tau)"))
    for lab, a2 in (("lowest", 0.0), ("vNE", a2v)):
        for dens in (None,) + DENSITIES:
            phi = 0.0 if dens is None else math.pi * dens / 6
            chi = 1.0 if dens is None else g0_cs(phi)
            eta, z = enskog_eta(al, a2, phi, chi, d)
            lc = pre * math.sqrt(eta / (2 * z))
            s = 4 / (d + 2) / chi * (z - eta * kstar ** 2 / 2)
            tag = lab if dens is None else "%s_n%g" % (lab, dens)
            out["eta_star_" + tag], out["Lc_over_lambdaH_" + tag], out["s_perp_" + tag] = eta, lc, s
            P("  %-22s %9.6f %9.6f %9.6f %9.4f %10.6f" % (tag, z, chi * nu_eta(al, a2, d), eta, lc, s))
    out["s_perp_vNE_per_actual_collision"] = out["s_perp_vNE"] / (1 - a2v / 16)

    for dens in DENSITIES:
        phi = math.pi * dens / 6
        g0 = g0_cs(phi)
        lam = 1 / (math.sqrt(2) * math.pi * dens)
        L = L_OVER_LAMBDA * lam
        nuE = 4 * dens * g0 * math.sqrt(math.pi)
        tag = "n%g" % dens
        out.update({"phi_" + tag: phi, "g0_" + tag: g0, "S0_" + tag: s0_cs(phi), "lambdaH_" + tag: lam,
                    "L_" + tag: L, "N_L80_" + tag: round(dens * L ** 3), "nuE_T1_" + tag: nuE,
                    "t0_Haff_T1_" + tag: 2 / (zeta_tau(al, 0, d) * nuE),
                    "gHCS_" + tag: (1 + al) / (2 * al) * g0})
        P("  n=%g: phi=%.6f g0_CS=%.6f S(0)=%.5f lambda_H=%.4f L(80)=%.3f N=%d nu_E(T=1)=%.6f t0=%.3f"
          % (dens, phi, g0, out["S0_" + tag], lam, L, out["N_L80_" + tag], nuE, out["t0_Haff_T1_" + tag]))

    Z0, m0 = phi_stats3(0.0)
    Zh, mh = phi_stats3(a2v)
    out["phi_norm_el"] = Z0
    out["phi_mean_el_over_pi"] = m0 / math.pi
    out["phi_mean_el_deg"] = math.degrees(m0)
    out["phi_mean_HCS_over_pi"] = mh / math.pi
    out["dphi_da2_over_pi"] = (phi_stats3(0.01)[1] - m0) / 0.01 / math.pi
    # P vanishes at 0 and 180 deg (the sin(phi) Jacobian), so the table stops short of them
    out["P_phi_el_table_per_rad"] = {str(k): K3(math.radians(k)) / Z0 for k in (30, 60, 90, 120, 150)}
    P("  <phi>_el = %.6f pi = %.4f deg ; HCS %.6f pi ; Z(a2)/Z(0) = %.6f (1 - a2/16 = %.6f)"
      % (m0 / math.pi, math.degrees(m0), mh / math.pi, Zh / Z0, 1 - a2v / 16))
    P("  P_el(phi) per rad: " + ", ".join("%s:%.5f" % kv for kv in out["P_phi_el_table_per_rad"].items()))
    nmc = 400000 if quick else 4000000
    mc, mch = mc_collisions3(nmc, rng), mc_collisions3(nmc, rng, a2=a2v)
    out.update(mc_phi_mean_el_over_pi=mc["phi_mean_over_pi"], mc_phi_err_over_pi=mc["phi_err_over_pi"],
               mc_b_mean_abs=mc["b_mean_abs"], mc_b2_mean=mc["b2_mean"],
               mc_wn2_over_4T_HCS=mch["wn2_over_4T"])
    P("  MC (%d): <phi>/pi = %.5f +- %.5f, <|b|> = %.4f (1/3), <b^2> = %.5f (1/8), HCS <w^2>/(4T) = %.4f"
      " (1 + a2/4 = %.4f)" % (nmc, mc["phi_mean_over_pi"], mc["phi_err_over_pi"], mc["b_mean_abs"],
                              mc["b2_mean"], mch["wn2_over_4T"], 1 + a2v / 4))
    out["Gamma_finiteN_coefficient"] = -1.5 / math.sqrt(8 / math.pi)
    return out


if __name__ == "__main__":
    import json
    res = section(np.random.default_rng([1, 3]), quick=True)
    print(json.dumps(res, indent=1, sort_keys=True))
