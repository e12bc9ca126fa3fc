"""The report's grasp-matrix metrics (docs/grasp-quality.md section 1) on known answers."""

import numpy as np
import pytest

from topgrasp.algorithms.seed_metrics import seed_grasp_matrix, seed_metrics

SQRT2 = np.sqrt(2.0)


def unit(angle):
    return np.array([np.cos(angle), np.sin(angle)])


def antipodal(a, angle=0.0, com=(0.0, 0.0)):
    d = unit(angle)
    contacts = np.array([com + a * d, com - a * d])
    return contacts, np.array([d, -d]), np.asarray(com, float)


def test_hand_computed_case():
    # r1 = (0.03, 0), r2 = (0, 0.04): G = [P1^T H, P2^T H] written out by hand.
    contacts = np.array([[0.03, 0.0], [0.0, 0.04]])
    normals = np.array([[1.0, 0.0], [0.0, 1.0]])
    g = seed_grasp_matrix(contacts, normals, np.zeros(2))
    expected = np.array([[1, 0, 0, 1, 0, 0], [0, 1, 0, 0, 1, 0], [0, 0.03, 0, -0.04, 0, 0]])
    assert g.shape == (3, 6)
    assert np.allclose(g, expected, atol=1e-15)
    # G G^T = [[2, 0, -0.04], [0, 2, 0.03], [-0.04, 0.03, 0.0025]]: eigenvalue 2 (the vector
    # (0.03, 0.04, 0)), and the roots of l^2 - 2.0025 l + 0.0025 = 0.
    small = (2.0025 - np.sqrt(2.0025**2 - 0.01)) / 2
    large = (2.0025 + np.sqrt(2.0025**2 - 0.01)) / 2
    m = seed_metrics(contacts, normals, np.zeros(2))
    assert set(m) == {"seed_msv", "seed_vew", "seed_gii"}
    assert m["seed_msv"] == pytest.approx(np.sqrt(small), rel=1e-12)
    assert m["seed_vew"] == pytest.approx(np.sqrt(0.005), rel=1e-12)  # sqrt(det G G^T)
    assert m["seed_gii"] == pytest.approx(np.sqrt(small / large), rel=1e-12)


@pytest.mark.parametrize("seed", range(10))
def test_one_singular_value_is_exactly_sqrt2(seed):
    rng = np.random.default_rng(seed)
    contacts, normals = rng.normal(0, 0.1, (2, 2)), rng.normal(size=(2, 2))
    com = rng.normal(0, 0.1, 2)
    sigma = np.linalg.svd(seed_grasp_matrix(contacts, normals, com), compute_uv=False)
    assert np.min(np.abs(sigma - SQRT2)) < 1e-12
    assert sigma.min() > 0  # rank 3: the code's G, not the doc's literal [G_1 G_2]


@pytest.mark.parametrize("a", [0.01, 0.0265, 0.05, 0.098])
@pytest.mark.parametrize("angle", [0.0, 0.7, 2.0])
def test_antipodal_contacts_reduce_to_q(a, angle):
    contacts, normals, com = antipodal(a, angle, com=(0.2, -0.4))
    q = np.sum((contacts - com) ** 2)
    sigma = np.linalg.svd(seed_grasp_matrix(contacts, normals, com), compute_uv=False)
    assert np.allclose(np.sort(sigma), np.sort([SQRT2, SQRT2, np.sqrt(2 * a**2)]), rtol=1e-12)
    m = seed_metrics(contacts, normals, com)
    assert m["seed_msv"] == pytest.approx(np.sqrt(q), rel=1e-12)
    assert m["seed_vew"] == pytest.approx(2 * np.sqrt(q), rel=1e-12)
    assert m["seed_gii"] == pytest.approx(np.sqrt(q / 2), rel=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_normal_angles_cancel_out(seed):
    rng = np.random.default_rng(seed)
    contacts, com = rng.normal(0, 0.05, (2, 2)), rng.normal(0, 0.01, 2)
    base = seed_metrics(contacts, np.array([[1.0, 0.0], [-1.0, 0.0]]), com)
    g0 = seed_grasp_matrix(contacts, np.array([[1.0, 0.0], [-1.0, 0.0]]), com)
    for _ in range(5):
        normals = np.array([unit(t) for t in rng.uniform(-np.pi, np.pi, 2)])
        normals *= rng.uniform(0.1, 3.0, (2, 1))  # only the angle matters
        assert np.allclose(seed_grasp_matrix(contacts, normals, com), g0, atol=1e-15)
        m = seed_metrics(contacts, normals, com)
        for key in base:
            assert m[key] == pytest.approx(base[key], rel=1e-12)


# The report's printed values (Fig. 14, PCL implementation), docs/grasp-quality.md.
REPORT = {
    "cube": (0.070018, 0.140037, 0.049511),
    "can": (0.037392, 0.074785, 0.026440),
    "bowl": (0.136918, 0.273837, 0.096815),
}


@pytest.mark.parametrize(
    "name,a,approx_msv", [("cube", 0.05, 0.0707), ("can", 0.0265, 0.0375), ("bowl", 0.098, 0.1386)]
)
def test_report_scale(name, a, approx_msv):
    m = seed_metrics(*antipodal(a))
    assert m["seed_msv"] == pytest.approx(a * SQRT2, rel=1e-12)
    assert m["seed_msv"] == pytest.approx(approx_msv, abs=5e-5)
    # The report's contacts sat a point spacing or so inside the ideal edge: within 1.5%.
    for key, reported in zip(("seed_msv", "seed_vew", "seed_gii"), REPORT[name]):
        assert m[key] == pytest.approx(reported, rel=0.015)


def test_report_values_obey_the_identities():
    for msv, vew, gii in REPORT.values():
        assert vew == pytest.approx(2 * msv, rel=1e-4)  # printed to 6 decimals
        assert gii == pytest.approx(msv / SQRT2, rel=1e-4)


def test_non_finite_input_gives_nan_and_bad_shapes_raise():
    contacts, normals, com = antipodal(0.05)
    m = seed_metrics(contacts, normals, np.array([np.nan, 0.0]))
    assert set(m) == {"seed_msv", "seed_vew", "seed_gii"}
    assert all(np.isnan(v) for v in m.values())
    with pytest.raises(ValueError):
        seed_metrics(contacts[:1], normals[:1], com)
    with pytest.raises(ValueError):
        seed_grasp_matrix(contacts, normals, np.zeros(3))
