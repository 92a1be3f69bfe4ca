"""`ltsd fit-ltc`: fit the GGX LTC tables (SPEC §5) — this project's own fit.

What is fitted. For every node (roughness r, cos theta_v) of a uniform grid in (r, sqrt(1 -
cos theta_v)), the normalised lobe p(l) = f_r(v, l) cos theta_l / A on the upper hemisphere H
(GGX, alpha = r^2, Smith height-correlated G2, F = 1; v = (sin theta_v, 0, cos theta_v)) is
approximated by an LTC restricted to H and renormalised there, q(l) = D_M(l) [l_z > 0] / h(M).
M = R_y(phi) [[m00, 0, m02], [0, m11, 0], [0, 0, 1]] (the matrix form of Heitz et al. 2016: the
entries the x-z plane symmetry allows, in a frame rotated by phi about y). phi starts at the
lobe's mean direction and is fitted too.

Metric: a symmetric relative (chi-square type) distance between the lobes,
    err(M) = integral_H (q - p)^2 / (q + p) dl,
estimated with multiple importance sampling (balance heuristic) from three fixed sample sets:
GGX visible normals, the current LTC (cosine samples pushed through M) and uniform directions on
H. Unlike the L3 norm of the LTC paper, which only sees the peak, this weights every direction
by its own magnitude, which is what the relative error of polygon integrals anywhere on the
hemisphere asks for (see the fit report for the measured effect).
Optimizer: Nelder-Mead (scipy) on (log m00, log m11, m02, phi), walking the grid from rough to
smooth and, per roughness, from normal to grazing incidence, warm-starting each node from its
neighbour. Normal incidence is fitted isotropic (m00 = m11, m02 = phi = 0).
Per node also A = integral_H f_r cos, B = integral_H f_r cos (1 - v.h)^5 (Schlick split) by a
deterministic VNDF-space quadrature (ltsd.maths.ltc.directional_moments).
Deterministic: fixed point sets, no random state.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ltsd import __version__
from ltsd.errors import UserError
from ltsd.maths import brdf as B
from ltsd.maths import ltc as L
from ltsd.reference import ggx_cubature as C
from ltsd.maths import tables as T

GENERATOR = "ltsd.fit_tables.fit_ltc"
GENERATOR_VERSION = 1

FULL = dict(size=64, n_samples=1024, xatol=1e-4, fatol=1e-8, maxiter=2000, restart_maxiter=400)
# --quick: the same fit on an 8 x 8 grid, whose nodes are nodes of the 64 x 64 grid (7 | 63)
QUICK = dict(FULL, size=8)


def fibonacci_points(n):
    """n points of the Fibonacci lattice on [0,1)^2 (deterministic, well spread)."""
    i = np.arange(n)
    return np.stack([(i + 0.5) / n, np.mod(i * 0.6180339887498949, 1.0)], -1)


METRICS = ("hellinger", "l3")


def _unpack(x, iso):
    """(m00, m11, m02, phi) of fit parameters x = (log m00, log m11, m02, phi); iso: (log m, ...)."""
    if iso:
        m = np.exp(x[0])
        return m, m, 0.0, 0.0
    return np.exp(x[0]), np.exp(x[1]), x[2], x[3]


def m_of(x, iso=False):
    """M = R_y(phi) K from fit parameters x (_unpack)."""
    m00, m11, m02, phi = _unpack(x, iso)
    K = np.array([[m00, 0.0, m02], [0.0, m11, 0.0], [0.0, 0.0, 1.0]])
    c, s = np.cos(phi), np.sin(phi)
    R = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return R @ K


def minv_of(x, iso=False):
    """M^-1 = K^-1 R_y(phi)^T in closed form (no general 3x3 inverse)."""
    m00, m11, m02, phi = _unpack(x, iso)
    Ki = np.array([[1.0 / m00, 0.0, -m02 / m00], [0.0, 1.0 / m11, 0.0], [0.0, 0.0, 1.0]])
    c, s = np.cos(phi), np.sin(phi)
    Rt = np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
    return Ki @ Rt


class Node:
    """The fitting problem at one grid node; everything that does not depend on M is cached."""

    def __init__(self, cos_theta_v, roughness, n_samples, metric="hellinger"):
        if metric not in METRICS:
            raise ValueError(f"metric must be one of {METRICS}")
        self.c = max(float(cos_theta_v), B.COS_MIN)
        self.r = float(roughness)
        self.alpha = a = float(B.ggx_alpha(roughness))
        self.a2 = a * a
        self.v = B.view_vector(self.c)
        self.A, self.B, self.mean = C.directional_moments(self.c, roughness)
        self.lam_v = float(B.ggx_lambda(self.c, a))
        self.g1 = 1.0 / (1.0 + self.lam_v)
        self.metric = metric
        u = fibonacci_points(n_samples)
        self.n = n_samples
        lb, _ = B.sample_vndf(u, self.v, a)
        z = u[:, 0]  # uniform directions on H
        s = np.sqrt(np.maximum(0.0, 1.0 - z * z))
        lu = np.stack([s * np.cos(2 * np.pi * u[:, 1]), s * np.sin(2 * np.pi * u[:, 1]), z], -1)
        fixed = np.concatenate([lb, lu])
        keep = fixed[:, 2] > 0  # below the horizon both p and q vanish: no error to measure
        self.fixed = fixed[keep]
        self.fixed_p, pdfv = self.p_and_pdf(self.fixed)
        self.fixed_sqrt_p = np.sqrt(self.fixed_p)
        self.fixed_pdf = pdfv + 1.0 / (2 * np.pi)
        r = np.sqrt(u[:, 0])
        self.cos_samples = np.stack([r * np.cos(2 * np.pi * u[:, 1]), r * np.sin(2 * np.pi * u[:, 1]),
                                     np.sqrt(np.maximum(0.0, 1.0 - u[:, 0]))], -1)

    def p_and_pdf(self, l):
        """(p(l) = f_r cos / A, VNDF pdf(l)) for unit l (k, 3) with l_z > 0; lean, no checks."""
        h = l + self.v
        hz = h[:, 2]
        hh = np.einsum("ij,ij->i", h, h)
        k = hh - (1.0 - self.a2) * hz * hz  # = h_x^2 + h_y^2 + a^2 h_z^2 (unnormalised h)
        D = self.a2 * hh * hh / (np.pi * np.maximum(k * k, 1e-300))
        lz = l[:, 2]
        s2 = np.maximum(1.0 - lz * lz, 0.0)
        lam = self.a2 * s2 / (2.0 * lz * (np.sqrt(lz * lz + self.a2 * s2) + lz))
        g2 = 1.0 / (1.0 + self.lam_v + lam)
        return D * g2 / (4.0 * self.c * self.A), self.g1 * D / (4.0 * self.c)

    def _terms(self, q, p, sqrt_p=None):
        if self.metric == "l3":
            return np.abs(q - p) ** 3
        d = np.sqrt(q) - (np.sqrt(p) if sqrt_p is None else sqrt_p)
        return d * d

    def error(self, x, iso=False):
        """MIS estimate (balance heuristic; VNDF, uniform-on-H and LTC samples) of the metric."""
        Minv = minv_of(x, iso)
        M = m_of(x, iso)
        det = Minv[0, 0] * Minv[2, 2] - Minv[0, 2] * Minv[2, 0]  # x Minv[1,1] > 0
        kdens = abs(det) * Minv[1, 1] / np.pi
        a, c = Minv[0, 0], Minv[2, 0]
        hshare = 0.5 * (1.0 + np.sign(det) * a / np.hypot(a, c))
        if not np.isfinite(hshare) or hshare <= 1e-6:
            return 1e30
        # fixed samples (all above the horizon)
        y = self.fixed @ Minv.T
        n2 = np.einsum("ij,ij->i", y, y)
        dq = np.maximum(y[:, 2], 0.0) * kdens / (n2 * n2)
        total = np.sum(self._terms(dq / hshare, self.fixed_p, self.fixed_sqrt_p) / (self.fixed_pdf + dq))
        # LTC samples: only those above the horizon carry error
        lq = self.cos_samples @ M.T
        lq = lq[lq[:, 2] > 0]
        if len(lq):
            lq /= np.sqrt(np.einsum("ij,ij->i", lq, lq))[:, None]
            pq, pdfq = self.p_and_pdf(lq)
            y = lq @ Minv.T
            n2 = np.einsum("ij,ij->i", y, y)
            dq = np.maximum(y[:, 2], 0.0) * kdens / (n2 * n2)
            total += np.sum(self._terms(dq / hshare, pq) / (pdfq + 1.0 / (2 * np.pi) + dq))
        return float(total / self.n)


def fit_node(node, x0, iso, settings):
    """Nelder-Mead from x0 -> (x (4,), error, evaluations)."""
    from scipy.optimize import minimize

    opts = dict(xatol=settings["xatol"], fatol=settings["fatol"], maxiter=settings["maxiter"])
    if iso:
        res = minimize(lambda y: node.error(y, iso=True), x0[:1], method="Nelder-Mead", options=opts)
        return np.array([res.x[0], res.x[0], 0.0, 0.0]), float(res.fun), int(res.nfev)
    simplex = x0 + np.vstack([np.zeros(4), np.diag([0.1, 0.1, 0.05, 0.05])])
    res = minimize(node.error, x0, method="Nelder-Mead", options=dict(opts, initial_simplex=simplex))
    return res.x, float(res.fun), int(res.nfev)


def grid_axes(size):
    """Roughness nodes i/(n-1) and sqrt(1 - cos theta_v) nodes j/(n-1) -> (roughness, cos)."""
    r = np.linspace(0.0, 1.0, size)
    s = np.linspace(0.0, 1.0, size)
    return r, 1.0 - s * s


def initial_guess(node):
    """Isotropic lobe of the GGX width, turned toward the lobe's mean direction."""
    phi = float(np.arctan2(node.mean[0], node.mean[2]))
    la = np.log(node.alpha)
    return np.array([la, la, 0.0, phi])


