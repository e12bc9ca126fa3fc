"""Grasp-quality metrics for two-finger grasps in 3-D (docs/grasp-quality.md section 2).

Contact i at p_i with unit INWARD normal n_i (the direction its finger pushes), tangents t_i,
b_i, friction coefficient mu, torques about the object's centre c scaled by lambda = 1 / rho
(rho a characteristic length of the object), so that every wrench is unitless.

- Force closure is Nguyen's two-contact test: the closing line lies in both friction cones.
  The batch functions score (K, 2, 3) candidates at once and are pure array arithmetic.
- The grasp matrix is the soft-finger one: with hard point contacts two fingers can never
  resist a moment about the line through them, so G would always have rank 5 (sigma_min = 0).
- Ferrari-Canny epsilon uses the same soft-finger model. Two point contacts with friction
  produce wrenches that all have zero moment about the closing line, so their hull is a flat
  5-D slab in 6-D and the largest ball inside it always has radius 0. The planar alternative
  (fx, fy, tau_z) would need a plane, and the inputs carry none that is invariant under rigid
  motions (the table normal is not an input). So each contact also gets torsional friction
  |tau_n| <= gamma f_n about its normal, gamma = mu * contact_radius (metres; a pad pressed
  uniformly over a disc of radius a has an effective radius 2a/3, so the default 5 mm is a
  7.5 mm pad). Only this moment about the closing line is bounded by gamma, so for grasps
  well inside the cones epsilon is set by it: an antipodal pair gets exactly
  lambda mu contact_radius / sqrt(1 + mu^2). Near the cone boundary the friction margin
  takes over and epsilon falls to 0.

Degenerate grasps (coincident contacts, zero normals) are "not closing": closure angle pi,
no friction score, epsilon 0, without warnings or exceptions; so are non-finite rows of the
batch functions, while the single-grasp functions raise ValueError on non-finite input (a
NaN there is an upstream bug, and NaN is not JSON).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from topgrasp.algorithms.columns import column_max, column_min

FRICTION_LEVELS = (0.2, 0.4, 0.6, 0.8, 1.0, 1.2)  # graspnetAPI's sweep
DEFAULT_EDGES = 8  # friction-cone edges per contact (customary)
CONTACT_RADIUS = 0.005  # m, effective torsional-friction radius of a finger pad

_EPS_LEN = 1e-9  # m: contacts closer than a nanometre are one point
_EPS_UNIT = 1e-12  # a normal shorter than this is no normal
_EPS_REL = 1e-6  # fraction of the grasp width below which a tangent reference is noise


# ---------------------------------------------------------------------------------------
# Batch closure tests: (..., 2, 3) in, (...) out.


def closure_angles(contacts: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Nguyen's closure angle of each candidate.

    contacts : (K, 2, 3) or (2, 3) contact points
    normals  : same shape, inward normals (need not be unit; only their direction is used)
    Returns (K,) float64 radians in [0, pi] (a numpy scalar for one (2, 3) grasp): the
    larger of angle(n_1, p_2 - p_1) and angle(n_2, p_1 - p_2). The grasp closes for mu when
    this is <= atan(mu). Coincident contacts, zero normals and non-finite rows give pi.
    """
    p = _pairs(contacts, "contacts")
    n = _pairs(normals, "normals")
    if p.shape != n.shape:
        raise ValueError(f"contacts {p.shape} and normals {n.shape} differ in shape")
    finite = np.isfinite(p).all(axis=(-2, -1)) & np.isfinite(n).all(axis=(-2, -1))
    if not finite.all():  # zero the bad rows, so that inf - inf cannot warn below
        p = np.where(finite[..., None, None], p, 0.0)
        n = np.where(finite[..., None, None], n, 0.0)
    d = p[..., 1, :] - p[..., 0, :]
    n1, n2 = n[..., 0, :], n[..., 1, :]
    # |n_2 x (p_1 - p_2)| = |n_2 x d|, so one cross-norm routine serves both contacts.
    angle = np.maximum(
        np.arctan2(_cross_norm(n1, d), _dot(n1, d)), np.arctan2(_cross_norm(n2, d), -_dot(n2, d))
    )
    bad = (
        ~finite
        | (_dot(d, d) <= _EPS_LEN**2)
        | (_dot(n1, n1) <= _EPS_UNIT**2)
        | (_dot(n2, n2) <= _EPS_UNIT**2)
    )
    return np.where(bad, np.pi, angle)[()]


