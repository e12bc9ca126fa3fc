"""grasp: grasp points on each outline, the report's method in both its variants.

Contact 0 is the outline point nearest to the centre; contact 1 is its mirror through the
centre, found by nearest-vertex look-up ('nearest_vertex', the report's PCL variant) or by
intersecting the reflected line with the outline ('ray', its shapely variant); see
algorithms/seed_grasp.py. Where the report's code crashed (no opposite crossing, a centre
outside the outline), the object gets a status instead.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from topgrasp.algorithms.planes import from_plane, local_offsets
from topgrasp.algorithms.seed_grasp import CENTER_MODES, OPPOSITE_MODES, grasp_center, seed_grasp
from topgrasp.model import Failed, Grasp
from topgrasp.options import option


@dataclass(frozen=True)
class Config:
    center: str = option("auto", "'centroid': the report's centre, an object whose centroid lies "
                                 "outside its outline gets no grasp; 'auto': the centroid, or the "
                                 "outline's most interior point when the centroid is outside",
                         choices=CENTER_MODES)
    centroid: str = option("points", "the centroid of the top surface's 'points' (the report's "
                                     "PCL variant) or of its outline 'polygon' (alphashape variant)",
                           choices=("points", "polygon"))
    opposite: str = option("ray", "how contact 1 is found: 'nearest_vertex' (PCL variant) or "
                                  "'ray' (shapely variant)", choices=OPPOSITE_MODES)


def run(scene, cfg: Config, ctx):
    up = scene.table.normal
    objects = []
    for obj in scene.objects:
        top = obj.top
        if top is None or top.outline is None:
            objects.append(obj)
            continue
        centroid = (top.centroid2d if cfg.centroid == "points"
                    else np.array(top.outline.centroid.coords[0]))
        found = grasp_center(top.outline, centroid, cfg.center)
        if isinstance(found, Failed):
            objects.append(replace(obj, status=f"no_grasp: {found.reason}"))
            continue
        contacts = seed_grasp(top.outline, found, cfg.opposite)
        if not contacts:
            objects.append(replace(obj, status=f"no_grasp: {contacts.reason}"))
            continue
        grasp = lift_grasp("seed", contacts.contacts, contacts.normals, top,
                           scene.cloud.points[top.plane.inliers], up)
        objects.append(replace(obj, grasps=(grasp,)))
    return replace(scene, objects=tuple(objects))


def lift_grasp(method: str, contacts2d, normals2d, top, band_points, up) -> Grasp:
    """A Grasp in the input frame from 2-D contacts and normals in a top surface's frame.

    band_points : (K, 3) the top surface's points, whose local height puts each contact on
    the object rather than on the fitted plane above a curved top.
    """
    frame = top.plane.frame
    normal = frame[:3, 2]
    lift = local_offsets(top.points2d, (band_points - frame[:3, 3]) @ normal, contacts2d)
    contacts = from_plane(contacts2d, frame) + lift[:, None] * normal
    normals = normals2d @ frame[:3, :2].T
    approach = -up
    closing = contacts[1] - contacts[0]
    closing = closing - (closing @ approach) * approach
    closing = closing / np.linalg.norm(closing)
    center = contacts.mean(axis=0)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = (approach, closing,
                                                          np.cross(approach, closing), center)
    return Grasp(method=method, contacts2d=np.asarray(contacts2d, float),
                 normals2d=np.asarray(normals2d, float), contacts=contacts, normals=normals,
                 center=center, width=float(np.linalg.norm(contacts[1] - contacts[0])),
                 approach=approach, closing=closing, pose=pose)
