"""The PyBullet digital twin: scene, robot model, the body's driver, the embodied world, resets, snapshots.

Imports pybullet only from ``twin.sim.bullet``; builds on ``twin.world`` (task rules, percept) and ``skills``.
"""