def fit_table(size=64, settings=None, metric="hellinger", progress=True):
    """Fit the whole grid -> (arrays, info). Deterministic.

    Walk: roughness from 1 down to 0; per roughness, cos theta_v from 1 (isotropic fit, started
    from the rougher row's, rescaled by the alpha ratio) down to 0, each node started from the
    better (lower metric) of its two fitted neighbours: the previous incidence angle on this row
    and the same angle on the rougher row (rescaled by the alpha ratio)."""
    from tqdm import tqdm

    settings = dict(FULL if settings is None else settings)
    r_axis, c_axis = grid_axes(size)
    minv = np.zeros((size, size, 4))  # [i roughness, j sqrt(1 - cos)]
    amp = np.zeros((size, size, 2))
    err = np.zeros((size, size))
    xs = np.zeros((size, size, 4))
    nfev = 0
    t0 = time.time()
    bar = tqdm(total=size * size, desc="fit-ltc", unit="node", disable=not progress, smoothing=0.05)
    for i in reversed(range(size)):  # rough -> smooth
        for j in range(size):  # normal -> grazing incidence
            node = Node(c_axis[j], r_axis[i], settings["n_samples"], metric)
            cands = []
            if i < size - 1:
                shift = np.log(node.alpha / float(B.ggx_alpha(r_axis[i + 1])))
                cands.append(xs[i + 1, j] + np.array([shift, shift, 0.0, 0.0]))
            if j > 0:
                cands.append(xs[i, j - 1].copy())
                # toward grazing the lobe narrows across the plane of incidence ~ cos theta_v
                cands.append(xs[i, j - 1] + np.array([0.0, np.log(node.c / max(c_axis[j - 1], B.COS_MIN)), 0.0, 0.0]))
            if not cands:
                cands.append(initial_guess(node))
            iso = j == 0
            x0 = min(cands, key=lambda x: node.error(x, iso=iso))
            if j > 0 and x0[3] == 0.0 and x0[2] == 0.0:  # leaving the isotropic node: turn toward the mean
                x0 = x0.copy()
                x0[3] = initial_guess(node)[3]
            x, e, k = fit_node(node, x0, iso, settings)
            x2, e2, k2 = fit_node(node, x, iso, dict(settings, maxiter=settings["restart_maxiter"]))  # NM can stall
            if e2 < e:
                x, e = x2, e2
            nfev += k + k2 + len(cands)
            xs[i, j] = x
            minv[i, j] = L.minv_params_of(minv_of(x, iso))
            amp[i, j] = (node.A, node.B)
            err[i, j] = e
            bar.update(1)
    bar.close()
    info = dict(seconds=time.time() - t0, nfev=nfev)
    return dict(roughness=r_axis, cos_theta_v=c_axis, minv=minv, amp=amp, fit_error=err, fit_x=xs), info


