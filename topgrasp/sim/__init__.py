"""The physics check: grasps tried in MuJoCo on a scene's ground truth (issue 14).

world.py writes the model (objects of convex pieces, the table, the gripper's hand),
trial.py closes, lifts and shakes, scene.py rebuilds a sidecar's objects and assigns each
grasp its object, results.py makes `topgrasp sim`'s document and the summaries eval uses,
study.py compares the geometric checks and the score with the outcomes. Only trial.py
imports mujoco (the `sim` extra); the config's `sim` section is topgrasp/simulation.py.
"""
