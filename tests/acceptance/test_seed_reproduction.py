"""Acceptance: the seed report's method is reproduced on the synthetic replica of its world.

docs: docs/grasp-quality.md section 1 (the report's printed metric values).
Objects are matched to the ground truth by the label most of their points carry
(cloud.labels[obj.index]; the PLY's label is 1 = table, 20 + 10 k = object k).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.helpers import CONFIGS, SAMPLES, describe_objects, majority_label, nn_distance, run
from topgrasp.io.clouds import read_cloud

pytestmark = pytest.mark.slow  # the whole pipeline on whole scenes: `make test-fast` skips it

SEED_WORLD = str(SAMPLES / "seed_world.ply")
BANANA_WORLD = str(SAMPLES / "seed_world_banana.ply")
PRESETS = {
    "pcl": str(CONFIGS / "seed-pcl.yaml"),
    "alphashape": str(CONFIGS / "seed-alphashape.yaml"),
}

# The report's printed values (Figures 14 and 16), per implementation and object.
REPORT = {
    "pcl": {
        "bowl": {"seed_msv": 0.136918, "seed_vew": 0.273837, "seed_gii": 0.096815},
        "wood_cube": {"seed_msv": 0.070018, "seed_vew": 0.140037, "seed_gii": 0.049511},
        "can": {"seed_msv": 0.037392, "seed_vew": 0.074785, "seed_gii": 0.026440},
    },
    "alphashape": {
        "bowl": {"seed_msv": 0.135932, "seed_vew": 0.271863, "seed_gii": 0.096118},
        "wood_cube": {"seed_msv": 0.070018, "seed_vew": 0.140036, "seed_gii": 0.049510},
        "can": {"seed_msv": 0.037419, "seed_vew": 0.074837, "seed_gii": 0.026459},
    },
}
TOLERANCE = 0.05  # relative

CONTACT_RADIUS = 0.003  # a contact this close to a banana point touches the banana


def ground_truth(ply: str) -> dict[str, int]:
    """Object name -> label, from <name>.gt.json next to the PLY."""
    gt = json.loads((SAMPLES / f"{Path(ply).stem}.gt.json").read_text())
    return {o["name"]: int(o["label"]) for o in gt["objects"]}


def objects_by_name(scene, names: dict[str, int]) -> dict:
    """Ground-truth name -> the found object whose points mostly carry its label."""
    by_label = {label: name for name, label in names.items()}
    found = {}
    for obj in scene.objects:
        label, _ = majority_label(scene, obj)
        if label in by_label:
            found.setdefault(by_label[label], []).append(obj)
    return found


# ----------------------------------------------------------------------- seed world


@pytest.fixture(scope="module", params=sorted(PRESETS))
def preset_scene(request):
    return request.param, run(SEED_WORLD, PRESETS[request.param])


def test_seed_presets_find_exactly_the_three_objects(preset_scene):
    preset, scene = preset_scene
    names = ground_truth(SEED_WORLD)
    assert scene.status == "ok", describe_objects(scene)
    assert len(scene.objects) == 3, f"{preset}: {describe_objects(scene)}"
    majority = [majority_label(scene, obj) for obj in scene.objects]
    assert sorted(label for label, _ in majority) == sorted(names.values()), (
        f"{preset}: majority labels {majority}, ground truth {names}"
    )


@pytest.mark.parametrize("name", ["bowl", "wood_cube", "can"])
def test_seed_metrics_match_the_report(preset_scene, name):
    preset, scene = preset_scene
    found = objects_by_name(scene, ground_truth(SEED_WORLD)).get(name, [])
    assert len(found) == 1, f"{preset}: {name} found {len(found)} times\n{describe_objects(scene)}"
    obj = found[0]
    assert len(obj.grasps) == 1, f"{preset}: {name} has no grasp (status {obj.status!r})"
    metrics = obj.grasps[0].metrics
    errors = {k: (metrics[k], v, metrics[k] / v - 1.0) for k, v in REPORT[preset][name].items()}
    summary = ", ".join(
        f"{k} {ours:.6f} vs report {want:.6f} ({err:+.2%})"
        for k, (ours, want, err) in errors.items()
    )
    assert all(abs(err) <= TOLERANCE for _, _, err in errors.values()), (
        f"{preset} {name}: {summary}"
    )


def test_seed_method_grasps_all_three_objects():
    scene = run(SEED_WORLD, None, ("grasp.method=seed",))
    names = ground_truth(SEED_WORLD)
    found = objects_by_name(scene, names)
    assert scene.status == "ok"
    assert len(scene.objects) == 3, describe_objects(scene)
    for name in names:
        objs = found.get(name, [])
        assert len(objs) == 1, f"{name} found {len(objs)} times\n{describe_objects(scene)}"
        assert len(objs[0].grasps) >= 1, f"{name}: no grasp, status {objs[0].status!r}"
        for g in objs[0].grasps:  # every metric has a value; friction_score none only
            # where no friction closes the grasp (the seed's pinch of the bowl's rim)
            closes = g.metrics["force_closure"]
            values = {
                k: v
                for k, v in g.metrics.items()
                if not (k == "friction_score" and v is None and not closes)
            }
            assert np.isfinite(list(values.values())).all(), g.metrics


def test_default_gripper_grasps_can_and_bowl_and_says_the_cube_is_too_wide():
    scene = run(SEED_WORLD)
    found = objects_by_name(scene, ground_truth(SEED_WORLD))
    for name in ("can", "bowl"):
        (obj,) = found[name]
        assert obj.grasps and all(g.metrics["force_closure"] == 1.0 for g in obj.grasps), name
    (cube,) = found["wood_cube"]
    assert not cube.grasps
    assert cube.status.startswith("no_grasp: ") and "0.085" in cube.status, cube.status


# ----------------------------------------------------------------------- banana


def banana_contact_distances(scene) -> np.ndarray:
    """Distances of the banana grasp's two contacts to the nearest banana point of the
    ORIGINAL file (read with read_cloud, all points labelled as the banana)."""
    label = ground_truth(BANANA_WORLD)["banana"]
    cloud = read_cloud(BANANA_WORLD).cloud
    banana = cloud.points[(cloud.labels == label) & np.isfinite(cloud.points).all(axis=1)]
    found = objects_by_name(scene, {"banana": label}).get("banana", [])
    assert len(found) == 1, f"banana found {len(found)} times\n{describe_objects(scene)}"
    obj = found[0]
    assert len(obj.grasps) >= 1, f"the banana has no grasp (status {obj.status!r})"
    return nn_distance(obj.grasps[0].contacts, banana)


@pytest.mark.parametrize(
    "setting",
    [("grasp.method=seed", "hull.backend=concave", "hull.ratio=0.1"), ("grasp.method=seed",), ()],
    ids=["seed-concave", "seed-pcl", "default"],
)
def test_banana_grasp_contacts_touch_the_banana(setting):
    scene = run(BANANA_WORLD, None, setting)
    d = banana_contact_distances(scene)
    assert bool((d <= CONTACT_RADIUS).all()), (
        f"banana contacts {np.round(d * 1e3, 2).tolist()} mm from the nearest banana point; "
        f"both must be within {CONTACT_RADIUS * 1e3:g} mm"
    )


def test_report_convex_banana_outline_puts_a_contact_in_the_air():
    # The report's failure: alphashape with alpha = 0.01 is practically a convex hull, so
    # the outline bridges the banana's inner curve and one contact lands beside the fruit.
    scene = run(BANANA_WORLD, PRESETS["alphashape"])
    d = banana_contact_distances(scene)
    assert bool((d > CONTACT_RADIUS).any()), (
        f"expected the report's failure (a contact off the banana), got contacts "
        f"{np.round(d * 1e3, 2).tolist()} mm from it"
    )


def test_default_banana_grasps_are_in_force_closure_on_the_banana():
    scene = run(BANANA_WORLD)
    label = ground_truth(BANANA_WORLD)["banana"]
    (banana,) = objects_by_name(scene, {"banana": label})["banana"]
    cloud = read_cloud(BANANA_WORLD).cloud
    points = cloud.points[(cloud.labels == label) & np.isfinite(cloud.points).all(axis=1)]
    assert banana.grasps, banana.status
    for g in banana.grasps:
        assert g.metrics["force_closure"] == 1.0 and g.metrics["epsilon"] > 0
        assert (nn_distance(g.contacts, points) <= CONTACT_RADIUS).all()
