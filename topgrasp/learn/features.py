"""Local-geometry features of grasp points (paper Sec. II and III-B).

A grasp point's neighbourhood is its k nearest cloud points. Their unnormalised covariance
gives a local frame (the principal components) and an ellipsoid (axes along the components,
semi-axis lengths equal to the eigenvalues, as the paper writes). Each feature set is a stack
of 3 x n matrices X^(i) whose columns are vectors in world coordinates, so that a linear model
predicts the closing direction as X^(i) theta (see `topgrasp.learn.models`):

- planar : n = 3, the three principal components (`planar_features`);
- ellipsoid : n = 26, normals of the fitted ellipsoid (`ellipsoid_features`).

PCA gives every component only up to sign; `orient` picks the signs (the paper's "modified
PCA" reads the label to do it; label-free alternatives are offered too).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from topgrasp.errors import ConfigError

# How `orient` picks each component's sign (its `how`).
SIGN_RULES = ("none", "oracle", "sensor", "up")

# Where the 24 regular ellipsoid normals are taken, paper Sec. III-B: theta every pi/4 over
# [0, 2 pi), phi every pi/4 over the open (-pi/2, pi/2), i.e. {-pi/4, 0, pi/4}. theta-major.
ELLIPSOID_THETA = np.arange(8) * (np.pi / 4)
ELLIPSOID_PHI = np.array([-np.pi / 4, 0.0, np.pi / 4])
_T, _P = (a.ravel() for a in np.meshgrid(ELLIPSOID_THETA, ELLIPSOID_PHI, indexing="ij"))
# (26, 3): the parametric point of each feature on the ellipsoid with unit semi-axes, in the
# eigenbasis: (cos t cos p, cos t sin p, sin t) for the 24, then the two poles (0, 0, -1) and
# (0, 0, +1) the paper adds "separately". Column j of `ellipsoid_features` is the normal there.
ELLIPSOID_GRID = np.vstack(
    [
        np.column_stack([np.cos(_T) * np.cos(_P), np.cos(_T) * np.sin(_P), np.sin(_T)]),
        [[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]],
    ]
)
N_ELLIPSOID = len(ELLIPSOID_GRID)  # 26

# Eigenvalues below this fraction of the largest are raised to it before dividing by them
# (see `ellipsoid_features`).
EIGENVALUE_FLOOR = 1e-6


def neighbourhood(cloud_points: np.ndarray, grasp_points: np.ndarray, k: int) -> np.ndarray:
    """The k nearest cloud points of each grasp point.

    cloud_points : (N, 3) float64, metres
    grasp_points : (G, 3) float64, same frame (a grasp point that is itself a cloud point is
        its own first neighbour, as in the paper's "its k nearest neighbors")
    k : int, 1 <= k <= N
    returns : (G, k, 3) float64, nearest first
    """
    cloud = np.asarray(cloud_points, dtype=float)
    grasps = np.asarray(grasp_points, dtype=float)
    if cloud.ndim != 2 or cloud.shape[1] != 3 or grasps.ndim != 2 or grasps.shape[1] != 3:
        raise ValueError(f"points must be (N, 3) and (G, 3), got {cloud.shape} and {grasps.shape}")
    if not 1 <= k <= len(cloud):
        raise ConfigError(f"k must be in [1, {len(cloud)}] (the cloud's size), got {k!r}")
    _, index = cKDTree(cloud).query(grasps, k=k)
    # cKDTree drops the neighbour axis when k == 1.
    return cloud[np.reshape(index, (len(grasps), k))]


def local_geometry(neigh: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Principal components of each neighbourhood (paper Sec. II-A).

    neigh : (G, k, 3) float64, from `neighbourhood`
    returns : eigenvalues (G, 3) descending, >= 0; eigenvectors (G, 3, 3) unit, column j the
        component of eigenvalue j (so [:, :, 2] is the least-squares plane normal), each only
        up to sign (see `orient`).

    The covariance is the paper's unnormalised sum over the neighbourhood of
    (x - mu)(x - mu)^T, not divided by k: its eigenvalues, which the ellipsoid uses as axis
    lengths, scale with k and with squared metres.
    """
    neigh = np.asarray(neigh, dtype=float)
    if neigh.ndim != 3 or neigh.shape[2] != 3:
        raise ValueError(f"neigh must be (G, k, 3), got shape {neigh.shape}")
    centred = neigh - neigh.mean(axis=1, keepdims=True)
    cov = np.matmul(centred.transpose(0, 2, 1), centred)
    values, vectors = np.linalg.eigh(cov)  # ascending
    # A PSD matrix's zero eigenvalues come out of eigh as +-1e-20-ish: they are zero.
    return np.maximum(values[:, ::-1], 0.0), vectors[:, :, ::-1]


def planar_features(vectors: np.ndarray) -> np.ndarray:
    """The planar feature matrices X^(i) in R^{3 x 3} (paper Sec. III-B1).

    vectors : (G, 3, 3) principal components as columns, descending (from `local_geometry`,
        oriented or not)
    returns : (G, 3, 3) float64, a copy: column j is the j-th principal component, world frame
    """
    vectors = np.asarray(vectors, dtype=float)
    if vectors.ndim != 3 or vectors.shape[1:] != (3, 3):
        raise ValueError(f"vectors must be (G, 3, 3), got shape {vectors.shape}")
    return vectors.copy()


def ellipsoid_features(
    eigenvalues: np.ndarray, vectors: np.ndarray, unit: bool = False
) -> np.ndarray:
    """The ellipsoid feature matrices X^(i) in R^{3 x 26} (paper Sec. II-B and III-B2).

    eigenvalues : (G, 3) descending, l1 >= l2 >= l3 >= 0 (from `local_geometry`)
    vectors : (G, 3, 3) principal components as columns; orient them first, if at all (below)
    unit : False (the paper) keeps the gradients' lengths; True scales every column to unit
        length, which the paper does not do (see below)
    returns : (G, 3, 26) float64, world frame; column j is the normal at ELLIPSOID_GRID[j]

    The paper's formulas are followed literally. The ellipsoid has its axes along the
    principal components and semi-axis lengths equal to the eigenvalues (not their square
    roots), parameterised in the eigenbasis as

        v1 = l1 cos(theta) cos(phi),  v2 = l2 cos(theta) sin(phi),  v3 = l3 sin(theta),

    so theta, which runs over the full circle, is the elevation-like angle off the (v1, v2)
    plane and phi the azimuth-like one. The normal is the gradient of
    x^2/l1^2 + y^2/l2^2 + z^2/l3^2 there,

        < 2 cos(theta) cos(phi) / l1,  2 cos(theta) sin(phi) / l2,  2 sin(theta) / l3 >,

    taken at theta = 0, pi/4, ..., 7 pi/4 and phi = -pi/4, 0, pi/4 (24 columns, theta-major),
    then changed to world coordinates by the eigenvector matrix. The last two columns are the
    poles, which the paper adds "separately" as [0 0 -l1]^T and [0 0 l1]^T in the eigenbasis:
    that is the paper's convention as written, kept here although these vectors lie along v3
    and have length l1 (the largest eigenvalue), not the gradient's 2 / l3, and although the
    paper says they stand for phi = -+pi/2 (where its parameterisation gives a circle, not a
    point; the parameterisation's actual poles are theta = pi/2, 3 pi/2, already in the 24).
    Two consequences of the literal grid, both inherent in the paper: theta = pi/2 (and
    3 pi/2) gives the same normal for all three phi, and (theta + pi, phi) gives the negated
    normal of (theta, phi), so the sum of X^T X over examples is always singular (the paper
    notes it "is generally singular"; `models.fit` then uses gradient descent).

    Lengths: the gradients scale as 1 / eigenvalue, i.e. with k^-1 and metres^-2, so they
    span orders of magnitude within an example (2 / l3 >> 2 / l1) and between examples, while
    the poles scale as l1. `unit=True` removes that if a caller wants directions only.

    Degenerate neighbourhoods: a perfectly planar one has l3 = 0 (collinear: l2 = 0 too), and
    the gradient divides by it. Every eigenvalue below EIGENVALUE_FLOOR * l1 (1e-6) is raised
    to that floor: the flat ellipsoid's normals there point along +-v3, which the floored ones
    still do (to 1e-6 relative), and their lengths stay finite and within 1e6 of the other
    gradients, so one flat neighbourhood cannot overflow or swamp the sums of X^T X. If all
    eigenvalues are zero (k coincident points) there is no shape; they are all set to 1 (a
    unit sphere, whose normals carry only the frame).

    Orientation: the paper orients the principal components ("modified PCA"); here that is
    done to `vectors` BEFORE the normals are formed (call `orient` on the eigenvectors, then
    this). Flipping v1, v2 or v3 permutes the 26 normals among themselves (e.g. v3 -> -v3 maps
    (theta, phi) to (-theta, phi) and swaps the poles), so orienting the frame makes each
    column hold the normal at a consistent place relative to the oriented frame (and hence
    to the label), and the set stays the ellipsoid's normals. Orienting the 26 normals
    themselves afterwards would instead turn every antipodal pair into two copies of the
    same vector.
    """
    values = np.asarray(eigenvalues, dtype=float)
    frames = np.asarray(vectors, dtype=float)
    if values.ndim != 2 or values.shape[1] != 3 or frames.shape != (len(values), 3, 3):
        raise ValueError(
            f"eigenvalues must be (G, 3) and vectors (G, 3, 3), got "
            f"{values.shape} and {frames.shape}"
        )
    if np.any(values < 0) or not np.all(np.isfinite(values)):
        raise ValueError("eigenvalues must be finite and >= 0")
    largest = values.max(axis=1, keepdims=True)
    floored = np.where(largest > 0, np.maximum(values, EIGENVALUE_FLOOR * largest), 1.0)
    # (G, 26, 3) in the eigenbasis: the gradient 2 v_j / l_j^2 with v_j = l_j u_j is 2 u_j / l_j.
    local = 2.0 * ELLIPSOID_GRID[None, :, :] / floored[:, None, :]
    local[:, 24:, :] = ELLIPSOID_GRID[24:] * floored[:, :1, None]  # the poles: [0 0 -+l1]
    world = np.einsum("gij,gnj->gin", frames, local)
    if unit:
        world /= np.linalg.norm(world, axis=1, keepdims=True)
    return world


def orient(
    features: np.ndarray,
    how: str,
    *,
    labels: np.ndarray | None = None,
    reference: np.ndarray | None = None,
    points: np.ndarray | None = None,
) -> np.ndarray:
    """Choose the sign of every feature column (PCA leaves it arbitrary; paper Sec. III-D).

    features : (G, 3, n) columns = vectors, world frame (principal components, or any)
    how : one of SIGN_RULES
      "none"   : unchanged (a copy).
      "oracle" : the paper's "modified PCA": each column is flipped to within 90 deg of its
                 example's label. It READS THE LABEL, and the paper did this for the held-out
                 test examples too, so results with it are optimistic and only reproduce the
                 paper's Table I; no grasp planner can use it on new data.
      "sensor" : label-free: each column is flipped to point towards `reference`, a (3,)
                 point such as the sensor or the robot base (the origin of a sensor-frame
                 cloud), from its grasp point in `points` (G, 3) (PCL's flip towards the
                 viewpoint, applied to all columns).
      "up"     : label-free: each column is flipped to have a non-negative component along
                 `reference`, a (3,) up vector (e.g. the table normal; never assume a camera
                 axis is vertical).
    labels : (G, 3), for "oracle"; the label's stored sign decides (y and -y are the same
        grasp, but the oriented features follow whichever sign was stored)
    returns : (G, 3, n) float64, each column equal to the input's or its negation

    A column at exactly 90 deg to its target direction is kept. The label-free rules cannot
    fix the sign of a column nearly perpendicular to their direction (e.g. the in-plane
    components of a horizontal surface under "up"): such signs stay as noisy as PCA's.
    For ellipsoid features, orient the eigenvectors and then call `ellipsoid_features`
    (its docstring says why).
    """
    feats = np.asarray(features, dtype=float)
    if feats.ndim != 3 or feats.shape[1] != 3:
        raise ValueError(f"features must be (G, 3, n), got shape {feats.shape}")
    if how == "none":
        return feats.copy()
    if how == "oracle":
        target = _rows(labels, len(feats), "labels", how)
    elif how == "sensor":
        target = _vector(reference, "reference", how)[None, :] - _rows(
            points, len(feats), "points", how
        )
    elif how == "up":
        target = np.broadcast_to(_vector(reference, "reference", how), (len(feats), 3))
    else:
        raise ConfigError(f"how must be one of {', '.join(map(repr, SIGN_RULES))}; got {how!r}")
    dots = np.einsum("gin,gi->gn", feats, target)
    return feats * np.where(dots < 0, -1.0, 1.0)[:, None, :]


def _rows(array, g: int, name: str, how: str) -> np.ndarray:
    if array is None:
        raise ValueError(f"orient {how!r} needs {name} (G, 3)")
    array = np.asarray(array, dtype=float)
    if array.shape != (g, 3):
        raise ValueError(f"{name} must be ({g}, 3), got shape {array.shape}")
    return array


def _vector(array, name: str, how: str) -> np.ndarray:
    if array is None:
        raise ValueError(f"orient {how!r} needs {name} (3,)")
    array = np.asarray(array, dtype=float)
    if array.shape != (3,):
        raise ValueError(f"{name} must be (3,), got shape {array.shape}")
    return array