def force_closure(contacts: np.ndarray, normals: np.ndarray, mu: float) -> np.ndarray:
    """Nguyen's two-contact force-closure test.

    contacts, normals : (K, 2, 3) or (2, 3), as for `closure_angles`; mu : friction coefficient
    Returns (K,) bool: closure angle <= atan(mu). Always False for mu = 0: without friction
    two contacts cannot resist a push across the closing line, even when exactly antipodal.
    """
    return _closes(closure_angles(contacts, normals), _mu(mu))[()]


def closure_margin(contacts: np.ndarray, normals: np.ndarray, mu: float) -> np.ndarray:
    """How far inside the friction cones the closing line is.

    contacts, normals : (K, 2, 3) or (2, 3); mu : friction coefficient
    Returns (K,) float64 radians: atan(mu) - closure angle (positive = closes with margin;
    degenerate grasps get atan(mu) - pi).
    """
    return (np.arctan(_mu(mu)) - closure_angles(contacts, normals))[()]


def friction_score(contacts: np.ndarray, normals: np.ndarray, mus=FRICTION_LEVELS) -> np.ndarray:
    """GraspNet-style score: the least friction at which the grasp closes.

    contacts, normals : (K, 2, 3) or (2, 3); mus : (L,) friction levels (sorted here)
    Returns (K,) float64: the smallest mu in `mus` for which `force_closure` holds, np.inf
    when it holds for none (lower is better, as in graspnetAPI's evaluation).
    """
    levels = np.sort(np.asarray(mus, dtype=np.float64).reshape(-1))
    if levels.size == 0 or not np.isfinite(levels).all() or (levels < 0).any():
        raise ValueError(f"mus must be finite, non-negative and non-empty, got {mus!r}")
    return _score(closure_angles(contacts, normals), levels)[()]


def _closes(angle, mu: float) -> np.ndarray:
    return (np.asarray(angle) <= np.arctan(mu)) & (mu > 0.0)


def _score(angle, levels: np.ndarray) -> np.ndarray:
    closes = (np.asarray(angle)[..., None] <= np.arctan(levels)) & (levels > 0.0)
    first = np.argmax(closes, axis=-1)  # levels are sorted: the first True is the least mu
    return np.where(closes.any(axis=-1), levels[first], np.inf)


# ---------------------------------------------------------------------------------------
# Single-grasp metrics.


def soft_finger_grasp_matrix(
    contacts: np.ndarray, normals: np.ndarray, center: np.ndarray, torque_scale: float
) -> np.ndarray:
    """The soft-finger grasp matrix of two contacts.

    contacts : (2, 3); normals : (2, 3) inward (normalised here); center : (3,) torque
    origin; torque_scale : lambda = 1 / rho, 1/m
    Returns (6, 8) float64: columns 4i .. 4i+3 are contact i's
        G_i = [[R_i, 0], [lambda S(p_i - c) R_i, n_i]],   R_i = [n_i t_i b_i],
    mapping (normal force, two tangential forces, torsional moment) to the object wrench
    (force; lambda * torque). The torsion column is NOT multiplied by lambda: the torsional
    input is taken in the same scaled units as the torque rows (moment / rho), so the map
    from it to the object's scaled torque is plain n_i. Scaling it by lambda again would count
    rho twice and, for small objects (lambda ~ 10-30 /m), let that one column set sigma_max.
    The tangents are chosen from the geometry (see `_tangent_frames`), so G itself turns with
    the scene; its singular values would not depend on them anyway. A contact with a zero
    normal transmits nothing: its four columns are zero. Raises ValueError for wrong shapes,
    non-finite values or a torque_scale that is not positive.
    """
    p, n_raw, c = _grasp(contacts, normals, center)
    lam = _torque_scale(torque_scale)
    return _soft_finger_matrix(p, c, lam, *_contact_frames(p, n_raw, c))


