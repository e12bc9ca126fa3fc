"""Linear and locally weighted regression onto the closing direction (paper Sec. III-C).

Every example i has a feature matrix X^(i) (3, n) whose columns are vectors (see
`topgrasp.learn.features`) and a label y^(i) (3,): the unit vector between the fingertips,
sign-free (y and -y are the same grasp). The model predicts X^(i) theta with one theta (n,)
for all examples, fitted by least squares,

    J(theta) = 1/2 sum_i w_i |X^(i) theta - y^(i)|^2,

through the paper's normal equations A theta = b, A = sum_i w_i X^(i)T X^(i) (n, n),
b = sum_i w_i X^(i)T y^(i) (n,) (w_i = 1 for plain regression). When A is singular or too
ill-conditioned to invert (always for the ellipsoid features, whose 26 columns repeat and
negate one another), theta comes from the paper's batch gradient descent instead.

Nothing here depends on the 3 rows: X^(i) may be (d, n) and the targets (d,), for any d.
The sign-free model (`topgrasp.learn.signfree`) uses that to regress the 6 distinct entries
of y y^T, which do not change when y's sign does, with the same fits.

Gradient descent from theta = 0 with step alpha multiplies the component of the solution
along an eigenvector of A (eigenvalue s) by 1 - (1 - alpha s)^T after T steps. The descent
is evaluated that way, in A's eigenbasis (np.linalg.eigh), rather than by looping: it is the
same iterate (the tests check it against the literal loop), its cost does not grow with the
number of steps, and it vectorises over the thousands of query points of locally weighted
regression, each with its own A. The loop's stopping step (the first with a small enough
gradient) is found by bisection, since the gradient shrinks monotonically. Components along
A's null space stay at zero, as they do in the loop, so descent converges towards the
minimum-norm least-squares solution.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import cdist
from scipy.special import expit

from topgrasp.errors import ConfigError
from topgrasp.learn.settings import BOUNDARY_K, TAU
from topgrasp.model import Failed

# A closed-form solve is trusted up to this condition number of A: its relative error is
# about cond * 1e-16, so 1e-6 at the limit, well below what matters for an angle.
COND_MAX = 1e10
# The paper's step ("alpha = 0.00001 works fairly well"); it is tied to the paper's units and
# feature scales (see `fit_gradient_descent`), so the default step is 1 / L instead.
PAPER_ALPHA = 1e-5
# Gradient descent stops at the first step where |A theta - b| <= TOL * |b|, or after
# ITERATIONS steps. The cost does not depend on ITERATIONS (see the module docstring), so it
# is set by what it fits: with the default step 1 / L, 1e8 steps fit every component of A
# with eigenvalue above ~3e-7 L to TOL, and leave those below ~1e-9 L nearly unfitted. That
# is descent's implicit regularisation (a literal loop would give the same, only slowly), and
# it keeps round-off-sized eigenvalues just above the null-space cut from being amplified.
ITERATIONS = 100_000_000
TOL = 1e-12
RADIUS = 0.35  # m, the paper's workspace boundary for the "special" weights
# The weights `lwr_predict` computes from a name (any others come as an array).
NAMED_WEIGHTS = ("gaussian", "boundary")
# Bounds the (queries x training examples) weight matrix `lwr_predict` holds at once: 32 MB.
_CHUNK_ENTRIES = 1 << 22


def angle_error_deg(pred: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The sign-free angle between predicted and true closing directions.

    pred, y : (G, 3), any non-zero lengths
    returns : (G,) float64 in [0, 90] degrees, arccos(|cos angle|), so y and -y give 0;
        NaN where either vector is zero (or NaN), since no direction was predicted

    Computed as arctan2(|a x b|, |a . b|), which equals arccos(|cos|) but keeps full precision
    near 0 deg, where arccos of a rounded cosine is off by up to ~1e-6 deg.
    """
    a = np.asarray(pred, dtype=float)
    b = np.asarray(y, dtype=float)
    if a.shape != b.shape or a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"pred and y must both be (G, 3), got {a.shape} and {b.shape}")
    cross = np.linalg.norm(np.cross(a, b), axis=1)
    dot = np.abs(np.einsum("gi,gi->g", a, b))
    defined = (np.linalg.norm(a, axis=1) > 0) & (np.linalg.norm(b, axis=1) > 0)
    return np.where(defined, np.degrees(np.arctan2(cross, dot)), np.nan)


