"""3-D grasp-quality metrics (docs/grasp-quality.md section 2) on known answers."""

import json
import warnings

import numpy as np
import pytest
from scipy.spatial import ConvexHull, QhullError

from topgrasp.algorithms import grasp_metrics as metrics
from topgrasp.algorithms.grasp_metrics import (
    FRICTION_LEVELS,
    closure_angles,
    closure_margin,
    ferrari_canny_l1,
    force_closure,
    friction_score,
    grasp_metrics,
    soft_finger_grasp_matrix,
    svd_metrics,
)

RHO = 0.06
LAM = 1.0 / RHO
KEYS = {"force_closure", "closure_margin_deg", "friction_score", "msv", "vew", "gii", "epsilon"}


def rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def pair(a=0.03, off_deg=0.0, tilt="in_plane"):
    """Contacts at (-a, 0, 0) and (a, 0, 0), centre at the origin, each inward normal turned
    off_deg away from the closing line (towards +y, or towards +z for the second contact
    when tilt is "skew")."""
    th = np.radians(off_deg)
    n1 = np.array([np.cos(th), np.sin(th), 0.0])
    n2 = (
        np.array([-np.cos(th), 0.0, np.sin(th)])
        if tilt == "skew"
        else np.array([-np.cos(th), np.sin(th), 0.0])
    )
    return np.array([[-a, 0.0, 0.0], [a, 0.0, 0.0]]), np.array([n1, n2]), np.zeros(3)


def random_grasps(rng, k, spread=0.4):
    """k random grasps whose normals scatter around the closing line: about half close."""
    p = rng.normal(0.0, 0.04, (k, 2, 3))
    d = p[:, 1] - p[:, 0]
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    n = np.stack([d, -d], axis=1) + rng.normal(0.0, spread, (k, 2, 3))
    n /= np.linalg.norm(n, axis=2, keepdims=True)
    return p, n, rng.normal(0.0, 0.02, (k, 3))


# --- closure ------------------------------------------------------------------------------


@pytest.mark.parametrize("mu", [1e-3, 0.5])
def test_antipodal_pair_closes_for_any_friction(mu):
    p, n, c = pair()
    assert closure_angles(p, n) == pytest.approx(0.0, abs=1e-15)
    assert force_closure(p, n, mu)
    assert closure_margin(p, n, mu) == pytest.approx(np.arctan(mu), rel=1e-12)
    assert friction_score(p, n) == 0.2
    m = grasp_metrics(p, n, c, mu, LAM)
    assert m["force_closure"] == 1.0 and m["friction_score"] == 0.2 and m["epsilon"] > 0


def test_antipodal_pair_in_any_pose_closes():
    rng = np.random.default_rng(3)
    p, n, _ = pair()
    rot = rotation(rng)
    p, n = p @ rot.T + rng.normal(size=3), n @ rot.T
    assert closure_angles(p, n) == pytest.approx(0.0, abs=1e-7)
    assert force_closure(p, n, 1e-3)


def test_no_friction_never_closes():
    p, n, c = pair()
    assert not force_closure(p, n, 0.0)
    assert ferrari_canny_l1(p, n, c, 0.0, LAM) == 0.0


@pytest.mark.parametrize("tilt", ["in_plane", "skew"])
def test_thirty_degrees_off_closes_at_0_6_not_0_5(tilt):
    p, n, c = pair(off_deg=30.0, tilt=tilt)
    assert closure_angles(p, n) == pytest.approx(np.radians(30.0), rel=1e-12)
    assert not force_closure(p, n, 0.5)  # atan(0.5) = 26.6 deg
    assert force_closure(p, n, 0.6)  # atan(0.6) = 31.0 deg (tan 30 deg = 0.577)
    assert closure_margin(p, n, 0.6) == pytest.approx(np.arctan(0.6) - np.radians(30), rel=1e-9)
    assert friction_score(p, n) == 0.6
    assert ferrari_canny_l1(p, n, c, 0.5, LAM) == 0.0
    assert ferrari_canny_l1(p, n, c, 0.6, LAM) > 0.0


