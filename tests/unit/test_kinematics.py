"""Kinematics of the symbolic robot model: h, J and Y_J (paper eqs. 1–3, Property 1).

Every test runs for the three DH robots (PUMA 560, the planar two-link arm, and the RRPR
SCARA of ``tests/data/robots/scara_dh.toml`` with its prismatic joint) unless its name says
otherwise; the checks themselves live in :mod:`annsym.verify` and are the rows of
``annsym verify``. Closed forms in this file are derived by hand, independently of the DH
code. URDF chains are tested in ``test_urdf_loader.py`` and ``test_pinocchio_oracle.py``.
"""

from __future__ import annotations

from functools import cached_property
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from annsym import kinematics as kin
from annsym import verify
from annsym.robot import Planar2Link, Puma560, RobotModel
from annsym.robots import load_robot
from tests import tolerances as tol

SCARA_DH = Path(__file__).resolve().parents[1] / "data" / "robots" / "scara_dh.toml"
ROBOTS = {"puma560": Puma560, "planar2": Planar2Link, "scara_dh": lambda: load_robot(SCARA_DH)}
SAMPLES = 1000


@pytest.fixture(scope="module", params=list(ROBOTS))
def robot(request: pytest.FixtureRequest) -> RobotModel:
    return ROBOTS[request.param]()


@pytest.fixture
def rng(rng_seed: int) -> np.random.Generator:
    return np.random.default_rng(rng_seed)