def predict(X: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """The predicted closing directions X^(i) theta, normalised.

    X : (G, 3, n)
    theta : (n,) one model for all, or (G, n) one per example (locally weighted regression)
    returns : (G, 3) unit; a NaN row where X^(i) theta is zero (no direction)
    """
    X = _features(X)
    theta = np.asarray(theta, dtype=float)
    if theta.shape not in ((X.shape[2],), (len(X), X.shape[2])):
        raise ValueError(
            f"theta must be ({X.shape[2]},) or ({len(X)}, {X.shape[2]}), got shape {theta.shape}"
        )
    v = np.einsum("gij,gj->gi", X, np.broadcast_to(theta, (len(X), X.shape[2])))
    norm = np.linalg.norm(v, axis=1, keepdims=True)
    return np.divide(v, norm, out=np.full_like(v, np.nan), where=norm > 0)


def fit_linear(X: np.ndarray, y: np.ndarray) -> np.ndarray | Failed:
    """Closed-form linear regression, the paper's normal equations.

    X : (m, 3, n); y : (m, 3), not necessarily unit
    returns : theta (n,) = (sum X^T X)^-1 (sum X^T y), or Failed(reason) when sum X^T X is
        singular or its condition number exceeds COND_MAX (then use `fit_gradient_descent`,
        as `fit` does). Failed is falsy, but test it with isinstance(result, Failed): an
        array's truth value is ambiguous.
    """
    A, b = _normal_equations(X, y)
    theta, info = _solve(A[None], b[None], closed_form=True, descent=None)
    if not info["closed_form"][0]:
        return Failed(
            f"sum of X^T X ({A.shape[0]} x {A.shape[0]}) is singular or "
            f"ill-conditioned: condition number {info['cond'][0]:.3g} > {COND_MAX:g}"
        )
    return theta[0]


def fit_gradient_descent(
    X: np.ndarray,
    y: np.ndarray,
    alpha: float | None = None,
    iterations: int = ITERATIONS,
    tol: float = TOL,
    full_output: bool = False,
):
    """Linear regression by the paper's batch gradient descent on J = 1/2 sum |X theta - y|^2.

    X : (m, 3, n); y : (m, 3)
    alpha : the step. None (default) takes 1 / L, L = the largest eigenvalue of sum X^T X:
        the largest step that never overshoots, independent of units. The paper's
        PAPER_ALPHA = 1e-5 suited its data; on unnormalised ellipsoid features in metres
        L is ~1e10 or more, where 1e-5 diverges. A step >= 2 / L diverges, and is refused.
    iterations : the most steps; tol : stop once |grad J| <= tol * |sum X^T y|
    full_output : also return a dict (iterations run, converged, condition number)
    returns : theta (n,), the iterate of theta <- theta - alpha sum X^T (X theta - y) from
        theta = 0 (evaluated exactly in closed form; see the module docstring). Where the
        closed form applies it converges to `fit_linear`'s theta; where sum X^T X is singular,
        to the minimum-norm minimiser.
    """
    A, b = _normal_equations(X, y)
    theta, info = _solve(A[None], b[None], closed_form=False, descent=(alpha, iterations, tol))
    return (theta[0], _first(info)) if full_output else theta[0]


def fit(
    X: np.ndarray,
    y: np.ndarray,
    alpha: float | None = None,
    iterations: int = ITERATIONS,
    tol: float = TOL,
    full_output: bool = False,
):
    """Linear regression: the closed form when sum X^T X is well-conditioned, else descent.

    X : (m, 3, n); y : (m, 3); alpha, iterations, tol : for the descent, as in
    `fit_gradient_descent`; full_output : also return a dict: method ("closed form" or
    "gradient descent"), iterations, converged, cond (of sum X^T X)
    returns : theta (n,)
    """
    A, b = _normal_equations(X, y)
    theta, info = _solve(A[None], b[None], closed_form=True, descent=(alpha, iterations, tol))
    return (theta[0], _first(info)) if full_output else theta[0]


def fit_weighted(
    X: np.ndarray,
    y: np.ndarray,
    w: np.ndarray,
    alpha: float | None = None,
    iterations: int = ITERATIONS,
    tol: float = TOL,
    full_output: bool = False,
):
    """Weighted linear regression: minimises 1/2 sum w_i |X^(i) theta - y^(i)|^2.

    X : (m, 3, n); y : (m, 3); w : (m,) >= 0 (e.g. `gaussian_weights` for one query)
    alpha, iterations, tol, full_output : as in `fit`
    returns : theta (n,) from the weighted normal equations, or from gradient descent when
        they are singular or ill-conditioned (as `fit`)
    """
    gram, rhs = _per_example(X, y)
    w = _weights(w, 1, len(gram))
    n = rhs.shape[1]
    theta, info = _solve(
        (w @ gram).reshape(1, n, n), w @ rhs, closed_form=True, descent=(alpha, iterations, tol)
    )
    return (theta[0], _first(info)) if full_output else theta[0]


def gaussian_weights(p_train: np.ndarray, p_query: np.ndarray, tau: float = TAU) -> np.ndarray:
    """The standard locally weighted regression weights exp(-|p_i - p_q|^2 / (2 tau^2)).

    p_train : (m, 3) grasp points of the training examples, metres
    p_query : (3,) one query point, or (Q, 3) several
    tau : bandwidth, metres (the paper's 0.8)
    returns : (m,) for one query, (Q, m) for several; in (0, 1]

    The paper prints exp(+|p_i - p_q|^2 / (2 tau^2)), without the minus sign, which would
    weigh far examples most; its text calls these the "standard weights", which have the
    minus sign, so that is what is used.
    """
    if not tau > 0:
        raise ConfigError(f"tau must be > 0, got {tau!r}")
    train, query, single = _points(p_train, p_query)
    w = np.exp(-cdist(query, train, "sqeuclidean") / (2.0 * tau * tau))
    return w[0] if single else w


def boundary_weights(
    p_train: np.ndarray, p_query: np.ndarray, k: float = BOUNDARY_K, radius: float = RADIUS
) -> np.ndarray:
    """The paper's "special" weights, favouring examples on the query's side of the boundary.

    p_train : (m, 3); p_query : (3,) or (Q, 3); metres, in the robot's frame with its base at
        the origin (the distances |p| are from the base)
    k : how fast the weights fall across the boundary, per metre (the paper leaves it open)
    radius : the boundary, metres (the paper's 0.35: within it the arm cannot grasp
        horizontally, beyond it not vertically)
    returns : (m,) or (Q, m): 1 / (1 + exp(k sign(radius - |p_q|) (|p_i| - radius))), above
        1/2 on the query's side, below on the other; all 1/2 for a query exactly on the
        boundary (sign 0)
    """
    if not k >= 0:
        raise ConfigError(f"k must be >= 0, got {k!r}")
    train, query, single = _points(p_train, p_query)
    side = np.sign(radius - np.linalg.norm(query, axis=1))
    # expit(-z) = 1 / (1 + exp(z)) without overflow far from the boundary.
    w = expit(-k * side[:, None] * (np.linalg.norm(train, axis=1) - radius)[None, :])
    return w[0] if single else w


def geometry_weights(g_train: np.ndarray, g_query: np.ndarray) -> np.ndarray:
    """Gaussian weights over descriptors of the local geometry, exp(-|g_i - g_q|^2 / 2).

    g_train : (m, c); g_query : (Q, c); each coordinate already divided by its scale
        (`topgrasp.learn.signfree.descriptors`), so the bandwidth is 1
    returns : (Q, m), each row divided by its largest entry: the most similar training
        example weighs 1

    Not the paper's: its weights compare positions only, which cannot tell a rim from a
    flat top. The row scaling does not change a weighted fit (theta is the same for w and
    c w), but keeps a query unlike every training example (far in descriptor space) from
    underflowing to all-zero weights and no prediction: it then follows its nearest ones.
    """
    g_train = np.asarray(g_train, dtype=float)
    g_query = np.asarray(g_query, dtype=float)
    if g_train.ndim != 2 or g_query.ndim != 2 or g_train.shape[1] != g_query.shape[1]:
        raise ValueError(
            f"descriptors must be (m, c) and (Q, c), got {g_train.shape} and {g_query.shape}"
        )
    d2 = cdist(g_query, g_train, "sqeuclidean")
    return np.exp(-0.5 * (d2 - d2.min(axis=1, keepdims=True, initial=np.inf)))


def lwr_predict(
    X_train: np.ndarray,
    y_train: np.ndarray,
    p_train: np.ndarray,
    X_query: np.ndarray,
    p_query: np.ndarray,
    weights="gaussian",
    tau: float = TAU,
    k: float = BOUNDARY_K,
    radius: float = RADIUS,
    alpha: float | None = None,
    iterations: int = ITERATIONS,
    tol: float = TOL,
    full_output: bool = False,
):
    """Locally weighted linear regression: one weighted fit per query, all at once.

    X_train : (m, 3, n); y_train : (m, 3); p_train : (m, 3) grasp points
    X_query : (Q, 3, n); p_query : (Q, 3)
    weights : "gaussian" (`gaussian_weights`, tau), "boundary" (`boundary_weights`, k,
        radius), or a (Q, m) array of weights >= 0
    alpha, iterations, tol : gradient descent where a query's weighted normal equations are
        singular or ill-conditioned (as `fit`); alpha None takes each query's own 1 / L
    full_output : also return a dict of (Q,) arrays: closed_form, iterations, converged, cond
    returns : (Q, 3) unit predictions; a NaN row for a query whose weights are all zero

    Vectorised over queries: the per-example X^T X and X^T y are formed once, a (Q, m) weight
    matrix turns them into every query's A and b by one matrix product, and the solves are
    batched (np.linalg.solve for the well-conditioned ones, descent in each A's eigenbasis
    for the rest). Queries are processed in chunks that keep the weight matrix near 32 MB.
    """
    gram, rhs = _per_example(X_train, y_train)
    m, n = rhs.shape
    X_query = _features(X_query)
    if X_query.shape[1:] != np.shape(X_train)[1:]:
        raise ValueError(
            f"X_query is (Q, d, n) = {X_query.shape}, X_train {np.shape(X_train)}: "
            f"d and n must agree"
        )
    q = len(X_query)
    p_train, p_query, _ = _points(p_train, p_query)
    if len(p_train) != m or len(p_query) != q:
        raise ValueError(
            f"p_train must be ({m}, 3) and p_query ({q}, 3), got "
            f"{p_train.shape} and {p_query.shape}"
        )
    if isinstance(weights, str):
        if weights not in NAMED_WEIGHTS:
            raise ConfigError(
                f"weights must be one of {', '.join(map(repr, NAMED_WEIGHTS))} "
                f"or a (Q, m) array; got {weights!r}"
            )
        weigh = (
            (lambda pq: gaussian_weights(p_train, pq, tau))
            if weights == "gaussian"
            else (lambda pq: boundary_weights(p_train, pq, k, radius))
        )
    else:
        given = _weights(weights, q, m)
        weigh = None
    chunk = max(1, _CHUNK_ENTRIES // max(m, n * n))
    thetas, infos = [], []
    for start in range(0, q, chunk):
        rows = slice(start, start + chunk)
        w = weigh(p_query[rows]) if weigh is not None else given[rows]
        A = (w @ gram).reshape(-1, n, n)
        theta, info = _solve(A, w @ rhs, closed_form=True, descent=(alpha, iterations, tol))
        thetas.append(theta)
        infos.append(info)
    theta = np.concatenate(thetas) if thetas else np.zeros((0, n))
    pred = predict(X_query, theta)
    if not full_output:
        return pred
    keys = ("closed_form", "iterations", "converged", "cond")
    return pred, {
        key: (np.concatenate([i[key] for i in infos]) if infos else np.zeros(0)) for key in keys
    }


# --- the solver shared by every fit -----------------------------------------------------


def _solve(A: np.ndarray, b: np.ndarray, closed_form: bool, descent) -> tuple[np.ndarray, dict]:
    """Solve A_q theta_q = b_q for a stack of PSD normal equations.

    A : (Q, n, n) symmetric PSD; b : (Q, n), in A's range (b = sum X^T y always is)
    closed_form : solve directly where cond(A_q) <= COND_MAX
    descent : (alpha, iterations, tol) for the rest, or None to leave them at NaN
    returns : theta (Q, n); info dict of (Q,) arrays closed_form (bool), iterations (int,
        0 for closed form), converged (bool), cond (float, inf when singular)
    """
    q, n = b.shape
    s, V = np.linalg.eigh(A)  # ascending; one decomposition serves the check and the descent
    largest = s[:, -1]
    # For a PSD matrix the condition number is s_max / s_min; a zero or round-off-negative
    # s_min means singular.
    with np.errstate(over="ignore"):  # a denormal s_min: cond overflows to inf, as it should
        cond = np.where(s[:, 0] > 0, largest / np.where(s[:, 0] > 0, s[:, 0], 1.0), np.inf)
    direct = (cond <= COND_MAX) if closed_form else np.zeros(q, bool)
    theta = np.full((q, n), np.nan)
    iterations = np.zeros(q, np.int64)
    converged = direct.copy()
    if direct.any():
        theta[direct] = np.linalg.solve(A[direct], b[direct][:, :, None])[:, :, 0]
    rest = ~direct
    if descent is not None and rest.any():
        theta[rest], iterations[rest], converged[rest] = _descend(
            s[rest], V[rest], b[rest], *descent
        )
    return theta, {
        "closed_form": direct,
        "iterations": iterations,
        "converged": converged,
        "cond": cond,
    }


def _descend(s, V, b, alpha, iterations, tol):
    """Batch gradient descent from 0 on 1/2 theta^T A theta - b^T theta, in A's eigenbasis.

    s : (Q, n) eigenvalues of A ascending; V : (Q, n, n) eigenvectors; b : (Q, n)
    returns : theta (Q, n), steps run (Q,), converged (Q,)
    """
    if not (isinstance(iterations, (int, np.integer)) and iterations >= 0):
        raise ConfigError(f"iterations must be an integer >= 0, got {iterations!r}")
    if not tol >= 0:
        raise ConfigError(f"tol must be >= 0, got {tol!r}")
    n = s.shape[1]
    largest = s[:, -1:]
    # Eigenvalues at round-off level are A's null space: b has no component there in exact
    # arithmetic, and descent never moves along it.
    live = s > largest * n * np.finfo(float).eps
    if alpha is None:
        step = np.where(largest > 0, 1.0 / np.where(largest > 0, largest, 1.0), 0.0)
    else:
        if not alpha > 0:
            raise ConfigError(f"alpha must be > 0, got {alpha!r}")
        if np.any(alpha * largest >= 2.0):
            raise ConfigError(
                f"alpha = {alpha:g} makes gradient descent diverge: it must be "
                f"below 2 / L = {2.0 / largest.max():.3g} (L, the largest "
                f"eigenvalue of sum X^T X, is {largest.max():.3g}); "
                f"use alpha=None for 1 / L"
            )
        step = np.full_like(largest, alpha)
    c = np.einsum("qji,qj->qi", V, b)  # b in the eigenbasis
    d = np.where(live, step * s, 0.0)  # alpha s in (0, 2) on live components
    r = 1.0 - d  # each step multiplies a component's residual by r, |r| < 1
    c2 = np.where(live, c * c, 0.0)
    target = (tol * np.linalg.norm(b, axis=1)) ** 2

    def residual2(t):  # |A theta_t - b|^2 after t steps, (Q,)
        return np.einsum("qi,qi->q", np.abs(r) ** (2 * t[:, None]), c2)

    # The residual shrinks monotonically, so the loop's stopping step (the first t with
    # |grad| <= tol |b|, else `iterations`) is found by bisection.
    hi = np.full(len(s), iterations, np.int64)
    converged = residual2(hi) <= target
    lo = np.zeros_like(hi)
    hi = np.where(converged, hi, lo)  # unconverged ones stop at `iterations`, set below
    while np.any(lo < hi):
        mid = (lo + hi) // 2
        ok = residual2(mid) <= target
        hi = np.where(ok, mid, hi)
        lo = np.where(ok, lo, mid + 1)
    steps = np.where(converged, hi, iterations)
    t = steps[:, None].astype(float)
    # 1 - r^t without cancellation when alpha s is small (where r^t is close to 1).
    small = d < 1.0
    gain = np.where(
        small, -np.expm1(t * np.log1p(-np.where(small, d, 0.0))), 1.0 - np.where(small, 0.0, r) ** t
    )
    coef = np.where(live, gain * c / np.where(live, s, 1.0), 0.0)
    theta = np.einsum("qij,qj->qi", V, coef)
    return theta, steps, converged


def _first(info: dict) -> dict:
    return {
        "method": "closed form" if info["closed_form"][0] else "gradient descent",
        "iterations": int(info["iterations"][0]),
        "converged": bool(info["converged"][0]),
        "cond": float(info["cond"][0]),
    }


def _normal_equations(X, y) -> tuple[np.ndarray, np.ndarray]:
    X = _features(X)
    y = _labels(y, len(X), X.shape[1])
    return np.einsum("mij,mik->jk", X, X), np.einsum("mij,mi->j", X, y)


def _per_example(X, y) -> tuple[np.ndarray, np.ndarray]:
    """X (m, d, n), y (m, d) -> X^T X flattened (m, n * n) and X^T y (m, n), so that one
    matrix product with a (Q, m) weight matrix gives every query's A and b."""
    X = _features(X)
    y = _labels(y, len(X), X.shape[1])
    m, _, n = X.shape
    return np.matmul(X.transpose(0, 2, 1), X).reshape(m, n * n), np.einsum("mij,mi->mj", X, y)


def _features(X) -> np.ndarray:
    # (m, d, n): d = 3 for direction labels; any d >= 1 for other vector targets (the
    # sign-free model regresses the 6 entries of y y^T; see `topgrasp.learn.signfree`).
    X = np.asarray(X, dtype=float)
    if X.ndim != 3 or X.shape[1] < 1:
        raise ValueError(f"X must be (m, d, n), got shape {X.shape}")
    if not np.all(np.isfinite(X)):
        raise ValueError("X must be finite")
    return X


def _labels(y, m: int, d: int = 3) -> np.ndarray:
    y = np.asarray(y, dtype=float)
    if y.shape != (m, d):
        raise ValueError(f"y must be ({m}, {d}), got shape {y.shape}")
    if not np.all(np.isfinite(y)):
        raise ValueError("y must be finite")
    return y


def _weights(w, q: int, m: int) -> np.ndarray:
    w = np.asarray(w, dtype=float)
    w = w.reshape(1, -1) if w.ndim == 1 and q == 1 else w
    if w.shape != (q, m):
        raise ValueError(f"weights must be ({m},) or ({q}, {m}), got shape {w.shape}")
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError("weights must be finite and >= 0")
    return w


def _points(p_train, p_query) -> tuple[np.ndarray, np.ndarray, bool]:
    train = np.asarray(p_train, dtype=float)
    query = np.asarray(p_query, dtype=float)
    single = query.ndim == 1
    query = query.reshape(1, -1) if single else query
    if train.ndim != 2 or train.shape[1] != 3 or query.ndim != 2 or query.shape[1] != 3:
        raise ValueError(
            f"points must be (m, 3) and (3,) or (Q, 3), got {train.shape} and {np.shape(p_query)}"
        )
    return train, query, single
