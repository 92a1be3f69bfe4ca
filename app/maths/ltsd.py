"""numpy twin of glsl/ltsd.glsl: the LTSD closed form over a polygon in the frame z = wo (SPEC §4):
split_form_factors (the hemisphere form factors edge by edge), ltsd_integral (a S + b E per
hemisphere), and the paper form's affine equivalent."""

from __future__ import annotations

import numpy as np

from ltsd.maths.polygon import clip_to_upper, solid_angle




def paper_to_affine(params) -> np.ndarray:
    """Map paper-form rows (alpha, amplitude, tail_scale) to affine rows (alpha, a, b).

    The paper (Algorithm 1, Eq. 21) evaluates its tail lobe as amp * (S - c E(M^-1 A)) and its
    peak lobe as amp * E(M^-1 A). A row with tail_scale c >= 0 is a tail lobe; c < 0 marks the
    peak lobe. Both are special cases of the affine a S + b E, which is what tables store.
    """
    p = np.asarray(params, dtype=np.float64).reshape(2, 3)
    out = p.copy()
    tail = p[:, 2] >= 0.0
    out[:, 1] = np.where(tail, p[:, 1], 0.0)
    out[:, 2] = np.where(tail, -p[:, 1] * p[:, 2], p[:, 1])
    return out


def _edge_term_z(a, b) -> float:
    c = np.cross(b - a, a)
    s = np.linalg.norm(c)
    return c[2] * (np.arctan2(s, np.dot(a, b)) / s) if s > 0.0 else 0.0


def split_form_factors(P_local, alpha_u, alpha_l) -> tuple[float, float]:
    """(E(M_u^-1 U), E(M_l^-1 L)) for the upper part U and mirrored lower part L of split_at_horizon,
    computed edge by edge without building the parts (the shader's form)."""
    P = np.asarray(P_local, dtype=np.float64)
    su = np.array([1.0 / alpha_u, 1.0 / alpha_u, 1.0])
    sl = np.array([1.0 / alpha_l, 1.0 / alpha_l, -1.0])
    Fu = Fl = 0.0
    X = Y = None
    n = len(P)
    for i in range(n):
        a, b = P[i], P[(i + 1) % n]
        if a[2] >= 0.0 and b[2] >= 0.0:
            Fu += _edge_term_z(a * su, b * su)
        elif a[2] < 0.0 and b[2] < 0.0:
            Fl += _edge_term_z(a * sl, b * sl)
        else:
            q = a + (a[2] / (a[2] - b[2])) * (b - a)
            q[2] = 0.0
            if a[2] >= 0.0:  # leaving the upper hemisphere
                X = q if a[2] > 0.0 else a
                Fu += _edge_term_z(a * su, X * su)
                Fl += _edge_term_z(X * sl, b * sl)
            else:  # entering it
                Y = q if b[2] > 0.0 else b
                Fl += _edge_term_z(a * sl, Y * sl)
                Fu += _edge_term_z(Y * su, b * su)
    if X is not None:
        Fu += _edge_term_z(X * su, Y * su)
        Fl += _edge_term_z(Y * sl, X * sl)
    return min(abs(Fu) / (2 * np.pi), 1.0), min(abs(Fl) / (2 * np.pi), 1.0)  # at most the hemisphere, as in GLSL


def ltsd_integral(P_local, params) -> float:
    """Closed-form approximation of integral_A p(wo, wi) dwi (SPEC §4), polygon in the wo-frame.

    params: (2, 3) affine rows for the upper (z > 0) and the mirrored lower hemisphere, (alpha,
    a, b) with integral_{A_h} ~ a S(A_h) + b E(M_h^-1 A_h); paper-form tables store the same rows
    (paper_to_affine), as the shader reads them. As in the shader, S(A_lower) = S(A) - S(A_upper)
    and the E terms come from split_form_factors.
    """
    p = np.asarray(params, dtype=np.float64).reshape(2, 3)
    P = np.asarray(P_local, dtype=np.float64)
    if len(P) < 3:
        return 0.0
    S_u = solid_angle(clip_to_upper(P))
    S_l = max(solid_angle(P) - S_u, 0.0)
    E_u, E_l = split_form_factors(P, p[0, 0], p[1, 0])
    # each hemisphere's part approximates an integral of p >= 0: clamped at 0, as in the shader
    return max(p[0, 1] * S_u + p[0, 2] * E_u, 0.0) + max(p[1, 1] * S_l + p[1, 2] * E_l, 0.0)
