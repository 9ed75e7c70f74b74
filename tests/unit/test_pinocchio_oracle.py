"""URDF arms against Pinocchio: h, J (eqs. 1–2), Property 1 (eq. 3) and the dynamics (eq. 4).

Pinocchio is the test oracle only (an independent implementation: recursive rigid-body
algorithms on its own URDF parser). The arms come from ``example-robot-data`` and cover
different shapes — a 6R industrial arm with offsets (UR5), a 7R redundant arm whose
fingers are locked off the chain (Panda), a 6-dof arm with continuous joints and fixed
fingers off the chain (Kinova Jaco), an arm whose gripper joint lies below the tip (Z1) — plus
our own RRPR SCARA with a prismatic joint (``tests/data/robots/scara.urdf``).

For the oracle, Pinocchio's model is cut like ours: every joint off the chain is locked at
q = 0 (``pin.buildReducedModel``), and the tip frame is the tip link's body frame.
Pinocchio's gravity is 9.81 m/s² along −z, ours too; URDFs carry no motor inertia.
"""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np
import pytest

from annsym import verify
from annsym.robot import RobotModel
from annsym.robots import load_robot
from tests import tolerances as tol
from tests.arms import ARMS, ORACLE_ARMS, urdf_path

pin = pytest.importorskip("pinocchio")

#: configurations per arm
SAMPLES = 100
SEED = 20261013


@cache
def model(arm: str) -> RobotModel:
    """Our model of ``arm`` (built once per test session)."""
    return load_robot(urdf_path(arm), tip=ARMS[arm][1])


@cache
def oracle(arm: str) -> tuple:
    """Pinocchio's (model, data, tip frame id) of ``arm``, cut to our chain."""
    ours = model(arm)
    full = pin.buildModelFromUrdf(str(urdf_path(arm)))
    names = [full.names[i] for i in range(1, full.njoints)]
    lock = [full.getJointId(name) for name in names if name not in ours.joint_names]
    reduced = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    assert [reduced.names[i] for i in range(1, reduced.njoints)] == list(ours.joint_names)
    return reduced, reduced.createData(), reduced.getFrameId(ARMS[arm][1], pin.BODY)


def pin_configuration(pmodel: object, q: np.ndarray) -> np.ndarray:
    """Our joint vector as Pinocchio's: a continuous joint is (cos q, sin q) there."""
    out = []
    for i, joint in enumerate(pmodel.joints[1:]):
        out += [np.cos(q[i]), np.sin(q[i])] if joint.nq == 2 else [q[i]]
    return np.array(out)


def rel_error(ours: np.ndarray, ref: np.ndarray) -> float:
    """max |ours − ref| / max |ref| over all samples and entries."""
    return float(np.max(np.abs(ours - ref)) / np.max(np.abs(ref)))


@pytest.fixture(scope="module", params=list(ORACLE_ARMS))
def arm(request: pytest.FixtureRequest) -> str:
    return request.param


