"""The top face of one object: a plane near its highest points, and the band below it."""

from __future__ import annotations

import numpy as np

from topgrasp.algorithms.planes import PlaneFit, fit_plane, plane_frame, to_plane
from topgrasp.model import Failed, Plane, TopSurface


def find_top_plane(
    points: np.ndarray,
    up: np.ndarray,
    table_offset: float,
    *,
    threshold: float,
    band: float,
    search_depth: float | None,
    max_tilt_deg: float,
    iterations: int,
    seed: int,
    min_points: int,
) -> PlaneFit | Failed:
    """The top plane of one object and the rows of its top band.

    points : (M, 3) the object's points
    up, table_offset : the table plane (up . p + table_offset = height above the table)
    The plane is the report's RANSAC fit (`threshold`), among planes tilted at most
    `max_tilt_deg` from the table (PCL's perpendicular-plane model), so a side face never wins.
    search_depth : only points this far below the object's highest point may carry the top
        plane (None: all of them, as the report did), so a large side face seen obliquely
        cannot crowd out a small lid.
    Returns the plane with its normal oriented like `up` and `inliers` = the band: points
    no more than `band` below the plane (the report's 3 mm band, independent of the sign
    RANSAC returns).
    """
    heights = points @ up + table_offset
    rows = np.arange(len(points))
    if search_depth is not None:
        # A high percentile, not the maximum, so one flying pixel does not set the top.
        top = np.percentile(heights, 99.5)
        rows = rows[heights >= top - search_depth]
    if len(rows) < min_points:
        return Failed(f"only {len(rows)} points near the top, need {min_points}")
    fit = fit_plane(
        np.take(points, rows, axis=0),
        threshold,
        iterations,
        seed,
        axis=up,
        max_angle_deg=max_tilt_deg,
    )
    if not fit:
        return fit
    normal, offset = (
        (fit.normal, fit.offset) if fit.normal @ up >= 0 else (-fit.normal, -fit.offset)
    )
    inband = np.flatnonzero(points @ normal + offset >= -band)
    if len(inband) < min_points:
        return Failed(f"only {len(inband)} points in the top band, need {min_points}")
    return PlaneFit(normal, float(offset), inband)


def top_surface(band_points, rows, normal, offset, table) -> TopSurface:
    """The TopSurface of (K, 3) band points on the plane (normal, offset).

    Its frame's x axis is the surface's own major axis (signed by the skew of the points
    along it), not a camera axis, so grasps found in it move with the object when the
    scene is rotated.
    """
    centre = band_points.mean(axis=0)
    origin = centre - (centre @ normal + offset) * normal
    frame = plane_frame(normal, origin, x_hint=_major_axis(band_points - centre, normal))
    points2d = to_plane(band_points, frame)
    return TopSurface(
        plane=Plane(normal, offset, frame, rows),
        points2d=points2d,
        centroid2d=points2d.mean(axis=0),
        height=float(table.height(origin[None])[0]),
    )


def _major_axis(offsets: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """(3,) the in-plane direction of largest spread of (K, 3) centred points."""
    flat = offsets - np.outer(offsets @ normal, normal)
    _, vectors = np.linalg.eigh(flat.T @ flat)
    axis = vectors[:, 2]
    return axis if np.sum((flat @ axis) ** 3) >= 0 else -axis