def test_closure_angle_is_the_larger_of_the_two():
    p, n, _ = pair()
    th = np.radians(40.0)
    n[1] = [-np.cos(th), 0.0, np.sin(th)]  # first contact antipodal, second 40 deg off
    assert closure_angles(p, n) == pytest.approx(th, rel=1e-12)
    assert friction_score(p, n) == 1.0  # atan(0.8) = 38.7 deg < 40 <= atan(1.0) = 45 deg


def test_friction_score_none_when_nothing_closes():
    p, n, c = pair(off_deg=60.0)  # atan(1.2) = 50.2 deg: even the largest level fails
    assert friction_score(p, n) == np.inf
    assert grasp_metrics(p, n, c, 0.5, LAM)["friction_score"] is None


def test_friction_score_takes_other_levels():
    p, n, _ = pair(off_deg=30.0)
    assert friction_score(p, n, mus=(1.0, 0.58, 0.3)) == 0.58  # sorted before the search
    with pytest.raises(ValueError):
        friction_score(p, n, mus=())


# --- grasp matrix and SVD metrics ---------------------------------------------------------


def test_soft_finger_matrix_of_an_antipodal_pair():
    # r_1 = -a x, r_2 = a x: G G^T = diag(2 I, 2 lambda^2 a^2 (I - x x^T) + 2 x x^T), so the
    # singular values are sqrt2 (forces, three times), sqrt2 lambda a (twice, the torques
    # across the axis) and sqrt2 (torsion about it).
    a = 0.03
    p, n, c = pair(a=a)
    g = soft_finger_grasp_matrix(p, n, c, LAM)
    assert g.shape == (6, 8)
    assert np.linalg.matrix_rank(g) == 6
    sigma = np.linalg.svd(g, compute_uv=False)
    expected = np.sqrt(2.0) * np.array([1, 1, 1, 1, LAM * a, LAM * a])
    assert np.allclose(np.sort(sigma), np.sort(expected), rtol=1e-12)
    m = svd_metrics(g)
    assert m["msv"] == pytest.approx(np.sqrt(2.0) * LAM * a, rel=1e-12)  # lambda a = 0.5
    assert m["vew"] == pytest.approx(8.0 * (LAM * a) ** 2, rel=1e-12)  # plain product
    assert m["gii"] == pytest.approx(LAM * a, rel=1e-12)


def test_soft_finger_matrix_columns():
    rng = np.random.default_rng(4)
    p, n, c = random_grasps(rng, 1)
    p, n, c = p[0], n[0], c[0]
    g = soft_finger_grasp_matrix(p, n, c, LAM)
    for i in range(2):
        rot = g[:3, 4 * i : 4 * i + 3]
        assert np.allclose(rot.T @ rot, np.eye(3), atol=1e-12)  # [n t b] orthonormal
        assert np.linalg.det(rot) == pytest.approx(1.0, abs=1e-12)
        assert np.allclose(rot[:, 0], n[i], atol=1e-12)
        assert np.allclose(g[3:, 4 * i : 4 * i + 3], LAM * np.cross(p[i] - c, rot.T).T, atol=1e-12)
        assert np.allclose(g[:, 4 * i + 3], np.r_[0, 0, 0, n[i]], atol=1e-15)  # no lambda


def test_hard_contacts_alone_leave_rank_five():
    p, n, c = pair()
    g = soft_finger_grasp_matrix(p, n, c, LAM)
    assert np.linalg.matrix_rank(g[:, [0, 1, 2, 4, 5, 6]]) == 5


def test_svd_metrics_known_values():
    g = np.zeros((6, 8))
    g[np.arange(6), np.arange(6)] = [3.0, 2.0, 2.0, 1.0, 1.0, 0.5]
    assert svd_metrics(g) == pytest.approx({"msv": 0.5, "vew": 6.0, "gii": 0.5 / 3.0})
    assert svd_metrics(np.zeros((6, 8))) == {"msv": 0.0, "vew": 0.0, "gii": 0.0}


# --- Ferrari-Canny epsilon ----------------------------------------------------------------


def test_epsilon_zero_when_not_closing():
    p, n, c = pair(off_deg=60.0)
    assert ferrari_canny_l1(p, n, c, 0.5, LAM) == 0.0


