"""Sign-free regression of the closing direction: y y^T in a frame the geometry orients.

A label y and -y are the same grasp, and PCA gives every principal component only up to
sign. The paper's regression X theta ~ y needs both signs consistent across examples, which
only its "modified PCA" (reading the label) provides; pointing the components towards the
robot's base ("label-free") fixes signs that do not matter and leaves noisy the ones that
do (about 50 degrees, no better than always answering the second component, 45). This module
removes the signs instead:

- **target**: the label's outer product y y^T, which is the same for y and -y. Its 6
  distinct entries are regressed as a 6-vector (`svec`, with the off-diagonal entries
  scaled by sqrt 2 so that vector lengths are Frobenius norms), by the same linear and
  locally weighted regression as the paper's (`topgrasp.learn.models`);
- **prediction**: the principal eigenvector of the predicted symmetric matrix
  (`principal_direction`), a direction without sign;
- **frame**: the relation between a label and the world depends on where the object
  stands, but its relation to the grasp point's own geometry does not, so the regression
  works in a local frame per example (`edge_frame`): t, the first principal component (along
  the rim or edge the grasp point lies on), e2 the direction to the sensor made
  perpendicular to t, e3 = t x e2, and t's sign chosen so that e3 points to the base's side.
  Every sign in it comes from the geometry (the viewpoint and the base, as PCL flips normals
  to the viewpoint), none from the label, and a label flip does not matter. The features
  (`sign_free_features`) are the frame's 6 basis matrices, so X^(i) theta is svec of
  F Theta F^T: one symmetric Theta (the label's outer product in the local frame) for all
  examples with linear regression, a Theta per query with locally weighted regression. The
  6 columns are orthonormal, so every fit is well-conditioned and Theta is the (weighted)
  mean of the training examples' local y y^T;
- **descriptors** (`descriptors`): what makes two grasp points alike for the locally
  weighted regression's "geometry" weights (`topgrasp.learn.models.geometry_weights`): their
  distance from the base (the reach boundary decides between vertical and horizontal
  grasps), the shape of the neighbourhood (eigenvalue ratios: a rim, an edge, a flat top),
  and the direction to the base in the local frame.

The sensor is the origin of the cloud's frame: topgrasp's clouds, and the generated label
sets, are in their sensor's frame.
"""

from __future__ import annotations

import numpy as np

_R2 = np.sqrt(2.0)
# (row, column) of the 6 entries svec keeps: the diagonal, then the upper triangle.
_ROWS, _COLS = np.array([0, 1, 2, 0, 0, 1]), np.array([0, 1, 2, 1, 2, 2])
_SCALE = np.array([1.0, 1.0, 1.0, _R2, _R2, _R2])

# Descriptor scales: a difference of one scale in one coordinate weighs exp(-1/2) = 0.61.
# Distance from the base, metres: grasps 0.1 m apart weigh exp(-2) = 0.14, so the two sides
# of the 0.35 m reach boundary (the generated grasps lie 0.21-0.33 and 0.37-0.59 m out)
# barely mix. Eigenvalue ratios (in [0, 1]) and the base direction's components (in
# [-1, 1]). Chosen from a 3 x 3 x 3 grid (0.03, 0.05, 0.1 m; 0.1, 0.15, 0.25; 0.2, 0.3,
# 0.5) on the shipped set and one generated set, all of whose points gave 15 to 22 degrees:
# the result does not hinge on them.
DISTANCE_SCALE = 0.05
RATIO_SCALE = 0.25
DIRECTION_SCALE = 0.2


def svec(M: np.ndarray) -> np.ndarray:
    """(..., 3, 3) symmetric -> (..., 6): (m00, m11, m22, r m01, r m02, r m12), r = sqrt 2,
    so that |svec(A) - svec(B)| is the Frobenius norm of A - B."""
    M = np.asarray(M, dtype=float)
    return M[..., _ROWS, _COLS] * _SCALE


def smat(v: np.ndarray) -> np.ndarray:
    """The inverse of `svec`: (..., 6) -> (..., 3, 3) symmetric."""
    v = np.asarray(v, dtype=float) / _SCALE
    M = np.zeros(v.shape[:-1] + (3, 3))
    M[..., _ROWS, _COLS] = v
    M[..., _COLS, _ROWS] = v
    return M


def outer_targets(y: np.ndarray) -> np.ndarray:
    """(m, 3) labels, any non-zero length -> (m, 6) svec of u u^T, u = y / |y|: the same
    for y and -y."""
    y = np.asarray(y, dtype=float)
    u = y / np.linalg.norm(y, axis=1, keepdims=True)
    return svec(np.einsum("mi,mj->mij", u, u))


