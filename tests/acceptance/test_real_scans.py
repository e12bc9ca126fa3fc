"""Acceptance on real scans (../shared/data/real, described in its SOURCES.md).

Those files are never copied into the repository; every test here skips when the folder is
absent. The pipeline downsamples with a 3 mm voxel grid, so found objects are compared with
reference clouds by distance (a point "lies on" a reference when one is within 5 mm), not by
identity.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from tests.helpers import (
    band_points,
    describe_objects,
    finite_points,
    nn_distance,
    object_points,
    real_glob,
    real_path,
    run,
    share_within,
)

pytestmark = pytest.mark.slow  # the whole pipeline on whole scenes: `make test-fast` skips it

NEAR = 0.005  # metres: a point lies on a reference cloud when one of its points is this close


# ----------------------------------------------------------------------- the mug


def test_mug_gets_a_grasp_on_its_rim():
    scene = run(str(real_path("pcl", "table_scene_mug_stereo_textured.pcd")))
    assert scene.status == "ok", describe_objects(scene)
    seen = []
    for obj in scene.objects:
        if obj.top is None or not obj.grasps:
            continue
        d = nn_distance(obj.grasps[0].contacts, band_points(scene, obj))
        seen.append((obj.id, round(obj.top.height, 4), np.round(d * 1e3, 2).tolist()))
        if 0.08 <= obj.top.height <= 0.12 and (d <= NEAR).all():
            return
    pytest.fail(
        "no object with a top at mug height (0.08-0.12 m) whose grasp contacts lie "
        f"within {NEAR * 1e3:g} mm of its top band; (id, top height, contact distances "
        f"mm): {seen}\n{describe_objects(scene)}"
    )


# ----------------------------------------------------------------------- one object, one cluster


def assert_found_as_one_cluster(
    scene, gt: np.ndarray, coverage: float = 0.90, purity: float = 0.90, stray: float = 0.05
) -> None:
    """Exactly one found object lies mostly on the ground-truth cloud `gt`; it covers at
    least `coverage` of the gt points and at least `purity` of its own points lie on them;
    no other object holds more than `stray` of the gt points."""
    assert scene.objects, describe_objects(scene)
    own_on_gt = [share_within(object_points(scene, o), gt, NEAR) for o in scene.objects]
    gt_covered = [share_within(gt, object_points(scene, o), NEAR) for o in scene.objects]
    table = "\n".join(
        f"  object {o.id}: {len(o.index)} points, {own:.1%} on the gt, covers {cov:.1%} of it"
        for o, own, cov in zip(scene.objects, own_on_gt, gt_covered)
    )
    mostly = [k for k, own in enumerate(own_on_gt) if own > 0.5]
    assert len(mostly) == 1, f"{len(mostly)} objects lie mostly on the gt object:\n{table}"
    k = mostly[0]
    assert gt_covered[k] >= coverage, f"object {k} covers too little of the gt:\n{table}"
    assert own_on_gt[k] >= purity, f"object {k} holds too much else:\n{table}"
    others = [c for j, c in enumerate(gt_covered) if j != k]
    assert all(c <= stray for c in others), f"the gt object is shared:\n{table}"


@pytest.mark.parametrize("name", real_glob("graspnet6dof", "*_scene.pcd"))
def test_graspnet_object_is_one_cluster(name):
    scene_path = real_path("graspnet6dof", name)
    gt = finite_points(str(real_path("graspnet6dof", name.replace("_scene.pcd", "_object_gt.pcd"))))
    scene = run(str(scene_path))
    assert scene.status == "ok", describe_objects(scene)
    assert_found_as_one_cluster(scene, gt)


def test_milk_carton_is_found():
    scene = run(str(real_path("pcl", "milk_cartoon_all_small_clorox.pcd")))
    carton = finite_points(str(real_path("pcl", "milk.pcd")))
    assert scene.status == "ok", describe_objects(scene)
    hits = [
        (
            o.id,
            share_within(carton, object_points(scene, o), NEAR),
            share_within(object_points(scene, o), carton, NEAR),
        )
        for o in scene.objects
    ]
    assert any(cov >= 0.90 and own >= 0.90 for _, cov, own in hits), (
        f"(object, share of milk.pcd covered, share of its points on milk.pcd): {hits}"
    )


# ----------------------------------------------------------------------- nothing to grasp


@pytest.mark.parametrize(
    "parts",
    [
        ("pcl", "negatives", "office1.pcd"),
        ("pcl", "negatives", "five_people.pcd"),
        ("pcl", "sac_plane_test.pcd"),
    ],
    ids=["office1", "five_people", "sac_plane_test"],
)
def test_negative_scene_has_no_grasps_and_says_why(parts):
    scene = run(str(real_path(*parts)))
    grasps = sum(len(o.grasps) for o in scene.objects or ())
    assert grasps == 0, describe_objects(scene)
    assert scene.status != "ok"
    assert re.fullmatch(r"no_[a-z_]+: \S.*", scene.status), scene.status


# ---------------------------------------------------------------------- a still scene, three frames


def grabber_frames():
    names = real_glob("pcl", "grabber_frame_*.pcd")
    return [run(str(real_path("pcl", n))) for n in names]


def frame_objects(scene, whole_only: bool = False):
    """(centroid, top height, id) of the objects with a top; `whole_only`: only the objects
    seen whole, i.e. none of their pixels within 10 px of the border of the valid image."""
    width = scene.cloud.width
    rows, cols = np.divmod(scene.cloud.index, width)
    lo, hi = (rows.min(), cols.min()), (rows.max(), cols.max())
    found = []
    for obj in scene.objects:
        if obj.top is None:
            continue
        r, c = rows[obj.index], cols[obj.index]
        inside = (
            r.min() - lo[0] >= 10
            and c.min() - lo[1] >= 10
            and hi[0] - r.max() >= 10
            and hi[1] - c.max() >= 10
        )
        if whole_only and not inside:
            continue
        found.append((object_points(scene, obj).mean(axis=0), obj.top.height, obj.id))
    return found


def disagreements(frames, match: float = 0.05, height: float = 0.01) -> list[str]:
    """Objects of the first frame without a match (nearest centroid within `match`) with a
    top height within `height` in every other frame, and count differences."""
    problems = []
    counts = [len(f) for f in frames]
    if len(set(counts)) > 1:
        problems.append(f"object counts per frame {counts}")
    for centre, top, oid in frames[0]:
        for k, other in enumerate(frames[1:], start=1):
            d = [np.linalg.norm(centre - c) for c, _, _ in other]
            j = int(np.argmin(d))
            if d[j] > match:
                problems.append(
                    f"frame 0 object {oid} at {np.round(centre, 3).tolist()}: no "
                    f"object within {match} m in frame {k} (nearest {d[j]:.3f} m)"
                )
            elif abs(other[j][1] - top) > height:
                problems.append(
                    f"frame 0 object {oid} at {np.round(centre, 3).tolist()}: top "
                    f"{top:.4f} m, frame {k} object {other[j][2]}: "
                    f"{other[j][1]:.4f} m"
                )
    return problems


def test_grabber_frames_agree_on_the_objects_seen_whole():
    # The laptop and the box; objects cut by the image border are left out.
    scenes = grabber_frames()
    frames = [frame_objects(s, whole_only=True) for s in scenes]
    assert all(len(f) >= 2 for f in frames), [len(f) for f in frames]
    problems = disagreements(frames)
    assert not problems, "\n".join(problems)


# ----------------------------------------------------------------------- PCL's own clusters


# PCL's cluster extraction tutorial: RANSAC plane 0.02 m, Euclidean clusters 0.02 m,
# 100-25000 points, on the 1 cm voxel grid (so no downsampling of ours). PCL has no height
# limit and drops the points within 0.02 m of each plane it removes.
LMS400 = (
    "crop.z_min=-2",
    "crop.z_max=0",
    "downsample.enabled=false",
    "table.distance_threshold=0.02",
    "cluster.tolerance=0.02",
    "cluster.min_points=100",
    "cluster.max_points=25000",
    "cluster.min_height=0.02",
    "cluster.max_height=null",
)


def lms400_scene(planes: int, *more: str):
    ref = "pcl_reference"
    scene = run(
        str(real_path(ref, "table_scene_lms400_downsampled.pcd")),
        None,
        LMS400 + (f"table.planes={planes}",) + more,
    )
    clusters = [
        finite_points(str(real_path(ref, "cluster_extraction", f"cloud_cluster_{k}.pcd")))
        for k in range(5)
    ]
    # PCL's second plane (the first is the floor, the largest plane, 0.7 m below it).
    plane = finite_points(str(real_path(ref, "extract_indices", "table_scene_lms400_plane_1.pcd")))
    centre = plane.mean(axis=0)
    normal = np.linalg.svd(plane - centre, full_matrices=False)[2][2]
    normal = normal if normal @ -centre > 0 else -normal  # towards the sensor: up
    return scene, clusters, (normal, -normal @ centre)


@pytest.fixture(scope="module")
def lms400():
    """The default: the table standing on the floor is found as the table."""
    return lms400_scene(planes=2)


@pytest.fixture(scope="module")
def lms400_floor():
    """The report's single largest plane: here the floor, as PCL's first plane, and its
    clusters: everything above that plane (what stands on the table top floats above the
    floor, and would be set aside)."""
    return lms400_scene(
        1, "cluster.on_table=false", "cluster.footprint_split=false", "cluster.feet=false"
    )


def centroid_matches(scene, clusters) -> list[tuple[int, int, int, float]]:
    """(PCL cluster, its size, nearest object of ours by centroid, distance)."""
    ours = [object_points(scene, o).mean(axis=0) for o in scene.objects]
    out = []
    for k, c in enumerate(clusters):
        d = [np.linalg.norm(c.mean(axis=0) - o) for o in ours]
        j = int(np.argmin(d))
        out.append((k, len(c), scene.objects[j].id, round(float(d[j]), 4)))
    return out


def test_lms400_no_pcl_cluster_is_split(lms400_floor):
    scene, clusters, _ = lms400_floor
    assert scene.status == "ok", describe_objects(scene)
    for k, c in enumerate(clusters):
        shares = [share_within(c, object_points(scene, o), 0.001) for o in scene.objects]
        assert max(shares) >= 0.95, (
            f"PCL cluster {k} ({len(c)} points) is spread over our "
            f"objects: {np.round(shares, 3).tolist()}"
        )


def test_lms400_clusters_clear_of_the_table_plane_match_pcl(lms400_floor):
    # PCL removed the points within 0.02 m of its second plane (the table top) as well; the
    # clusters that plane did not cut must come out the same here.
    scene, clusters, (normal, offset) = lms400_floor
    clear = [k for k, c in enumerate(clusters) if np.abs(c @ normal + offset).min() > 0.03]
    assert clear, "every PCL cluster touches the table plane"
    matches = centroid_matches(scene, clusters)
    for k in clear:
        _, size, oid, dist = matches[k]
        ours = next(o for o in scene.objects if o.id == oid)
        assert dist <= 0.02 and abs(len(ours.index) - size) <= 0.1 * size, (
            f"PCL cluster {k} ({size} points): nearest object {oid} ({len(ours.index)} points) "
            f"at {dist} m\n{describe_objects(scene)}"
        )


def test_lms400_object_on_the_table_top_is_found(lms400):
    # The objects standing on the table: PCL's clusters above its table plane.
    scene, clusters, (normal, offset) = lms400
    on_top = [k for k, c in enumerate(clusters) if (c @ normal + offset).min() > 0.0]
    assert on_top, "no PCL cluster stands on the table top"
    matches = centroid_matches(scene, clusters)
    table = scene.table
    note = (
        f"our table plane: normal {np.round(table.normal, 3).tolist()}, "
        f"{len(table.inliers)} inliers; PCL's table plane: normal "
        f"{np.round(normal, 3).tolist()}, {abs(offset - table.offset):.3f} m offset apart"
    )
    bad = [matches[k] for k in on_top if matches[k][3] > 0.02]
    assert not bad, (
        f"(PCL cluster, size, nearest object of ours, centroid distance m): "
        f"{bad}\nall: {matches}\n{note}\n{describe_objects(scene)}"
    )


def test_lms400_table_is_the_table_top_not_the_floor(lms400):
    scene, clusters, (normal, offset) = lms400
    table = scene.table
    assert np.degrees(np.arccos(min(1.0, table.normal @ normal))) < 2
    assert abs(table.offset - offset) < 0.01
    # what stands on the floor, below the table top, is not an object on the table
    below = [k for k, c in enumerate(clusters) if (c @ normal + offset).max() < 0.0]
    ours = [object_points(scene, o).mean(axis=0) for o in scene.objects]
    for k in below:
        centre = clusters[k].mean(axis=0)
        assert all(np.linalg.norm(centre - o) > 0.05 for o in ours), k


# ----------------------------------------------------------------------- executable grasps


def assert_executable_or_explained(scene, obj) -> None:
    """The object has grasps in force closure whose fingers and hand hold no point of the
    scan other than the object's own (all of the scan's finite points, not the downsampled
    ones the pipeline used), or a status that says why it has none."""
    if not obj.grasps:
        assert re.fullmatch(r"no_grasp: \S.*", obj.status), obj.status
        return
    from topgrasp.algorithms.collision import collisions
    from topgrasp.config import resolve
    from topgrasp.io.clouds import read_cloud

    cloud = read_cloud(scene.source.path).cloud
    points = cloud.points[np.isfinite(cloud.points).all(axis=1)]
    own = object_points(scene, obj)
    others = points[nn_distance(points, own) > 0.004]  # the object's own points, full density
    for g in obj.grasps:
        assert g.metrics["force_closure"] == 1.0
        hits = collisions(
            others,
            g.center[None],
            g.approach[None],
            g.closing[None],
            np.array([g.width]),
            np.array([g.depth]),
            resolve().gripper,
            clearance=0.0,
        )
        assert hits[0] == 0, (obj.id, g.method, g.width, int(hits[0]))


def test_mug_gets_an_executable_grasp():
    scene = run(str(real_path("pcl", "table_scene_mug_stereo_textured.pcd")))
    (mug,) = [o for o in scene.objects if o.top is not None and 0.08 <= o.top.height <= 0.12]
    assert mug.grasps, mug.status
    assert_executable_or_explained(scene, mug)


@pytest.mark.parametrize("name", real_glob("graspnet6dof", "*_scene.pcd"))
def test_graspnet_object_gets_an_executable_grasp(name):
    scene = run(str(real_path("graspnet6dof", name)))
    (obj,) = scene.objects
    assert obj.grasps, obj.status
    assert_executable_or_explained(scene, obj)


def test_milk_carton_gets_an_executable_grasp_or_says_why():
    scene = run(str(real_path("pcl", "milk_cartoon_all_small_clorox.pcd")))
    carton = finite_points(str(real_path("pcl", "milk.pcd")))
    (obj,) = [o for o in scene.objects if share_within(object_points(scene, o), carton, NEAR) > 0.9]
    assert_executable_or_explained(scene, obj)


# ----------------------------------------------------------------------- touching objects


@pytest.mark.parametrize("name", ["learn17", "learn20", "learn21", "learn23"])
def test_stacked_boxes_are_split_at_the_crease_between_them(name):
    """mOSD's stacked boxes touch, so they are one Euclidean cluster; the concave crease where
    one stands on the other separates them (cluster.crease_angle), as the labels do."""
    from topgrasp.config import resolve
    from topgrasp.eval.runner import evaluate_scan

    path = real_path("mosd", "learn", "stacked", f"{name}.pcd")
    split = evaluate_scan(path, path.parent, resolve())["scores"]
    whole = evaluate_scan(path, path.parent, resolve(None, ["cluster.crease_angle=null"]))
    assert split["n_pred"] == split["n_gt"] and split["under_segmented"] == 0, split
    assert split["f_measure"] > 0.95, split
    assert whole["scores"]["under_segmented"] >= 1  # without the creases: merged


def test_an_object_scanned_without_a_table_is_warned_about():
    """GPD's krylon.pcd is one spray can, no table: the seed preset's largest plane is a face
    of the can, and the rest of it the one object (status ok); the warning says so."""
    path = str(real_path("gpd", "krylon.pcd"))
    scene = run(path, "configs/seed-pcl.yaml")
    assert scene.status == "ok"
    assert any("smaller than the footprints of what stands on it" in w for w in scene.warnings), (
        scene.warnings
    )
    assert not any(
        "smaller than the footprints" in w
        for w in run(str(real_path("pcl", "table_scene_mug_stereo_textured.pcd"))).warnings
    )
