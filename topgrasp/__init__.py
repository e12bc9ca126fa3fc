"""topgrasp: two-finger grasps on the top surfaces of objects standing on a table."""

__version__ = "0.1.0"
