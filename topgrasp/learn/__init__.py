"""Learning the gripper's closing direction from the local geometry of a grasp point.

Implements "Grasping Objects Using High-Density, High-Accuracy Point Cloud Data" (seed 000,
docs/references.md): planar (PCA) and ellipsoid features
of the k nearest neighbours (`features`), linear and locally weighted regression onto the
sign-free closing direction (`models`), and the paper's 20-fold cross validation (`crossval`).
Pure numpy/scipy functions: no I/O, randomness only through an explicit seed.
"""