def test_epsilon_of_an_antipodal_pair_is_its_torsion_limit():
    # Every edge wrench has moment lambda gamma (n . f) = lambda mu a_c / sqrt(1 + mu^2) about
    # the closing line and nothing else does, so no ball reaches further along that axis;
    # for this grasp every other direction has more room, and epsilon is exactly that.
    p, n, c = pair()
    for mu in (0.2, 0.5, 1.0):
        expected = LAM * mu * 0.005 / np.sqrt(1.0 + mu * mu)
        assert ferrari_canny_l1(p, n, c, mu, LAM, contact_radius=0.005) == pytest.approx(
            expected, rel=1e-9
        )


def test_epsilon_grows_with_friction():
    p, n, c = pair()
    eps = [ferrari_canny_l1(p, n, c, mu, LAM) for mu in (1e-3, 0.2, 0.4, 0.6, 0.8, 1.2)]
    assert eps[0] > 0
    assert np.all(np.diff(eps) > 0)


def test_epsilon_shrinks_towards_the_cone_boundary():
    eps = [ferrari_canny_l1(*pair(off_deg=deg), 0.6, LAM) for deg in (0, 10, 20, 28, 30.5)]
    assert eps[-1] > 0
    assert np.all(np.diff(eps) < 0)


def test_epsilon_positive_exactly_when_closing():
    rng = np.random.default_rng(5)
    p, n, c = random_grasps(rng, 60)
    closes = force_closure(p, n, 0.5)
    assert 10 < closes.sum() < 50
    eps = np.array([ferrari_canny_l1(p[k], n[k], c[k], 0.5, LAM) for k in range(60)])
    assert np.array_equal(eps > 0, closes)


def test_hard_contacts_give_a_flat_hull_and_epsilon_zero():
    p, n, c = pair()  # without torsion the 6-D hull is flat: QhullError is caught
    assert ferrari_canny_l1(p, n, c, 0.5, LAM, contact_radius=0.0) == 0.0


def test_epsilon_of_the_unmerged_hull_is_the_merged_hulls(monkeypatch):
    rng = np.random.default_rng(7)
    p, n, c = random_grasps(rng, 40)
    closing = np.flatnonzero(force_closure(p, n, 0.5))
    fast = [ferrari_canny_l1(p[k], n[k], c[k], 0.5, LAM) for k in closing]
    # every hull with Qhull's merging, scipy's default options
    monkeypatch.setattr(
        metrics, "ConvexHull", lambda points, qhull_options=None: ConvexHull(points)
    )
    merged = [ferrari_canny_l1(p[k], n[k], c[k], 0.5, LAM) for k in closing]
    assert len(closing) > 10
    assert fast == pytest.approx(merged, rel=1e-9)


def test_a_hull_that_needs_merging_is_built_merged(monkeypatch):
    p, n, c = pair(off_deg=10.0)
    expected = ferrari_canny_l1(p, n, c, 0.5, LAM)

    def no_unmerged(points, qhull_options=None):
        if qhull_options == "Q0":  # as Qhull does on a precision error without merging
            raise QhullError("QH6271 qhull topology error")
        return ConvexHull(points, qhull_options=qhull_options)

    monkeypatch.setattr(metrics, "ConvexHull", no_unmerged)
    assert expected > 0
    assert ferrari_canny_l1(p, n, c, 0.5, LAM) == pytest.approx(expected, rel=1e-9)


# --- invariance and batch agreement --------------------------------------------------------


def test_all_metrics_invariant_under_rigid_motions():
    rng = np.random.default_rng(6)
    p, n, c = random_grasps(rng, 30)
    cases = [(p[k], n[k], c[k]) for k in range(30)]
    cases += [
        pair(),
        pair(off_deg=30.0, tilt="skew"),
        (pair()[0], pair()[1], np.array([0.0, 0.01, 0.02])),
    ]  # centre off the axis
    for pk, nk, ck in cases:
        rot, shift = rotation(rng), rng.normal(0.0, 0.5, 3)
        before = grasp_metrics(pk, nk, ck, 0.6, LAM)
        after = grasp_metrics(pk @ rot.T + shift, nk @ rot.T, rot @ ck + shift, 0.6, LAM)
        for key, value in before.items():
            if value is None:
                assert after[key] is None
            else:
                assert after[key] == pytest.approx(value, abs=1e-9), key


