"""The report's three grasp-matrix metrics, exactly as its code computes them.

docs/grasp-quality.md section 1. For each contact i, with r = c_i - o (o the centre of mass):

    P_i = [[1, 0, -r_y], [0, 1, r_x], [0, 0, 1]]
    G_i = Rz(theta_i)^-1 H Rz(theta_i) P_i,    H = diag(1, 1, 0),  theta_i = atan2(n_i)
    G   = [G_1^T  G_2^T]                        (3 x 6)

The report's code stacks the G_i into a 6 x 3 matrix and transposes it, hence the G_i^T
blocks. (Read literally, the doc's "[G_1^T ; G_2^T]^T" would be [G_1 G_2], whose last row is
zero and whose smallest singular value is always 0; the code's G is the one that gives the
report's numbers.) Rz commutes with H, so G_i = H P_i: the contact angles cancel out, one
singular value is always sqrt(2), and for antipodal contacts the metrics depend only on
q = |r_1|^2 + |r_2|^2: sigma = (sqrt 2, sqrt 2, sqrt q). The report also rounded Rz to three
decimals, which changes nothing for the same reason, so the exact rotation is used.
"""

from __future__ import annotations

import numpy as np

_H = np.diag([1.0, 1.0, 0.0])  # planar point contact with friction: forces only


def seed_grasp_matrix(
    contacts2d: np.ndarray, normals2d: np.ndarray, com2d: np.ndarray
) -> np.ndarray:
    """The report's grasp matrix.

    contacts2d : (2, 2) contact points (rows)
    normals2d  : (2, 2) contact normals (rows; only their angle is used, and it cancels)
    com2d      : (2,) the centre of mass the torques are taken about
    Returns (3, 6) float64. Raises ValueError for wrong shapes.
    """
    contacts = _rows(contacts2d, "contacts2d")
    normals = _rows(normals2d, "normals2d")
    com = np.asarray(com2d, dtype=np.float64).reshape(-1)
    if com.shape != (2,):
        raise ValueError(f"com2d must be (2,), got shape {np.shape(com2d)}")
    blocks = []
    for c, n in zip(contacts, normals):
        r = c - com
        p = np.array([[1.0, 0.0, -r[1]], [0.0, 1.0, r[0]], [0.0, 0.0, 1.0]])
        rot = _rz(np.arctan2(n[1], n[0]))
        blocks.append(rot.T @ _H @ rot @ p)
    return np.vstack(blocks).T


def seed_metrics(
    contacts2d: np.ndarray, normals2d: np.ndarray, com2d: np.ndarray
) -> dict[str, float]:
    """The report's Q_MSV, Q_VEW and Q_GII.

    contacts2d, normals2d : (2, 2); com2d : (2,), as for `seed_grasp_matrix`
    Returns {"seed_msv": sigma_min(G), "seed_vew": prod(sigma_i), "seed_gii": sigma_min /
    sigma_max}; all NaN when an input is not finite (G has no singular values then).
    """
    g = seed_grasp_matrix(contacts2d, normals2d, com2d)
    if not np.isfinite(g).all():
        return {"seed_msv": float("nan"), "seed_vew": float("nan"), "seed_gii": float("nan")}
    sigma = np.linalg.svd(g, compute_uv=False)
    return {
        "seed_msv": float(sigma.min()),
        "seed_vew": float(np.prod(sigma)),
        "seed_gii": float(sigma.min() / sigma.max()),
    }


def _rz(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rows(value, name: str) -> np.ndarray:
    a = np.asarray(value, dtype=np.float64)
    if a.shape != (2, 2):
        raise ValueError(f"{name} must be (2, 2), got shape {a.shape}")
    return a
