"""Parametric Lyapunov functions: thesis Chapter 4, Sec. 4.3-4.4.

Model (4.7)/(4.8)/(4.36): xdot = sum_i mu_i (A_i(theta) x + B_i(theta) u + D_i w) with
A_i(theta) = A_i0 + sum_l theta_l A_il, B_i(theta) likewise (``models.uncertainty.Parametric``),
theta in the parameter box (4.17) and dtheta/dt in the rate box (4.18); V and W are their 2^L
vertex sets (4.19)-(4.20).  Lyapunov function V = x' P(theta) x, P(theta) = P0 + sum_l theta_l P_l
(4.9).

For fixed PDC gains K_j the conditions of the theorems are LMIs in (P0, P_l, gamma^2):

* Theorem 4.3 (stabilization, eq. 4.21-4.25):
      P(nu) > 0 for nu in V                                              (4.21)
      Gamma_ij(nu, w) = He((A_i(nu) + B_i(nu) K_j)' P(nu)) + (P(w) - P0),  Tuan relaxation
      of Gamma at every (nu, w) in V x W                                  (4.22)-(4.23)
      Pi_lij = He((A_il + B_il K_j)' P_l) >= 0, Tuan relaxation           (4.24)-(4.25)
  (P(w) - P0 = sum_l w_l P_l is dP/dt at the rate vertex w; the Pi conditions make the condition
  multiconvex in theta, so the vertices suffice).
* Theorem 4.5 (H-infinity, eq. 4.37-4.41): Gamma_ij = [[Lambda_ij, *], [D_i' P(nu), -gamma^2 I]]
  with Lambda_ij = He((A_i(nu) + B_i(nu) K_j)' P(nu)) + (P(w) - P0) + C_i' Q C_i; certifies
  int y'Qy <= gamma^2 int w'w from x(0) = 0 (4.32), (4.42)-(4.47).
* Theorem 4.7 (H-infinity tracking, eq. 4.67-4.72) on the augmented system (4.67) in
  x~ = (e, x_r), w~ = (w, r): A~_0i = [[A_0i, A_0i - A_r], [0, A_r]], A~_li = [[A_li, A_li], [0, 0]],
  B~ = [B; 0], D~_i = [[D_i, -D_r], [0, D_r]], Q~ = diag(Q, 0), K~_j = [K1_j, K2_j].  The printed
  Lambda of Thm 4.7 has "- (P(w) - P0)"; the proof (4.74) has "+ dP/dt", which is what is
  implemented (the minus sign is a typo: with it the rate term would have the wrong sign in
  dV/dt).

The bilinear coupling of K_j and P(theta) is broken by Algorithm 4.1/4.2 (ILMI, ``ilmi``):
gains from the fixed-Lyapunov theorem (Thm 4.1 / 4.4 / 4.6) on the parameter box shrunk by
(1 - c sigma), then the PLF conditions above on the full box, for c = 0, 1, 2, ... while
1 - c sigma > 0.  The iteration history (factor, fixed-LF status, PLF status, gamma^2, times)
is kept in ``DesignResult.extras["ilmi"]``.

Verification: every vertex LMI is checked in numpy by the LMI layer, and ``check_plf`` checks
the blended condition sum_ij mu_i mu_j Gamma_ij(theta, w) < 0 and P(theta) > 0 on a random
sample of the theta box, the rate box and the membership simplex (the multiconvexity argument
says the vertex LMIs imply it; the sample is an independent check of that argument and of the
assembly).
"""
from .conditions import (
    PLFAnalysis,
    PLFLevelCheck,
    PLFSystem,
    box_vertices,
    check_plf,
    plf_analysis,
    plf_system,
    shrink_box,
    shrunk_model,
)
from .ilmi import ILMIFailed, ilmi, plf_hinf, plf_hinf_tracking, plf_stabilize

__all__ = ["ILMIFailed", "PLFAnalysis", "PLFLevelCheck", "PLFSystem", "box_vertices", "check_plf", "ilmi",
           "plf_analysis", "plf_hinf", "plf_hinf_tracking", "plf_stabilize", "plf_system", "shrink_box",
           "shrunk_model"]