def test_batch_functions_agree_with_single_calls():
    rng = np.random.default_rng(7)
    p, n, c = random_grasps(rng, 40)
    angles, closes = closure_angles(p, n), force_closure(p, n, 0.5)
    margins, scores = closure_margin(p, n, 0.5), friction_score(p, n)
    assert angles.shape == closes.shape == margins.shape == scores.shape == (40,)
    assert closes.dtype == bool
    for k in range(40):
        assert closure_angles(p[k], n[k]) == angles[k]
        assert force_closure(p[k], n[k], 0.5) == closes[k]
        assert friction_score(p[k], n[k]) == scores[k]
        m = grasp_metrics(p[k], n[k], c[k], 0.5, LAM)
        assert m["force_closure"] == float(closes[k])
        assert m["closure_margin_deg"] == pytest.approx(np.degrees(margins[k]), abs=1e-12)
        assert m["friction_score"] == (None if np.isinf(scores[k]) else scores[k])
    assert closure_angles(p[:0], n[:0]).shape == (0,)


def test_grasp_metrics_is_json_ready():
    for grasp in (pair(), pair(off_deg=60.0)):
        m = grasp_metrics(*grasp, 0.5, LAM)
        assert set(m) == KEYS
        assert all(v is None or type(v) is float for v in m.values())
        json.dumps(m, allow_nan=False)


# --- degenerate inputs --------------------------------------------------------------------


def degenerate_cases():
    p, n, c = pair()
    coincident = (np.array([[0.01, 0.0, 0.0]] * 2), n, c)
    zero_normal = (p, np.array([[0.0, 0.0, 0.0], n[1]]), c)
    both_zero = (p, np.zeros((2, 3)), c)
    return {"coincident": coincident, "zero_normal": zero_normal, "both_zero": both_zero}


@pytest.mark.parametrize("name", ["coincident", "zero_normal", "both_zero"])
def test_degenerate_grasps_do_not_close_and_do_not_warn(name):
    p, n, c = degenerate_cases()[name]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert closure_angles(p, n) == np.pi
        assert not force_closure(p, n, 1.0)
        assert friction_score(p, n) == np.inf
        assert ferrari_canny_l1(p, n, c, 1.0, LAM) == 0.0
        m = grasp_metrics(p, n, c, 1.0, LAM)
    assert m["force_closure"] == 0.0 and m["friction_score"] is None and m["epsilon"] == 0.0
    assert m["closure_margin_deg"] == pytest.approx(45.0 - 180.0)
    # One contact location, or a contact that pushes nowhere: G loses rank.
    assert m["msv"] == pytest.approx(0.0, abs=1e-12)
    assert m["gii"] == pytest.approx(0.0, abs=1e-12)


def test_zero_normal_contact_transmits_nothing():
    p, n, c = degenerate_cases()["zero_normal"]
    g = soft_finger_grasp_matrix(p, n, c, LAM)
    assert not g[:, :4].any()
    assert svd_metrics(g)["vew"] == 0.0


def test_non_finite_rows_in_a_batch_do_not_close():
    p, n, _ = pair()
    pb = np.stack([p, p, p])
    nb = np.stack([n, n, n])
    pb[1, 0, 0] = np.inf
    pb[1, 1, 0] = np.inf
    nb[2, 1, 2] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.array_equal(force_closure(pb, nb, 0.5), [True, False, False])
        assert np.array_equal(closure_angles(pb, nb)[1:], [np.pi, np.pi])


def test_bad_arguments_raise():
    p, n, c = pair()
    with pytest.raises(ValueError):
        closure_angles(p[:, :2], n[:, :2])
    with pytest.raises(ValueError):
        closure_angles(p, n[None])
    with pytest.raises(ValueError):
        force_closure(p, n, -0.1)
    with pytest.raises(ValueError):
        grasp_metrics(p, n, c[:2], 0.5, LAM)
    with pytest.raises(ValueError):
        grasp_metrics(p, np.full((2, 3), np.nan), c, 0.5, LAM)
    with pytest.raises(ValueError):
        soft_finger_grasp_matrix(p, n, c, 0.0)
    with pytest.raises(ValueError):
        ferrari_canny_l1(p, n, c, 0.5, LAM, edges=2)


def test_friction_levels_are_graspnets():
    assert FRICTION_LEVELS == (0.2, 0.4, 0.6, 0.8, 1.0, 1.2)