def _soft_finger_matrix(
    p: np.ndarray,
    c: np.ndarray,
    lam: float,
    n: np.ndarray,
    valid: np.ndarray,
    t: np.ndarray,
    b: np.ndarray,
) -> np.ndarray:
    """`soft_finger_grasp_matrix` of checked inputs and their `_contact_frames`."""
    g = np.zeros((6, 8))
    for i in range(2):
        if not valid[i]:
            continue
        rot = np.column_stack([n[i], t[i], b[i]])
        g[:3, 4 * i : 4 * i + 3] = rot
        g[3:, 4 * i : 4 * i + 3] = lam * cross(p[i] - c, rot.T).T  # S(r) R, column-wise
        g[3:, 4 * i + 3] = n[i]
    return g


def svd_metrics(g: np.ndarray) -> dict[str, float]:
    """Singular-value grasp metrics.

    g : (6, N) grasp matrix (any 2-D matrix)
    Returns {"msv": sigma_min, "vew": prod(sigma_i), "gii": sigma_min / sigma_max} as
    Python floats. VEW is the plain product of the singular values (= sqrt(det(G G^T)) for a
    wide G), not Dex-Net's k * sqrt(prod sigma_i). gii is 0 for an all-zero G.
    """
    g = np.asarray(g, dtype=np.float64)
    if g.ndim != 2 or g.size == 0:
        raise ValueError(f"g must be a non-empty 2-D matrix, got shape {g.shape}")
    if not np.isfinite(g).all():
        raise ValueError("g has non-finite entries")
    sigma = np.linalg.svd(g, compute_uv=False)
    smin, smax = float(sigma.min()), float(sigma.max())
    return {"msv": smin, "vew": float(np.prod(sigma)), "gii": smin / smax if smax > 0.0 else 0.0}


def ferrari_canny_l1(
    contacts: np.ndarray,
    normals: np.ndarray,
    center: np.ndarray,
    mu: float,
    torque_scale: float,
    edges: int = DEFAULT_EDGES,
    *,
    contact_radius: float = CONTACT_RADIUS,
) -> float:
    """Ferrari-Canny epsilon (L1) of a two-finger soft-contact grasp.

    contacts : (2, 3); normals : (2, 3) inward; center : (3,); mu : friction coefficient;
    torque_scale : lambda, 1/m; edges : m friction-cone edges per contact;
    contact_radius : m, torsional friction gamma = mu * contact_radius
    Returns the radius of the largest origin-centred ball inside the convex hull of the
    4m primitive wrenches, a Python float >= 0. Each contact contributes its m unit cone
    edges f_j = (n + mu (cos a_j t + sin a_j b)) / sqrt(1 + mu^2), each paired with the two
    extreme torsions +-gamma (n . f_j) (torsional friction needs the normal force that
    carries it), as w = [f_j; lambda ((p - c) x f_j +- gamma (n . f_j) n)].
    The linearised cone is inscribed in the true one, so its size depends on where the edges
    sit. The first edge of each contact points where the closing line leans away from the
    normal, which makes the linearised closure test agree with `force_closure` exactly and
    the result invariant under rigid motions. A grasp that fails `force_closure` returns 0.0
    outright, so torsion alone never makes epsilon positive where the closure key says no;
    one that passes is > 0 (up to the boundary, where it tends to 0). Qhull degeneracies
    (e.g. contact_radius = 0: the flat hull of two hard contacts) return 0.0.
    """
    p, n_raw, c = _grasp(contacts, normals, center)
    mu, lam = _mu(mu), _torque_scale(torque_scale)
    _check_cones(edges, contact_radius)
    if not force_closure(p, n_raw, mu):
        return 0.0
    n, _, t, b = _contact_frames(p, n_raw, c)
    return _ferrari_canny(p, c, mu, lam, n, t, b, edges, contact_radius)


def _check_cones(edges, contact_radius) -> None:
    if not isinstance(edges, (int, np.integer)) or edges < 3:
        raise ValueError(f"edges must be an integer >= 3, got {edges!r}")
    if not np.isfinite(contact_radius) or contact_radius < 0:
        raise ValueError(f"contact_radius must be finite and >= 0, got {contact_radius!r}")


