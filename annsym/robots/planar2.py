"""Planar two-link arm in the x–y plane: the second robot that the tests run unchanged.

Uniform-ish rods of lengths l1 = 1.0 m, l2 = 0.8 m (the uncertain φ_J), point-like centres
of mass at the middle of each link, gravity along −y of the base frame so that it acts in
the plane of motion. Invented round numbers for testing, not a real product.
"""

from __future__ import annotations

from annsym.robots.description import DHLink, JointDrive, LinkInertia, RobotDescription

PLANAR2 = RobotDescription(
    name="planar2",
    dh=(DHLink(a="l1"), DHLink(a="l2")),
    links=(
        # centre of mass half-way back along each link's x axis [m]
        LinkInertia(2.0, (-0.5, 0.0, 0.0), (0.01, 0.17, 0.17)),
        LinkInertia(1.5, (-0.4, 0.0, 0.0), (0.01, 0.08, 0.08)),
    ),
    drives=(
        JointDrive(1e-4, 50.0, 1e-3, 0.1, -0.1),
        JointDrive(1e-4, 40.0, 1e-3, 0.08, -0.08),
    ),
    n_actuated=2,
    phi_names=("l1", "l2"),
    phi_true=(1.0, 0.8),
    phi_lo=(0.5, 0.4),
    phi_hi=(1.5, 1.2),
    phi0=(0.7, 0.6),
    task_axes=(0, 1),
    gravity=(0.0, -9.81, 0.0),
    joint_ranges=((-3.1416, 3.1416), (-2.8, 2.8)),
    reference="test robot, invented data",
)
