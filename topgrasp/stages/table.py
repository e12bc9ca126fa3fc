"""table: the plane the objects stand on (RANSAC), oriented towards the sensor; it defines "up".

Real cameras look at the table obliquely, so "up" is this plane's normal, never a camera
axis. The table's points stay in the cloud (later stages check collisions against them);
the cluster stage only looks above the plane.

The largest plane is not always the table (a floor around it, a book or a board on it,
furniture beside it, no plane at all): the table is chosen among the planes level with the
largest one, as algorithms/support.py explains.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

from topgrasp.algorithms.table import find_table
from topgrasp.model import Failed
from topgrasp.options import option


@dataclass(frozen=True)
class Config:
    distance_threshold: float = option(
        0.01, "RANSAC inlier distance, metres (the report: 0.01)", low=0.0, low_open=True
    )
    iterations: int = option(
        1000, "RANSAC hypotheses at most (it stops early on a dominant plane)", low=1
    )
    min_fraction: float = option(
        0.05, "smallest share of the cropped points the table must hold", low=0.0, high=1.0
    )
    planes: int = option(
        4,
        "level planes the table is chosen from: 1 takes the largest plane "
        "(the report); more let the plane the objects stand on win over a "
        "floor, a book or a board on the table, or furniture",
        low=1,
    )


def run(scene, cfg: Config, ctx):
    table = find_table(scene.cloud.points, **asdict(cfg), seed=ctx.seed)
    if isinstance(table, Failed):
        return replace(scene, status=f"no_table: {table.reason}")
    return replace(scene, table=table)