def _ferrari_canny(
    p: np.ndarray,
    c: np.ndarray,
    mu: float,
    lam: float,
    n: np.ndarray,
    t: np.ndarray,
    b: np.ndarray,
    edges: int,
    contact_radius: float,
) -> float:
    """`ferrari_canny_l1` of checked inputs in force closure, with their `_contact_frames`."""
    a = 2.0 * np.pi * np.arange(edges) / edges
    gamma = mu * contact_radius
    wrenches = []
    for i in range(2):
        f = n[i] + mu * (np.cos(a)[:, None] * t[i] + np.sin(a)[:, None] * b[i])
        f /= np.sqrt(1.0 + mu * mu)
        torque = cross(p[i] - c, f)
        torsion = gamma * (f @ n[i])[:, None] * n[i]
        wrenches.append(np.hstack([f, lam * (torque + torsion)]))
        wrenches.append(np.hstack([f, lam * (torque - torsion)]))
    points = np.vstack(wrenches)
    # Qhull without its pre-merging of nearly coplanar facets ("Q0") builds this 6-D hull in
    # a quarter of the time (0.2 ms, not 0.75 ms); on the 748 hulls of 78 scans (mOSD and
    # the failure-mode suite) epsilon stays within 1.5e-13 of the merged hull's, none failed.
    # Where a hull needs merging Qhull raises a precision error, and it is built again with
    # merging (scipy's default, "Qx" in 6-D).
    for options in ("Q0", None):
        try:
            hull = ConvexHull(points, qhull_options=options)
            break
        except QhullError:
            continue
    else:
        return 0.0
    # equations rows are [unit outward normal, offset], with normal . x + offset <= 0 inside:
    # -offset is the origin's distance to each facet (negative when it lies outside).
    return float(max(0.0, -hull.equations[:, -1].max()))


def grasp_metrics(
    contacts: np.ndarray,
    normals: np.ndarray,
    center: np.ndarray,
    mu: float,
    torque_scale: float,
    *,
    edges: int = DEFAULT_EDGES,
    contact_radius: float = CONTACT_RADIUS,
) -> dict[str, float | None]:
    """All metrics of one grasp, ready for JSON.

    contacts : (2, 3); normals : (2, 3) inward; center : (3,); mu; torque_scale : lambda;
    edges, contact_radius : as for `ferrari_canny_l1`
    Returns Python floats: "force_closure" (1.0 / 0.0), "closure_margin_deg",
    "friction_score" (the least mu of FRICTION_LEVELS that closes, or None when none does:
    the caller writes JSON null), "msv", "vew", "gii" (soft-finger grasp matrix) and
    "epsilon". Raises ValueError for wrong shapes or non-finite inputs.
    """
    p, n, c = _grasp(contacts, normals, center)
    mu, lam = _mu(mu), _torque_scale(torque_scale)
    _check_cones(edges, contact_radius)
    angle = closure_angles(p, n)
    closes = bool(_closes(angle, mu))
    score = float(_score(angle, np.asarray(FRICTION_LEVELS)))
    out: dict[str, float | None] = {
        "force_closure": 1.0 if closes else 0.0,
        "closure_margin_deg": float(np.degrees(np.arctan(mu) - angle)),
        "friction_score": score if np.isfinite(score) else None,
    }
    # What soft_finger_grasp_matrix and ferrari_canny_l1 would each check and derive again
    # (the closure test, unit normals, tangent frames), computed once: per grasp, that
    # Python-level overhead is about as costly as the epsilon hull itself.
    frames = _contact_frames(p, n, c)
    out.update(svd_metrics(_soft_finger_matrix(p, c, lam, *frames)))
    unit, _, t, b = frames
    out["epsilon"] = (
        _ferrari_canny(p, c, mu, lam, unit, t, b, edges, contact_radius) if closes else 0.0
    )
    return out


# ---------------------------------------------------------------------------------------


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", u, v)


def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """u x v over the last axis of (..., 3) arrays: the same numbers as np.cross."""
    # Components by hand: np.cross costs ~10 us a call, far more than the arithmetic.
    return np.stack(
        [
            u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1],
            u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2],
            u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0],
        ],
        axis=-1,
    )


def _cross_norm(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    # |u x v| without stacking the cross product: the batch functions spend their time here.
    # With atan2(|u x v|, u . v) the angle stays accurate near 0 and pi (arccos of a cosine
    # does not) and needs no normalisation, so no division by a zero length.
    x = u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1]
    y = u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2]
    z = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    return np.sqrt(x * x + y * y + z * z)