def build_table(arrays, info, size, settings, metric):
    """(arrays, meta) of the table file."""
    err = arrays["fit_error"]
    out = dict(roughness=arrays["roughness"], s=np.linspace(0.0, 1.0, size), minv=arrays["minv"],
               amp=arrays["amp"], fit_error=err, fit_x=arrays["fit_x"])
    meta = dict(
        kind=T.LTC_KIND,
        generator=GENERATOR, generator_version=GENERATOR_VERSION, package_version=__version__,
        created_utc=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        grid=dict(
            axes=["roughness", "s = sqrt(1 - cos_theta_v)"], shape=[size, size],
            roughness=[0.0, 1.0], s=[0.0, 1.0], spacing="uniform in both; texel-centre bilinear, clamped",
            alpha="max(roughness^2, %g)" % B.GGX_ALPHA_MIN, cos_min=B.COS_MIN,
            texture="x = roughness (width), y = s (height)"),
        parameterization=dict(
            minv="(a, b, c, d): M^-1 = [[a, 0, b], [0, 1, 0], [c, 0, d]] (normalised: entry (1,1) = 1)",
            amp="(A, B): A = integral_H f_r cos (F = 1), B = integral_H f_r cos (1 - v.h)^5",
            closed_form="integral_P f_r cos F ~ (F0 A + (1 - F0) B) E(M^-1 clip_H(P)) / h, "
                        "h = E(M^-1 H) = (1 + sign(det) a / sqrt(a^2 + c^2)) / 2",
            frame="tangent frame, normal +z, view (sin theta_v, 0, cos theta_v)",
            brdf="GGX, Smith height-correlated G2 = 1/(1 + Lambda(v) + Lambda(l)), F = 1",
            fit_matrix="M = R_y(phi) [[m00, 0, m02], [0, m11, 0], [0, 0, 1]]; fit_x = (log m00, log m11, m02, phi)"),
        fit=dict(
            metric=metric + (" distance integral_H (sqrt(q) - sqrt(p))^2, p = f_r cos / A, q = D_M [z>0] / h"
                             if metric == "hellinger" else " integral_H |q - p|^3"),
            estimator="MIS balance heuristic over VNDF, uniform-on-H and LTC samples (Fibonacci lattice, %d each)"
                      % settings["n_samples"],
            optimizer="Nelder-Mead (scipy), xatol=%g, fatol=%g, maxiter=%d, one restart (maxiter %d)"
                      % (settings["xatol"], settings["fatol"], settings["maxiter"], settings["restart_maxiter"]),
            walk="roughness 1 -> 0; per roughness cos theta_v 1 -> 0; start = best of fitted neighbours",
            normal_incidence="isotropic (m00 = m11, m02 = phi = 0)",
            moments="A, B: VNDF-space quadrature, 128 midpoints in u2 x 800 Gauss-Legendre nodes in -log(1 - u1)",
            settings=settings, seconds=round(info["seconds"], 1), evaluations=info["nfev"]),
        errors=dict(
            fit_metric_max=float(err.max()), fit_metric_median=float(np.median(err)),
            fit_metric_median_roughness_ge_0_2_cos_ge_0_1=float(np.median(
                err[np.ix_(arrays["roughness"] >= 0.2, arrays["cos_theta_v"] >= 0.1)])),
            validation="fit_tables/reports/ltc_ggx.md (polygon integrals and albedo vs brute force)"),
    )
    return out, meta