def principal_direction(v: np.ndarray) -> np.ndarray:
    """(G, 6) predicted svec entries -> (G, 3) unit eigenvector of the largest eigenvalue
    of `smat(v)`; a NaN row where v is not finite (no prediction). Its sign is whatever
    the eigen-solver returns: the direction has none."""
    v = np.asarray(v, dtype=float)
    out = np.full(v.shape[:-1] + (3,), np.nan)
    ok = np.isfinite(v).all(axis=-1)
    if ok.any():
        out[ok] = np.linalg.eigh(smat(v[ok]))[1][..., :, -1]  # eigh: ascending eigenvalues
    return out


def edge_frame(vectors: np.ndarray, to_sensor: np.ndarray, to_base: np.ndarray) -> np.ndarray:
    """The local frame the sign-free regression works in (module docstring).

    vectors : (G, 3, 3) principal components as columns, descending (`local_geometry`),
        any signs
    to_sensor, to_base : (G, 3) from each grasp point to the sensor and to the robot base
        (any lengths)
    returns : (G, 3, 3) right-handed orthonormal columns (t, e2, e3): t = +-the first
        component; e2 = to_sensor made perpendicular to t (the second component where
        to_sensor is parallel to t or zero); e3 = t x e2, t's sign such that
        to_base . e3 >= 0 (kept as PCA gave it where to_base lies in the (t, e2) plane)
    """
    vectors = np.asarray(vectors, dtype=float)
    t = vectors[:, :, 0]
    s = np.asarray(to_sensor, dtype=float)
    across = s - np.einsum("gi,gi->g", s, t)[:, None] * t
    norm = np.linalg.norm(across, axis=1, keepdims=True)
    # 1e-9 of the sensor distance: a sensor on the edge's line leaves only the plane across.
    degenerate = norm <= 1e-9 * np.maximum(np.linalg.norm(s, axis=1, keepdims=True), 1e-300)
    e2 = np.where(degenerate, vectors[:, :, 1], across / np.where(degenerate, 1.0, norm))
    flip = np.einsum("gi,gi->g", np.asarray(to_base, dtype=float), np.cross(t, e2)) < 0
    t = np.where(flip[:, None], -t, t)
    return np.stack([t, e2, np.cross(t, e2)], axis=-1)


def sign_free_features(frames: np.ndarray) -> np.ndarray:
    """(G, 3, 3) frames (columns f0, f1, f2) -> (G, 6, 6) feature matrices whose columns are
    svec of the frame's basis matrices f_a f_a^T (a = 0, 1, 2), then (f_a f_b^T + f_b f_a^T)
    / sqrt 2 for (a, b) = (0, 1), (0, 2), (1, 2): X theta = svec(F smat(theta) F^T), the
    symmetric matrix smat(theta) given in the frame, written in world coordinates. Each
    X^(i) is orthogonal."""
    F = np.asarray(frames, dtype=float)
    basis = np.einsum("gia,gjb->gabij", F, F)  # (G, a, b, 3, 3): f_a f_b^T
    pairs = [basis[:, a, a] for a in range(3)] + [
        (basis[:, a, b] + basis[:, b, a]) / _R2 for a, b in ((0, 1), (0, 2), (1, 2))
    ]
    return np.stack([svec(B) for B in pairs], axis=-1)


def descriptors(eigenvalues: np.ndarray, frames: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """(G, 6) what the "geometry" weights compare, each coordinate divided by its scale:
    the distance from the base (|positions|, DISTANCE_SCALE), the eigenvalue ratios l2 / l1
    and l3 / l2 (RATIO_SCALE; 0 where the divisor is 0), and the unit direction to the base
    in the frame (DIRECTION_SCALE; 0 at the base).

    eigenvalues : (G, 3) descending; frames : (G, 3, 3) from `edge_frame`;
    positions : (G, 3) grasp points minus the robot base, metres
    """
    values = np.asarray(eigenvalues, dtype=float)
    positions = np.asarray(positions, dtype=float)
    distance = np.linalg.norm(positions, axis=1)
    to_base = np.divide(
        -positions, distance[:, None], out=np.zeros_like(positions), where=distance[:, None] > 0
    )
    ratios = np.divide(
        values[:, 1:], values[:, :-1], out=np.zeros((len(values), 2)), where=values[:, :-1] > 0
    )
    in_frame = np.einsum("gia,gi->ga", np.asarray(frames, dtype=float), to_base)
    return np.column_stack(
        [distance / DISTANCE_SCALE, ratios / RATIO_SCALE, in_frame / DIRECTION_SCALE]
    )
