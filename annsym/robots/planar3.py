"""Planar three-link arm in the x–y plane: a redundant arm (n = 3 joints, m = 2 task axes) for
the null-space term of (15).

Links of lengths l1 = 0.5 m, l2 = 0.4 m, l3 = 0.3 m (the uncertain φ_J), centres of mass half
way along each link, gravity along −y of the base frame. Invented round numbers for testing,
not a real product.
"""

from __future__ import annotations

from annsym.robots.description import DHLink, JointDrive, LinkInertia, RobotDescription

PLANAR3 = RobotDescription(
    name="planar3",
    dh=(DHLink(a="l1"), DHLink(a="l2"), DHLink(a="l3")),
    links=(
        # mass [kg], centre of mass half-way back along each link's x axis [m], inertia [kg m²]
        LinkInertia(1.5, (-0.25, 0.0, 0.0), (0.005, 0.035, 0.035)),
        LinkInertia(1.2, (-0.2, 0.0, 0.0), (0.004, 0.018, 0.018)),
        LinkInertia(0.8, (-0.15, 0.0, 0.0), (0.002, 0.007, 0.007)),
    ),
    drives=(
        # Jm [kg m²], G [-], B [N m s/rad], Tc+ [N m], Tc- [N m]; motor side
        JointDrive(5e-5, 50.0, 5e-4, 0.05, -0.05),
        JointDrive(5e-5, 50.0, 5e-4, 0.05, -0.05),
        JointDrive(2e-5, 40.0, 3e-4, 0.03, -0.03),
    ),
    n_actuated=3,
    phi_names=("l1", "l2", "l3"),
    phi_true=(0.5, 0.4, 0.3),
    phi_lo=(0.25, 0.2, 0.15),
    phi_hi=(0.75, 0.6, 0.45),
    phi0=(0.4, 0.32, 0.24),
    task_axes=(0, 1),
    gravity=(0.0, -9.81, 0.0),
    joint_ranges=((-3.1416, 3.1416), (-2.6, 2.6), (-2.6, 2.6)),
    reference="test robot, invented data",
)