# --- hand-derived forward kinematics ---------------------------------------------------
def puma_fk_by_hand(q: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """PUMA 560 wrist centre, derived by hand from the DH table of SPEC §1.

    In the vertical arm plane the wrist lies at radial distance r = a2 c2 + a3 c23 − d4 s23
    and height z = a2 s2 + a3 s23 + d4 c23; d3 offsets it sideways, and joint 1 turns the
    plane about the vertical: x = c1 r + s1 d3, y = s1 r − c1 d3.
    """
    a2, a3, d3, d4 = phi
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    c23, s23 = np.cos(q[1] + q[2]), np.sin(q[1] + q[2])
    r = a2 * c2 + a3 * c23 - d4 * s23
    return np.array([c1 * r + s1 * d3, s1 * r - c1 * d3, a2 * s2 + a3 * s23 + d4 * c23])


def planar2_fk_by_hand(q: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Planar two-link tip: (l1 c1 + l2 c12, l1 s1 + l2 s12)."""
    l1, l2 = phi
    return np.array([l1 * np.cos(q[0]) + l2 * np.cos(q[0] + q[1]), l1 * np.sin(q[0]) + l2 * np.sin(q[0] + q[1])])


#: SCARA column height d1, quill offset d3 and flange d4 of scara_dh.toml [m]
SCARA_D1, SCARA_D3, SCARA_D4 = 0.4, 0.02, 0.1


def scara_fk_by_hand(q: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """RRPR SCARA tip: α2 = π turns z2 down, so the quill q3 and the flange d4 lower the tip
    and the wrist turns the tool offset a4 the other way: with θ = q1 + q2 − q4,
    (a1 c1 + a2 c12 + a4 cos θ, a1 s1 + a2 s12 + a4 sin θ, d1 − q3 − d3 − d4)."""
    a1, a2, a4 = phi
    t12, t = q[0] + q[1], q[0] + q[1] - q[3]
    return np.array(
        [
            a1 * np.cos(q[0]) + a2 * np.cos(t12) + a4 * np.cos(t),
            a1 * np.sin(q[0]) + a2 * np.sin(t12) + a4 * np.sin(t),
            SCARA_D1 - q[2] - SCARA_D3 - SCARA_D4,
        ]
    )


FK_BY_HAND = {"puma560": puma_fk_by_hand, "planar2": planar2_fk_by_hand, "scara_dh": scara_fk_by_hand}

#: x(0) written out: PUMA (a2 + a3, −d3, d4) = the paper's x(0) (Sec. 5, with d3 = 0.15005
#: instead of the printed 0.1500); planar (l1 + l2, 0); SCARA (a1 + a2 + a4, 0, d1 − d3 − d4).
X0 = {"puma560": (0.4521, -0.15005, 0.4318), "planar2": (1.8, 0.0), "scara_dh": (0.65, 0.0, 0.28)}


def test_x0_is_the_papers_initial_position(robot: RobotModel) -> None:
    """x(0) = h(0, φ_J) = (0.4521, −0.15005, 0.4318) m for the PUMA (Sec. 5; SPEC §1); the
    other robots' x(0) written out by hand (verify has references for the built-ins only)."""
    x0 = np.array(robot.fk(np.zeros(robot.n), robot.phi_true)).ravel()
    np.testing.assert_allclose(x0, X0[robot.name], rtol=0, atol=tol.FK_ZERO_ABS)
    result = verify.check_fk_zero(robot)
    assert result.skipped if robot.name not in verify.REFERENCE_VALUES else result.max_error <= tol.FK_ZERO_ABS


def test_fk_matches_hand_closed_form(robot: RobotModel, rng: np.random.Generator) -> None:
    """x = h(q, φ_J) (eq. 1) equals the hand-derived closed form at random (q, φ)."""
    q, phi = robot.sample_joints(rng, 200), verify.sample_phi(robot, rng, 200)
    (x,) = verify.evaluate(robot.fk, q, phi)
    ref = np.array([FK_BY_HAND[robot.name](qk, pk) for qk, pk in zip(q, phi, strict=True)])
    np.testing.assert_allclose(x[:, :, 0], ref, rtol=0, atol=tol.FK_DH_ABS)


def test_fk_matches_numpy_dh_product(robot: RobotModel, rng: np.random.Generator) -> None:
    """h (eq. 1) equals a plain numpy product of the standard DH matrices."""
    result = verify.check_fk_dh(robot, rng, SAMPLES)
    assert result.max_error <= tol.FK_DH_ABS, result


def test_jacobian_matches_central_differences(robot: RobotModel, rng: np.random.Generator) -> None:
    """J = ∂h/∂q (eq. 2) against central finite differences of h, ≤ 1e-8 relative."""
    result = verify.check_jacobian_fd(robot, rng, SAMPLES)
    assert result.max_error <= tol.JACOBIAN_FD_REL, result


def test_planar2_jacobian_and_regressor_closed_form(rng: np.random.Generator) -> None:
    """Planar arm: J (eq. 2) and Y_J (eq. 3) equal their textbook closed forms.

    J = [[−l1 s1 − l2 s12, −l2 s12], [l1 c1 + l2 c12, l2 c12]];
    Y_J(q, v) = [[−s1 v1, −s12 (v1 + v2)], [c1 v1, c12 (v1 + v2)]] (columns l1, l2).
    """
    robot = Planar2Link()
    for _ in range(20):
        q, v, phi = robot.sample_joints(rng, 1)[0], rng.uniform(-1, 1, 2), verify.sample_phi(robot, rng, 1)[0]
        (l1, l2), (q1, q2), (v1, v2) = phi, q, v
        s1, c1, s12, c12 = np.sin(q1), np.cos(q1), np.sin(q1 + q2), np.cos(q1 + q2)
        J = np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])
        Y = np.array([[-s1 * v1, -s12 * (v1 + v2)], [c1 * v1, c12 * (v1 + v2)]])
        np.testing.assert_allclose(np.array(robot.jacobian(q, phi)), J, rtol=0, atol=tol.FK_DH_ABS)
        np.testing.assert_allclose(np.array(robot.regressor(q, v)), Y, rtol=0, atol=tol.REGRESSOR_ABS)


def test_regressor_reproduces_jacobian_times_velocity(robot: RobotModel, rng: np.random.Generator) -> None:
    """Property 1 (eq. 3): J(q, φ) v = Y_J(q, v) φ (+ J(q, 0) v, nonzero only for the SCARA's
    prismatic joint, which no φ multiplies) to 1e-12 at 1000 random (q, v, φ)."""
    result = verify.check_regressor(robot, rng, SAMPLES)
    assert result.samples == SAMPLES
    assert result.max_error <= tol.REGRESSOR_ABS, result