def run(args) -> int:
    settings = dict(QUICK if args.quick else FULL)
    size = args.size if args.size is not None else settings["size"]
    if size < 2:
        raise UserError(f"--size must be at least 2, got {size}")
    settings["size"] = size
    out = Path(args.output) if args.output else (Path("ltc_ggx_quick.npz") if args.quick else T.ltc_table_path())
    arrays, info = fit_table(size, settings, metric=args.metric, progress=not args.no_progress)
    tab, meta = build_table(arrays, info, size, settings, args.metric)
    out.parent.mkdir(parents=True, exist_ok=True)
    T.save_table(out, tab, meta)
    print(f"fit-ltc: {size}x{size} nodes in {info['seconds']:.1f} s ({info['nfev']} metric evaluations); "
          f"fit metric median {meta['errors']['fit_metric_median']:.2e}, max {meta['errors']['fit_metric_max']:.2e}; "
          f"wrote {out}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "fit-ltc", help="fit the GGX LTC tables (surface shading of polygonal lights)",
        description="Fit the GGX LTC tables over (roughness, sqrt(1 - cos theta_v)). Deterministic. "
                    "Metric: Hellinger distance between the normalised f_r cos lobe and the LTC restricted to "
                    "the upper hemisphere (MIS estimate); optimizer: Nelder-Mead walking the grid from rough to "
                    "smooth and normal to grazing, warm-started from neighbours.")
    p.add_argument("--size", type=int, default=None, help="grid size per axis (default 64; 8 with --quick)")
    p.add_argument("--quick", action="store_true",
                   help="the same fit on an 8x8 grid (nodes shared with the 64x64 grid); default output ./ltc_ggx_quick.npz")
    p.add_argument("-o", "--output", default=None, help="output file (default: the shipped app/data/ltc_ggx.npz)")
    p.add_argument("--metric", choices=METRICS, default="hellinger", help="fit metric (default hellinger)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
