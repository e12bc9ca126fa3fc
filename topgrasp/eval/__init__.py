"""Evaluation of topgrasp against labelled scenes (`topgrasp eval`).

`segmentation` scores object segmentation the way the OSD literature does
(see docs/segmentation-metrics.md): predictions mapped back to every original point,
Dice pair scores, Hungarian matching, overlap P/R/F and %75, per scene and per data set.
"""