def test_regressor_is_structurally_independent_of_phi(robot: RobotModel) -> None:
    """Property 1 (eq. 3): Y_J = ∂(J v)/∂φ does not depend on φ (casadi.depends_on).

    Also: the exported ``regressor`` takes (q, v) only, and it equals ∂(J v)/∂φ built here.
    """
    q, v, phi = ca.SX.sym("q", robot.n), ca.SX.sym("v", robot.n), ca.SX.sym("phi", robot.p)
    Y = ca.jacobian(ca.mtimes(robot.jacobian(q, phi), v), phi)
    assert not ca.depends_on(Y, phi)
    assert robot.regressor.name_in() == ["q", "v"]
    diff = ca.Function("diff", [q, v], [Y - robot.regressor(q, v)])
    assert float(np.max(np.abs(np.array(diff(np.full(robot.n, 0.3), np.full(robot.n, -0.7)))))) <= tol.REGRESSOR_ABS
    assert verify.check_regressor_structure(robot).passed


def test_fk_is_linear_in_phi(robot: RobotModel) -> None:
    """h is linear in φ_J (SPEC §1, basis of Property 1): each SX Hessian ∂²h_i/∂φ² has nnz 0."""
    q, phi = ca.SX.sym("q", robot.n), ca.SX.sym("phi", robot.p)
    x = robot.fk(q, phi)
    for i in range(robot.m):
        assert ca.hessian(x[i], phi)[0].nnz() == 0
    assert verify.check_fk_linear(robot).max_error == 0.0


def test_prismatic_dh_joint_moves_the_tip_along_its_axis() -> None:
    """DH prismatic row (d_i = q_i + d): the SCARA's quill column of J is (0, 0, −1) (z2
    points down), independent of q and φ, and is exactly the φ-free part: J(q, 0) v =
    (0, 0, −v3); the quill adds nothing to Y_J."""
    robot = load_robot(SCARA_DH)
    rng = np.random.default_rng(5)
    for q, v in zip(robot.sample_joints(rng, 20), rng.uniform(-1, 1, (20, 4)), strict=True):
        J = np.array(robot.jacobian(q, robot.phi_true))
        np.testing.assert_array_equal(J[:, 2], [0.0, 0.0, -1.0])
        np.testing.assert_allclose(np.array(robot.jacobian(q, np.zeros(3))) @ v, [0.0, 0.0, -v[2]], atol=0)
    q = ca.SX.sym("q", 4)
    assert not ca.depends_on(robot.regressor(q, ca.SX.sym("v", 4)), q[2])


# --- the checks have teeth ---------------------------------------------------------------
class _SkewedJacobian(RobotModel):
    """J off by a factor 1 + 1e-6: wrong well beyond the FD tolerance."""

    @cached_property
    def jacobian(self) -> ca.Function:
        good = kin.build_jacobian(self.description)
        q, phi = ca.SX.sym("q", self.n), ca.SX.sym("phi", self.p)
        return ca.Function("jacobian", [q, phi], [good(q, phi) * (1 + 1e-6)], ["q", "phi"], ["J"])


class _QuadraticInPhi(RobotModel):
    """h and J multiplied by φ_1: no longer linear in φ (Property 1 fails)."""

    @cached_property
    def fk(self) -> ca.Function:
        good = kin.build_fk(self.description)
        q, phi = ca.SX.sym("q", self.n), ca.SX.sym("phi", self.p)
        return ca.Function("fk", [q, phi], [good(q, phi) * phi[0]], ["q", "phi"], ["x"])

    @cached_property
    def jacobian(self) -> ca.Function:
        good = kin.build_jacobian(self.description)
        q, phi = ca.SX.sym("q", self.n), ca.SX.sym("phi", self.p)
        return ca.Function("jacobian", [q, phi], [good(q, phi) * phi[0]], ["q", "phi"], ["J"])


def test_kinematic_checks_detect_a_wrong_jacobian(rng: np.random.Generator) -> None:
    """The eq. (2) and Property 1 (eq. 3) checks fail for a Jacobian off by 1e-6 relative."""
    wrong = _SkewedJacobian(Planar2Link().description)
    assert not verify.check_jacobian_fd(wrong, rng, 50).passed
    assert not verify.check_regressor(wrong, rng, 50).passed


def test_kinematic_checks_detect_nonlinearity_in_phi() -> None:
    """The structural Property 1 checks (eq. 3) fail when h is quadratic in φ."""
    wrong = _QuadraticInPhi(Planar2Link().description)
    assert not verify.check_fk_linear(wrong).passed
    assert not verify.check_regressor_structure(wrong).passed
