"""Geometry derived from scene-file values: unit directions, rectangle corners, Euler rotations.

Shared by the schema's validators (ltsd.scene.schema), which need the derived shapes for the
domain checks, and the scene model that keeps them."""

from __future__ import annotations

import numpy as np


def unit(v) -> np.ndarray:
    """v / |v| for a non-zero 3-vector. Scaled by its largest component first: |v| of
    [1e300, 1e300, 0] would overflow, and that of [1e-200, 0, 0] underflow to 0."""
    v = np.asarray(v, dtype=float)
    v = v / np.abs(v).max()
    return v / np.linalg.norm(v)


def length(v) -> float:
    """|v|, scaled like `unit`: accurate where the sum of squares would overflow or underflow."""
    v = np.asarray(v, dtype=float)
    m = float(np.abs(v).max())
    return m * float(np.linalg.norm(v / m)) if m > 0 else 0.0


def rect_vertices(center, size, normal, up) -> np.ndarray:
    """Rectangle corners, counter-clockwise seen from the side the unit `normal` points to;
    `up` (a unit vector) picks the direction of the second side, if not parallel to normal."""
    center, normal, up = (np.asarray(a, dtype=float) for a in (center, normal, up))
    vv = up - np.dot(up, normal) * normal
    if np.linalg.norm(vv) < 1e-6:
        vv = np.array([0.0, 0.0, 1.0]) if abs(normal[1]) > 0.9 else np.array([0.0, 1.0, 0.0])
        vv = vv - np.dot(vv, normal) * normal
    vv = vv / np.linalg.norm(vv)
    u = np.cross(vv, normal)  # (u, vv, normal) right-handed
    hu, hv = 0.5 * size[0] * u, 0.5 * size[1] * vv
    return np.array([center - hu - hv, center + hu - hv, center + hu + hv, center - hu + hv])


def euler_matrix(deg) -> np.ndarray:
    """Rotation by x, then y, then z (degrees) about the world axes."""
    rx, ry, rz = np.radians(deg)
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx
