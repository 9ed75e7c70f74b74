"""PUMA 560, first three joints, wrist locked (SPEC §1–2).

Kinematics: standard DH table of the paper's Table 1 with the column headers of a_i and α_i
restored (erratum, SPEC §1); d1 = 0. Uncertain parameters φ_J = (a2, a3, d3, d4).

Dynamics: Corke P. I. & Armstrong-Helouvry B. (1994), "A search for consensus among model
parameters reported for the PUMA 560 robot", Proc. IEEE ICRA, pp. 1608–1613 — the data set
the paper cites. Link masses [kg], centres of mass [m] and principal inertias about the
centre of mass [kg m²] are expressed in each link's DH frame; motor inertia Jm [kg m²],
viscous friction B [N m s/rad] and Coulomb friction Tc± [N m] are motor-side values,
reflected through the signed gear ratio G.
"""

from __future__ import annotations

import math

from annsym.robots.description import DHLink, JointDrive, LinkInertia, RobotDescription

#: the source of the inertial data
CORKE_1994 = "Corke & Armstrong-Helouvry, ICRA 1994"

PUMA560 = RobotDescription(
    name="puma560",
    dh=(
        DHLink(d=0.0, a=0.0, alpha=math.pi / 2),  # joint 1, d1 = 0 (no base height)
        DHLink(d=0.0, a="a2", alpha=0.0),  # a2 = 0.4318 m upper arm
        DHLink(d="d3", a="a3", alpha=-math.pi / 2),  # d3 = 0.15005 m offset, a3 = 0.0203 m
        DHLink(d="d4", a=0.0, alpha=math.pi / 2),  # d4 = 0.4318 m forearm
        DHLink(d=0.0, a=0.0, alpha=-math.pi / 2),
        DHLink(d=0.0, a=0.0, alpha=0.0),
    ),
    links=(
        # Corke & Armstrong-Helouvry (1994), Table "consensus" values. Links 1 and 3 break the
        # triangle inequality A + B >= C of principal moments (no rigid body has them); kept
        # as published (SPEC §2): link 1's only effect is a constant in M11, a joint armature.
        LinkInertia(0.0, (0.0, 0.0, 0.0), (0.0, 0.35, 0.0), published=CORKE_1994),
        LinkInertia(17.4, (-0.3638, 0.006, 0.2275), (0.13, 0.524, 0.539)),
        LinkInertia(4.8, (-0.0203, -0.0141, 0.070), (0.066, 0.086, 0.0125), published=CORKE_1994),
        LinkInertia(0.82, (0.0, 0.019, 0.0), (1.8e-3, 1.3e-3, 1.8e-3)),
        LinkInertia(0.34, (0.0, 0.0, 0.0), (0.3e-3, 0.4e-3, 0.3e-3)),
        LinkInertia(0.09, (0.0, 0.0, 0.032), (0.15e-3, 0.15e-3, 0.04e-3)),
    ),
    drives=(
        # Jm [kg m²], G [-], B [N m s/rad], Tc+ [N m], Tc- [N m]; motor side.
        JointDrive(200e-6, -62.6111, 1.48e-3, 0.395, -0.435),
        JointDrive(200e-6, 107.815, 0.817e-3, 0.126, -0.071),
        JointDrive(200e-6, -53.7063, 1.38e-3, 0.132, -0.105),
    ),
    n_actuated=3,
    phi_names=("a2", "a3", "d3", "d4"),
    phi_true=(0.4318, 0.0203, 0.15005, 0.4318),  # [m], Section 5 of the paper
    phi_lo=(0.0, 0.0, 0.0, 0.0),
    phi_hi=(0.5, 0.5, 0.5, 0.5),
    phi0=(0.1, 0.1, 0.1, 0.1),
    task_axes=(0, 1, 2),
    gravity=(0.0, 0.0, -9.81),
    # Mechanical ranges of joints 1-3 [rad] (Corke 1994; used for random test samples).
    joint_ranges=((-2.7925, 2.7925), (-3.9270, 0.7854), (-0.7854, 3.9270)),
    # Maximum joint torques of joints 1-3 [N m]: the figures commonly quoted for the PUMA 560
    # (97.6, 186.4, 89.4; wrist 24.2, 20.1, 21.3), attributed to Armstrong, Khatib & Burdick,
    # "The explicit dynamic model and inertial parameters of the PUMA 560 arm", ICRA 1986; not
    # checked against a Unimation document. Robot data only: the controller's default tau_max
    # is no limit (the paper's Section 5); tau_max = "effort" selects these.
    effort_limits=(97.6, 186.4, 89.4),
    reference=CORKE_1994,
)