def test_kinematics_and_dynamics_match_pinocchio(arm: str) -> None:
    """Eqs. (1), (2), (4): tip position h, the tip's linear Jacobian (LOCAL_WORLD_ALIGNED),
    M(q), the Coriolis vector V(q, q̇) q̇ (= rnea(q, q̇, 0) − G; Christoffel and body by body) and
    G(q) equal Pinocchio's
    to PINOCCHIO_REL relative, at SAMPLES seeded configurations."""
    robot = model(arm)
    pmodel, pdata, frame = oracle(arm)
    rng = np.random.default_rng([SEED, 1])
    q, v = robot.sample_joints(rng, SAMPLES), verify.sample_velocities(robot, rng, SAMPLES)
    phi = np.tile(robot.phi_true, (SAMPLES, 1))
    (x,) = verify.evaluate(robot.fk, q, phi)
    (J,) = verify.evaluate(robot.jacobian, q, phi)
    M = verify.mass_matrices(robot, q)
    (V,) = verify.evaluate(robot.coriolis, q, v)
    (h,) = verify.evaluate(robot.velocity_product, q, v)
    (G,) = verify.evaluate(robot.gravity, q)
    ref = {key: [] for key in ("x", "J", "M", "C", "G")}
    for qk, vk in zip(q, v, strict=True):
        qp = pin_configuration(pmodel, qk)
        pin.forwardKinematics(pmodel, pdata, qp)
        pin.updateFramePlacements(pmodel, pdata)
        ref["x"].append(pdata.oMf[frame].translation.copy())
        ref["J"].append(pin.computeFrameJacobian(pmodel, pdata, qp, frame, pin.LOCAL_WORLD_ALIGNED)[:3].copy())
        Mp = pin.crba(pmodel, pdata, qp)
        ref["M"].append(np.triu(Mp) + np.triu(Mp, 1).T)  # crba fills the upper triangle
        g = pin.computeGeneralizedGravity(pmodel, pdata, qp).copy()
        ref["G"].append(g)
        ref["C"].append(pin.rnea(pmodel, pdata, qp, vk, np.zeros(robot.n)) - g)
    errors = {
        "x": rel_error(x[:, :, 0], np.array(ref["x"])),
        "J": rel_error(J, np.array(ref["J"])),
        "M": rel_error(M, np.array(ref["M"])),
        "C": rel_error(np.einsum("kij,kj->ki", V, v), np.array(ref["C"])),
        "h": rel_error(h[:, :, 0], np.array(ref["C"])),  # the plant's V q̇, body by body
        "G": rel_error(G[:, :, 0], np.array(ref["G"])),
    }
    assert max(errors.values()) <= tol.PINOCCHIO_REL, errors


def test_regressor_identity_and_structure(arm: str) -> None:
    """Property 1 (eq. 3): Y_J = ∂(J v)/∂φ is structurally independent of φ, and
    J(q, φ̂) v − J(q, φ) v = Y_J(q, v)(φ̂ − φ) at random (q, v, φ, φ̂). For the revolute arms
    (uncertain="auto") J is linear in φ, so even J v = Y_J φ; the SCARA's prismatic joint
    adds J(q, 0) v, which no φ multiplies."""
    robot = model(arm)
    qs, vs, phis = ca.SX.sym("q", robot.n), ca.SX.sym("v", robot.n), ca.SX.sym("phi", robot.p)
    assert not ca.depends_on(ca.jacobian(ca.mtimes(robot.jacobian(qs, phis), vs), phis), phis)
    rng = np.random.default_rng([SEED, 2])
    q, v = robot.sample_joints(rng, SAMPLES), verify.sample_velocities(robot, rng, SAMPLES)
    phi, phi_hat = verify.sample_phi(robot, rng, SAMPLES), verify.sample_phi(robot, rng, SAMPLES)
    (J,) = verify.evaluate(robot.jacobian, q, phi)
    (J_hat,) = verify.evaluate(robot.jacobian, q, phi_hat)
    (J0,) = verify.evaluate(robot.jacobian, q, np.zeros_like(phi))
    (Y,) = verify.evaluate(robot.regressor, q, v)
    diff = np.einsum("kij,kj->ki", J_hat - J, v) - np.einsum("kij,kj->ki", Y, phi_hat - phi)
    assert np.max(np.abs(diff)) <= tol.REGRESSOR_ABS
    has_prismatic = any(j.type == "prismatic" for j in robot.description.joints)
    assert np.any(J0) == has_prismatic
    assert verify.check_regressor(robot, rng, SAMPLES).max_error <= tol.REGRESSOR_ABS


def test_verify_passes(arm: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """``annsym verify`` (eqs. 1–5, Properties 1–3) passes on the arm; only the per-robot
    hand checks (and the friction row of an arm without friction data) are skipped.

    Kept short for the test suite: 50 samples, and free swings cut to a work limit of 1e7
    instructions (tens of RK4 steps; the command itself swings 10–30 times longer)."""
    monkeypatch.setattr(verify, "ENERGY_MAX_INSTRUCTIONS", 1e7)
    robot = model(arm)
    results = verify.run_checks(robot, samples=50, seed=SEED)
    failed = [r for r in results if not r.passed]
    assert not failed, failed
    skipped = {r.check.split(" (")[0].split(" [")[0] for r in results if r.skipped}
    hand_checks = {"x(0) = reference", "M vs closed form", "G vs closed form", "G(0) vs literature"}
    assert hand_checks <= skipped <= hand_checks | {"energy rise per step, friction"}
    assert any(r.check.startswith("h vs numpy chain product") and r.passed for r in results)