def _contact_frames(p: np.ndarray, n_raw: np.ndarray, c: np.ndarray):
    """Unit normals (2, 3), which contacts have one (2,) bool, and tangents t, b (2, 3)."""
    n, valid = _unit_normals(n_raw)
    t, b = _tangent_frames(p, n, c)
    return n, valid, t, b


def _tangent_frames(p: np.ndarray, n: np.ndarray, c: np.ndarray):
    """Orthonormal tangents (t_i, b_i) of both contacts, chosen from the geometry.

    p : (2, 3); n : (2, 3) unit or zero rows; c : (3,)
    Returns t, b : (2, 3) with [n_i t_i b_i] right-handed. t_i is, in order of preference,
    the part of the closing line p_j - p_i across n_i (where the cone test is decided), the
    other contact's such part, the part of c - p_i across n_i, and a fixed perpendicular of
    n_1. The last two are shared by both contacts and, for any grasp that can close, only
    reached when both normals lie along the closing line; the fixed one only when the centre
    lies on it too, where the grasp is symmetric about that line and any shared choice gives
    the same metrics. (Tangents never change the SVD metrics; they matter for epsilon.)
    """
    width = float(np.sqrt(_dot(p[1] - p[0], p[1] - p[0])))
    tol = max(_EPS_REL * width, _EPS_LEN)
    lean = [_across(p[1] - p[0], n[0]), _across(p[0] - p[1], n[1])]
    t, b = np.zeros((2, 3)), np.zeros((2, 3))
    for i in range(2):
        if not n[i].any():  # no normal: any frame, it is never used
            t[i], b[i] = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)
            continue
        for ref, limit in ((lean[i], tol), (lean[1 - i], tol), (c - p[i], tol), (None, 0.5)):
            if ref is None:  # the fixed perpendicular, made only when it is reached (rarely)
                ref = _any_perpendicular(n[0] if n[0].any() else n[1])
            q = _across(ref, n[i])
            length = float(np.sqrt(_dot(q, q)))
            if length > limit:
                t[i] = q / length
                break
        else:
            t[i] = _any_perpendicular(n[i])
        b[i] = cross(n[i], t[i])
    return t, b


def _across(v: np.ndarray, n: np.ndarray) -> np.ndarray:
    """The part of v perpendicular to the unit (or zero) vector n."""
    return v - (v @ n) * n


def _any_perpendicular(n: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to the unit vector n (crossed with its least-aligned axis)."""
    axis = np.zeros(3)
    axis[int(np.argmin(np.abs(n)))] = 1.0
    q = cross(n, axis)
    return q / np.sqrt(_dot(q, q))


def _unit_normals(n: np.ndarray):
    length = np.linalg.norm(n, axis=1)
    valid = length > _EPS_UNIT
    unit = np.zeros_like(n)
    unit[valid] = n[valid] / length[valid, None]
    return unit, valid


def _pairs(value, name: str) -> np.ndarray:
    a = np.asarray(value, dtype=np.float64)
    if a.ndim < 2 or a.shape[-2:] != (2, 3):
        raise ValueError(f"{name} must be (K, 2, 3) or (2, 3), got shape {a.shape}")
    return a


def _grasp(contacts, normals, center):
    p = np.asarray(contacts, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    c = np.asarray(center, dtype=np.float64)
    if p.shape != (2, 3) or n.shape != (2, 3) or c.shape != (3,):
        raise ValueError(
            "contacts and normals must be (2, 3) and center (3,), got "
            f"{p.shape}, {n.shape}, {c.shape}"
        )
    if not (np.isfinite(p).all() and np.isfinite(n).all() and np.isfinite(c).all()):
        raise ValueError("contacts, normals and center must be finite")
    return p, n, c


def _mu(mu) -> float:
    value = float(mu)
    if not np.isfinite(value) or value < 0:
        raise ValueError(f"mu must be finite and >= 0, got {mu!r}")
    return value


def _torque_scale(torque_scale) -> float:
    value = float(torque_scale)
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"torque_scale must be finite and > 0, got {torque_scale!r}")
    return value


def characteristic_length(offsets: np.ndarray) -> float:
    """The median extent of (M, 3) centred points along their principal axes, metres."""
    _, axes = np.linalg.eigh(offsets.T @ offsets)
    along = offsets @ axes
    return float(np.median(column_max(along) - column_min(along)))  # exact, column by column
