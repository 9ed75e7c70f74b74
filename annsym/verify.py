"""``annsym verify``: the symbolic robot model checked against independent computations.

Every symbolic quantity of :class:`annsym.robot.RobotModel` is compared with something
computed another way — finite differences, a plain numpy Denavit–Hartenberg product, a
physics identity, a closed form derived by hand, a literature value. Each check is a plain
function returning a :class:`CheckResult`; :func:`run_checks` runs all of them for one
robot, and :func:`run` prints them as a table (the ``annsym verify`` subcommand).

The checks are generic over the robot (the paper's PUMA 560, the planar two-link arm, a
robot data file or a URDF arm run the same code); only the hand-derived closed forms and the
reference values are per robot, listed in :data:`CLOSED_FORMS` and :data:`REFERENCE_VALUES`.
A robot without an entry gets those rows marked "skip". The plain numpy product that h is
checked against is the DH product for a DH robot and the product of the chain's homogeneous
joint transforms (rotations from scipy) for a chain.

Equation numbers are the paper's (SPEC §1–2): h and J (1)–(2), Property 1 (3), the
dynamics (4), Property 2 (bounds m1, m2 of M), Property 3 (5).

All random samples are drawn from generators seeded by ``seed`` (one stream per check),
so a run is reproducible. Tolerances are the named constants below; ``tests/tolerances.py``
holds the same values for the test suite.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
import unicodedata
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.spatial.transform import Rotation

from annsym.batch import evaluate
from annsym.dynamics import FrictionModel
from annsym.robot import Planar2Link, Puma560, RobotModel
from annsym.robots.chain import ChainDescription
from annsym.robots.common import ArmDescription, inertia_note
from annsym.robots.description import RobotDescription
from annsym.robots.loader import load_robot

# --- tolerances (each with the reason for its size) --------------------------------------
#: x(0) against its closed form: rounding of a few products of lengths [m].
FK_ZERO_ABS = 1e-12
#: h against a plain numpy DH (or chain) product: the same products, another evaluation
#: order [m].
FK_DH_ABS = 1e-12
#: J against central finite differences of h (step FD_STEP): truncation O(step²) ~ 1e-12
#: plus rounding O(eps |h| / step) ~ 1e-10, relative to the largest |J| entry.
JACOBIAN_FD_REL = 1e-8
#: the staged sampled step against its one-graph form: the same operations, grouped into
#: stages; only the order of a few sums differs (relative to each output's largest entry).
STAGED_STEP_REL = 1e-12
#: Property 1 residual |J v − Y_J φ| [m/s]: the same polynomial evaluated two ways.
REGRESSOR_ABS = 1e-12
#: |M − Mᵀ| relative to |M|: both triangles are sums of the same rounded products.
MASS_SYMMETRY_REL = 1e-14
#: M − M(Jm = 0) − diag(Jm G²) [kg m²]: one rounding of an O(10) kg m² sum.
MOTOR_INERTIA_ABS = 1e-12
#: Ṁ by jtimes against central differences of M along q̇, relative to the largest |Ṁ|.
MDOT_FD_REL = 1e-8
#: skew-symmetry of Ṁ − 2V (Property 3): |S + Sᵀ| relative to |M| |q̇| (dimensionless).
SKEW_ABS = 1e-10
#: V q̇ against the Lagrangian Coriolis vector Ṁ q̇ − ½ ∂(q̇ᵀMq̇)/∂q, relative to |M| |q̇|².
CORIOLIS_REL = 1e-10
#: G against central differences of the potential energy, relative to the largest |G|.
GRAVITY_FD_REL = 1e-8
#: model against a closed form derived by hand, relative to the largest |entry|.
CLOSED_FORM_REL = 1e-12
#: a literature value printed to 4 decimals: half a unit of the last printed digit [N m].
LITERATURE_ABS = 5e-5
#: energy drift of a frictionless free swing (RK4, ENERGY_STEP, ENERGY_DURATION),
#: relative to the peak kinetic energy (the zero of the potential energy is arbitrary).
ENERGY_REL = 1e-6
#: largest energy *increase* of one RK4 step with friction on, relative to the peak
#: kinetic energy: the per-step integration error, orders of magnitude below any physics.
ENERGY_MONOTONE_REL = 1e-12

# --- numerical settings (choices) ------------------------------------------------------
#: central finite-difference step [rad] for J, G and Ṁ.
FD_STEP = 1e-6
#: RK4 step [s] and length [s] of the free-swing energy tests.
ENERGY_STEP = 1e-4
ENERGY_DURATION = 2.0
#: work limit of one free swing: RK4 steps × 4 × instructions of ``forward_dynamics`` (the
#: SX virtual machine runs about 2e8 instructions/s). The paper's PUMA (3.4 k instructions)
#: and the planar arm swing the full ENERGY_DURATION; a larger model (a 7-dof arm: about
#: 29 k) swings proportionally shorter, and the table row says so.
ENERGY_MAX_INSTRUCTIONS = 3e8
#: joint velocities of random samples and of the free swing's start [rad/s]: uniform in ±.
VELOCITY_RANGE = 1.0
#: default number of random samples and default seed (the test suite's seed).
DEFAULT_SAMPLES = 1000
DEFAULT_SEED = 20261212

#: robots known to the command line
ROBOTS: dict[str, Callable[[], RobotModel]] = {"puma560": Puma560, "planar2": Planar2Link}


@dataclass(frozen=True)
class CheckResult:
    """Outcome of one check.

    ``max_error`` is the worst value over all samples of the checked quantity (its meaning
    and units are in ``check``), ``passed`` says whether it met ``tolerance``; a
    ``skipped`` check had nothing to compare with (``note`` says why).
    """

    check: str
    equation: str
    max_error: float
    tolerance: float
    passed: bool
    samples: int = 1
    note: str = ""
    skipped: bool = False

    @property
    def status(self) -> str:
        """The verdict as printed: pass, FAIL or skip."""
        if self.skipped:
            return "skip"
        return "pass" if self.passed else "FAIL"


def _result(check: str, equation: str, error: float, tol: float, samples: int = 1, note: str = "") -> CheckResult:
    """A result that passes when ``error <= tol`` (NaN never passes)."""
    error = float(error)
    return CheckResult(check, equation, error, tol, bool(error <= tol), samples, note)


def _skip(check: str, equation: str, note: str) -> CheckResult:
    return CheckResult(check, equation, math.nan, math.nan, True, 0, note, skipped=True)


# --- sampling and batched evaluation ---------------------------------------------------
def sample_velocities(robot: RobotModel, rng: np.random.Generator, count: int) -> np.ndarray:
    """``count`` joint velocity vectors (count×n) [rad/s], uniform in ±VELOCITY_RANGE."""
    return rng.uniform(-VELOCITY_RANGE, VELOCITY_RANGE, (count, robot.n))


def sample_phi(robot: RobotModel, rng: np.random.Generator, count: int) -> np.ndarray:
    """``count`` kinematic parameter vectors (count×p) [m], uniform in [φ⁻, φ⁺]."""
    return robot.phi_lo + (robot.phi_hi - robot.phi_lo) * rng.random((count, robot.p))


def _rel(err: np.ndarray, scale: np.ndarray) -> float:
    """max |err| / max |scale| over all samples and entries; where the reference is zero
    everywhere (a quantity that vanishes identically, e.g. G of an arm that gravity does not
    load) the error is compared absolutely, max |err|, rather than as 0/0."""
    worst, top = float(np.max(np.abs(err))), float(np.max(np.abs(scale)))
    return worst / top if top > 0 else worst


# --- kinematics: h, J, Y_J (eqs. 1–3) --------------------------------------------------
def dh_position_numpy(desc: RobotDescription, q: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """End-effector position, shape (m,) [m], by a plain numpy product of the standard DH matrices.

    Independent of :mod:`annsym.kinematics`: A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i), locked
    joints at 0; θ_i = q_i + θ offset (revolute) or d_i = q_i + d (prismatic). q: (n,)
    [rad or m]; phi: (p,) [m].
    """
    values = dict(zip(desc.phi_names, phi, strict=True))
    T = np.eye(4)
    for i, row in enumerate(desc.dh):
        qi = q[i] if i < desc.n else 0.0
        d = values[row.d] if isinstance(row.d, str) else row.d
        a = values[row.a] if isinstance(row.a, str) else row.a
        theta = row.theta_offset + (0.0 if row.prismatic else qi)
        d = d + (qi if row.prismatic else 0.0)
        ct, st, cal, sal = np.cos(theta), np.sin(theta), np.cos(row.alpha), np.sin(row.alpha)
        A = np.array(
            [
                [ct, -st * cal, st * sal, a * ct],
                [st, ct * cal, -ct * sal, a * st],
                [0.0, sal, cal, d],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
        T = T @ A
    return T[list(desc.task_axes), 3]


def chain_position_numpy(desc: ChainDescription, q: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Tip position, shape (m,) [m], by a plain numpy product of the chain's 4×4 transforms.

    Independent of :mod:`annsym.kinematics`: each joint is [R(rpy), t] · [Rot(a, q), 0]
    (revolute) or · [E, q a] (prismatic), R(rpy) and Rot(a, q) from
    ``scipy.spatial.transform.Rotation`` (extrinsic x-y-z Euler angles, rotation vector q a).
    q: (n,) [rad or m]; phi: (p,) [m].
    """
    values = dict(zip(desc.phi_names, phi, strict=True))
    T = np.eye(4)
    i = 0
    for joint in desc.joints:
        origin = np.eye(4)
        origin[:3, :3] = Rotation.from_euler("xyz", joint.rpy).as_matrix()
        origin[:3, 3] = [values[x] if isinstance(x, str) else x for x in joint.xyz]
        motion = np.eye(4)
        if joint.type in ("revolute", "continuous"):
            motion[:3, :3] = Rotation.from_rotvec(q[i] * np.asarray(joint.axis)).as_matrix()
        elif joint.type == "prismatic":
            motion[:3, 3] = q[i] * np.asarray(joint.axis)
        i += joint.actuated
        T = T @ origin @ motion
    return T[list(desc.task_axes), 3]


def position_numpy(desc: ArmDescription, q: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """The plain numpy tip position of either description type, (m,) [m]."""
    if isinstance(desc, ChainDescription):
        return chain_position_numpy(desc, q, phi)
    return dh_position_numpy(desc, q, phi)


def check_fk_zero(robot: RobotModel) -> CheckResult:
    """x(0) = h(0, φ_true) against the reference position of :data:`REFERENCE_VALUES`."""
    name, eq = "x(0) = reference [m]", "x(0) = h(0) (1)"
    ref = _references(robot).get("x0")
    if ref is None:
        return _skip(name, eq, f"no reference x(0) for {robot.name}")
    x0 = np.array(robot.fk(np.zeros(robot.n), robot.phi_true)).ravel()
    return _result(name, eq, np.max(np.abs(x0 - np.asarray(ref))), FK_ZERO_ABS)


def check_fk_dh(robot: RobotModel, rng: np.random.Generator, count: int) -> CheckResult:
    """h(q, φ) against :func:`position_numpy` (DH or chain product) at random (q, φ) [m]."""
    q, phi = robot.sample_joints(rng, count), sample_phi(robot, rng, count)
    (x,) = evaluate(robot.fk, q, phi)
    ref = np.array([position_numpy(robot.description, qk, pk) for qk, pk in zip(q, phi, strict=True)])
    kind = "chain" if isinstance(robot.description, ChainDescription) else "DH"
    error = np.max(np.abs(x[:, :, 0] - ref))
    return _result(f"h vs numpy {kind} product [m]", "x = h(q, φ) (1)", error, FK_DH_ABS, count)


def check_jacobian_fd(robot: RobotModel, rng: np.random.Generator, count: int) -> CheckResult:
    """J(q, φ) against central differences of h, relative to the largest |J| entry."""
    n = robot.n
    q, phi = robot.sample_joints(rng, count), sample_phi(robot, rng, count)
    (J,) = evaluate(robot.jacobian, q, phi)
    J_fd = np.empty_like(J)
    for j in range(n):
        step = np.zeros(n)
        step[j] = FD_STEP
        (xp,) = evaluate(robot.fk, q + step, phi)
        (xm,) = evaluate(robot.fk, q - step, phi)
        J_fd[:, :, j] = (xp[:, :, 0] - xm[:, :, 0]) / (2 * FD_STEP)
    return _result("J vs FD of h (rel.)", "J = ∂h/∂q (2)", _rel(J - J_fd, J), JACOBIAN_FD_REL, count)


def check_regressor(robot: RobotModel, rng: np.random.Generator, count: int) -> CheckResult:
    """Property 1 (eq. 3): |J(q, φ) v − Y_J(q, v) φ − J(q, 0) v| [m/s] at random (q, v, φ).

    J(q, 0) v is the part of J v that no φ multiplies. It is zero when h is linear in φ (the
    paper's PUMA: every length is uncertain); a prismatic joint (its term q_i R a_i carries no
    φ) or a length that is not uncertain makes J affine in φ, and then Property 1 holds in
    the form J(q, φ̂) v − J(q, φ) v = Y_J (φ̂ − φ), which is what the update law (25) uses.
    """
    q, v, phi = robot.sample_joints(rng, count), sample_velocities(robot, rng, count), sample_phi(robot, rng, count)
    (J,) = evaluate(robot.jacobian, q, phi)
    (J0,) = evaluate(robot.jacobian, q, np.zeros_like(phi))
    (Y,) = evaluate(robot.regressor, q, v)
    offset = np.einsum("kij,kj->ki", J0, v)
    resid = np.einsum("kij,kj->ki", J, v) - np.einsum("kij,kj->ki", Y, phi) - offset
    name = "J v − Y_J φ [m/s]" if not np.any(offset) else "J v − Y_J φ − J(q, 0) v [m/s]"
    return _result(name, "Prop. 1 (3)", np.max(np.abs(resid)), REGRESSOR_ABS, count)


def check_regressor_structure(robot: RobotModel) -> CheckResult:
    """Y_J = ∂(J v)/∂φ is structurally independent of φ (``casadi.depends_on``).

    Derived from the ``jacobian`` Function with φ symbolic, so it checks that J v is linear
    in φ, which is what lets ``regressor`` take no φ input. Error: 1 if dependent, else 0.
    """
    q, v, phi = ca.SX.sym("q", robot.n), ca.SX.sym("v", robot.n), ca.SX.sym("phi", robot.p)
    Y = ca.jacobian(ca.mtimes(robot.jacobian(q, phi), v), phi)
    dependent = float(ca.depends_on(Y, phi))
    return _result("Y_J depends on φ (0/1)", "Prop. 1 (3)", dependent, 0.0)


def check_fk_linear(robot: RobotModel) -> CheckResult:
    """h is linear in φ: the SX Hessian ∂²h_i/∂φ² of every component is structurally zero.

    Error: total number of structural non-zeros over the m Hessians.
    """
    q, phi = ca.SX.sym("q", robot.n), ca.SX.sym("phi", robot.p)
    x = robot.fk(q, phi)
    nnz = sum(ca.hessian(x[i], phi)[0].nnz() for i in range(robot.m))
    return _result("nnz ∂²h/∂φ²", "Prop. 1 (3)", float(nnz), 0.0)


# --- inertia matrix (Property 2) -------------------------------------------------------
def mass_matrices(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    """M(q) at the rows of q (N×n) [rad] -> N×n×n [kg m²]."""
    return evaluate(robot.mass_matrix, q)[0]


def inertia_bounds(robot: RobotModel, q: np.ndarray) -> tuple[float, float]:
    """(m1, m2) of Property 2 over the samples q (N×n): min λ_min(M), max λ_max(M) [kg m²].

    Sampled estimates of the bounds over the workspace, not guaranteed bounds.
    """
    eig = np.linalg.eigvalsh(mass_matrices(robot, q))
    return float(eig.min()), float(eig.max())


def check_mass_symmetric(robot: RobotModel, q: np.ndarray) -> CheckResult:
    """M(q) = M(q)ᵀ (Property 2), |M − Mᵀ| relative to |M|."""
    M = mass_matrices(robot, q)
    return _result("M − Mᵀ (rel.)", "Prop. 2", _rel(M - M.transpose(0, 2, 1), M), MASS_SYMMETRY_REL, len(q))


def check_mass_positive_definite(robot: RobotModel, q: np.ndarray) -> CheckResult:
    """M(q) positive definite (Property 2): error −m1 = −min λ_min(M) [kg m²], must be < 0."""
    m1, _ = inertia_bounds(robot, q)
    return CheckResult("−λ_min(M) < 0 [kg m²]", "Prop. 2", -m1, 0.0, m1 > 0, len(q))


def variant(
    robot: RobotModel, description: ArmDescription | None = None, friction: FrictionModel | None = None
) -> RobotModel:
    """A model of the same class as ``robot`` with another description or friction model.

    The same class, so that a check of a variant still checks ``robot``'s own Functions.
    """
    if description is None or description is robot.description:
        # only the friction differs: share the Functions that do not depend on it
        return robot.with_friction(robot.friction_model if friction is None else friction)
    return type(robot)(description, robot.friction_model if friction is None else friction)


def without_motor_inertia(desc: ArmDescription) -> ArmDescription:
    """The same robot with Jm = 0 on every drive."""
    drives = tuple(dataclasses.replace(d, motor_inertia=0.0) for d in desc.drives)
    return dataclasses.replace(desc, drives=drives)


def check_motor_inertia(robot: RobotModel, q: np.ndarray) -> CheckResult:
    """M − M(Jm = 0) = diag(Jm G²) (SPEC §2) [kg m²] at the samples q."""
    bare = variant(robot, description=without_motor_inertia(robot.description))
    diff = mass_matrices(robot, q) - mass_matrices(bare, q)
    reflected = np.diag([d.motor_inertia * d.gear_ratio**2 for d in robot.description.drives])
    error = np.max(np.abs(diff - reflected))
    return _result("M − M(Jm=0) − diag(Jm G²)", "(4), SPEC §2", error, MOTOR_INERTIA_ABS, len(q))


# --- Coriolis matrix (Property 3) -------------------------------------------------------
def mdot_function(robot: RobotModel) -> ca.Function:
    """``mdot(q, qd) -> Mdot``: Ṁ = Σ_i ∂M/∂q_i q̇_i by forward AD of M along q̇ (jtimes)."""
    q, qd = ca.SX.sym("q", robot.n), ca.SX.sym("qd", robot.n)
    Mdot = ca.jtimes(robot.mass_matrix(q), q, qd)
    return ca.Function("mdot", [q, qd], [Mdot], ["q", "qd"], ["Mdot"])


def check_mdot_fd(robot: RobotModel, rng: np.random.Generator, count: int) -> CheckResult:
    """Ṁ (jtimes) against (M(q + s q̇) − M(q − s q̇)) / 2s, relative to the largest |Ṁ|."""
    q, qd = robot.sample_joints(rng, count), sample_velocities(robot, rng, count)
    (Mdot,) = evaluate(mdot_function(robot), q, qd)
    fd = (mass_matrices(robot, q + FD_STEP * qd) - mass_matrices(robot, q - FD_STEP * qd)) / (2 * FD_STEP)
    return _result("Ṁ vs FD of M along q̇ (rel.)", "Prop. 3 (5)", _rel(Mdot - fd, Mdot), MDOT_FD_REL, count)


def check_skew(robot: RobotModel, rng: np.random.Generator, count: int) -> CheckResult:
    """Property 3 (eq. 5): S = Ṁ − 2V is skew, |S + Sᵀ| / (|M| |q̇|) at random (q, q̇)."""
    q, qd = robot.sample_joints(rng, count), sample_velocities(robot, rng, count)
    (Mdot,) = evaluate(mdot_function(robot), q, qd)
    (V,) = evaluate(robot.coriolis, q, qd)
    S = Mdot - 2 * V
    sym = np.max(np.abs(S + S.transpose(0, 2, 1)), axis=(1, 2))
    scale = np.max(np.abs(mass_matrices(robot, q)), axis=(1, 2)) * np.max(np.abs(qd), axis=1)
    return _result("Ṁ − 2V skew (rel.)", "Prop. 3 (5)", np.max(sym / scale), SKEW_ABS, count)


def lagrange_coriolis_function(robot: RobotModel) -> ca.Function:
    """``c(q, qd)``: Coriolis/centripetal vector from the Lagrangian, Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q."""
    q, qd = ca.SX.sym("q", robot.n), ca.SX.sym("qd", robot.n)
    M = robot.mass_matrix(q)
    c = ca.mtimes(ca.jtimes(M, q, qd), qd) - 0.5 * ca.gradient(ca.bilin(M, qd, qd), q)
    return ca.Function("lagrange_coriolis", [q, qd], [c], ["q", "qd"], ["c"])


def check_coriolis_lagrange(robot: RobotModel, rng: np.random.Generator, count: int) -> CheckResult:
    """V(q, q̇) q̇ (Christoffel) against the Lagrangian vector, relative to |M| |q̇|²."""
    q, qd = robot.sample_joints(rng, count), sample_velocities(robot, rng, count)
    (V,) = evaluate(robot.coriolis, q, qd)
    (c,) = evaluate(lagrange_coriolis_function(robot), q, qd)
    err = np.max(np.abs(np.einsum("kij,kj->ki", V, qd) - c[:, :, 0]), axis=1)
    scale = np.max(np.abs(mass_matrices(robot, q)), axis=(1, 2)) * np.max(np.abs(qd), axis=1) ** 2
    return _result("V q̇ vs Lagrange (rel.)", "(4)", np.max(err / scale), CORIOLIS_REL, count)


def check_velocity_product(robot: RobotModel, rng: np.random.Generator, count: int) -> CheckResult:
    """The plant's V q̇ body by body (``velocity_product``, used by the forward dynamics)
    against the Christoffel V(q, q̇) times q̇, relative to |M| |q̇|²."""
    q, qd = robot.sample_joints(rng, count), sample_velocities(robot, rng, count)
    (V,) = evaluate(robot.coriolis, q, qd)
    (h,) = evaluate(robot.velocity_product, q, qd)
    err = np.max(np.abs(np.einsum("kij,kj->ki", V, qd) - h[:, :, 0]), axis=1)
    scale = np.max(np.abs(mass_matrices(robot, q)), axis=(1, 2)) * np.max(np.abs(qd), axis=1) ** 2
    return _result("plant V q̇ vs Christoffel (rel.)", "(4)", np.max(err / scale), CORIOLIS_REL, count)


# --- gravity -----------------------------------------------------------------------------
def check_gravity_fd(robot: RobotModel, q: np.ndarray) -> CheckResult:
    """G(q) against central differences of ``potential_energy``, relative to the largest |G|."""
    (G,) = evaluate(robot.gravity, q)
    G_fd = np.empty_like(G)
    for j in range(robot.n):
        step = np.zeros(robot.n)
        step[j] = FD_STEP
        (Pp,) = evaluate(robot.potential_energy, q + step)
        (Pm,) = evaluate(robot.potential_energy, q - step)
        G_fd[:, j, 0] = (Pp[:, 0, 0] - Pm[:, 0, 0]) / (2 * FD_STEP)
    note = "G ≡ 0 (gravity does not load the arm): compared absolutely [N m]" if not np.any(G) else ""
    return _result("G vs FD of P (rel.)", "G = ∂P/∂q (4)", _rel(G - G_fd, G), GRAVITY_FD_REL, len(q), note)


# --- closed forms derived by hand ----------------------------------------------------------
def planar2_closed_form(desc: RobotDescription, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Textbook M(q) (2×2) [kg m²] and G(q) (2) [N m] of a planar two-link arm.

    Links of lengths l1, l2 turning about parallel z axes, centres of mass on the link
    lines at lc_i = l_i + r_x,i from joint i (r the centre of mass in the link frame, whose
    x axis points along the link and ends at the next joint), moments Izz,i about them,
    reflected motor inertias Jm G² on the diagonal, gravity g0 along −y:

    M11 = m1 lc1² + I1 + m2 (l1² + lc2² + 2 l1 lc2 c2) + I2 + Jm1 G1²
    M12 = m2 (lc2² + l1 lc2 c2) + I2,  M22 = m2 lc2² + I2 + Jm2 G2²
    G1 = g0 ((m1 lc1 + m2 l1) c1 + m2 lc2 c12),  G2 = g0 m2 lc2 c12.
    """
    l1, l2 = (dict(zip(desc.phi_names, desc.phi_true, strict=True))[k] for k in ("l1", "l2"))
    (m1, m2) = (link.mass for link in desc.links)
    lc1, lc2 = l1 + desc.links[0].com[0], l2 + desc.links[1].com[0]
    I1, I2 = desc.links[0].inertia[2], desc.links[1].inertia[2]
    Jr1, Jr2 = (d.motor_inertia * d.gear_ratio**2 for d in desc.drives)
    g0 = -desc.gravity[1]
    c1, c2, c12 = np.cos(q[0]), np.cos(q[1]), np.cos(q[0] + q[1])
    M11 = m1 * lc1**2 + I1 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I2 + Jr1
    M12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
    M22 = m2 * lc2**2 + I2 + Jr2
    G = np.array([g0 * ((m1 * lc1 + m2 * l1) * c1 + m2 * lc2 * c12), g0 * m2 * lc2 * c12])
    return np.array([[M11, M12], [M12, M22]]), G


def puma560_closed_form(desc: RobotDescription, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """M(q) (3×3) [kg m²] and G(q) (3) [N m] of the PUMA 560 arm (wrist locked), by hand.

    Written in frame 1 (x1 radial, y1 up, z1 along the parallel axes of joints 2 and 3;
    joint 1 turns about y1). A point with frame-3 coordinates (x, y, z) sits at
        r = a2 c2 + (a3 + x) c23 − z s23,  h = a2 s2 + (a3 + x) s23 + z c23,  w = d3 − y,
    a link-2 point (x, y, z) at r = c2 (a2 + x) − s2 y, h = s2 (a2 + x) + c2 y, w = z.
    Wrist centres of mass in frame 3: link 4 (x, −z, d4 + y), links 5, 6 (x, y, d4 + z).
    Then (sums over the links each joint moves; u_i the joint axes in each link frame)
        M11 = Σ m (r² + w²) + u1ᵀ I u1,   M12 = −Σ m h w,   M13 = −Σ m w (h − a2 s2),
        M22 = Σ m (r² + h²) + Iz,         M23 = Σ m (r (r − a2 c2) + h (h − a2 s2)) + Iz,
        M33 = Σ m ((r − a2 c2)² + (h − a2 s2)²) + Iz,   plus diag(Jm G²),
        G1 = 0,  G2 = g0 Σ m r,  G3 = g0 Σ m (r − a2 c2),
    with u1ᵀ I u1 = Iyy (link 1), Ixx s2² + Iyy c2² (link 2), Ixx s23² + Izz c23² (links
    3, 5, 6), Ixx s23² + Iyy c23² (link 4), and Iz the moment about the joint-2/3 axis:
    Izz (links 2, 4), Iyy (links 3, 5, 6); the products of inertia vanish.
    """
    phi = dict(zip(desc.phi_names, desc.phi_true, strict=True))
    a2, a3, d3, d4 = phi["a2"], phi["a3"], phi["d3"], phi["d4"]
    g0 = -desc.gravity[2]
    s2, c2 = np.sin(q[1]), np.cos(q[1])
    s23, c23 = np.sin(q[1] + q[2]), np.cos(q[1] + q[2])
    links = desc.links

    def frame3(x: float, y: float, z: float) -> tuple[float, float, float]:
        return a2 * c2 + (a3 + x) * c23 - z * s23, a2 * s2 + (a3 + x) * s23 + z * c23, d3 - y

    x, y, z = links[1].com
    pos = [links[0].com, (c2 * (a2 + x) - s2 * y, s2 * (a2 + x) + c2 * y, z)]
    pos.append(frame3(*links[2].com))
    x, y, z = links[3].com
    pos.append(frame3(x, -z, d4 + y))
    for link in links[4:6]:
        x, y, z = link.com
        pos.append(frame3(x, y, d4 + z))
    ixx, iyy, izz = zip(*(link.inertia for link in links), strict=True)
    yaw = [iyy[0], ixx[1] * s2**2 + iyy[1] * c2**2]
    yaw += [ixx[k] * s23**2 + (iyy[k] if k == 3 else izz[k]) * c23**2 for k in range(2, 6)]
    pitch = [0.0, izz[1], iyy[2], izz[3], iyy[4], iyy[5]]

    M = np.zeros((3, 3))
    G = np.zeros(3)
    for k, (link, (r, h, w)) in enumerate(zip(links, pos, strict=True)):
        m = link.mass
        M[0, 0] += m * (r**2 + w**2) + yaw[k]
        if k >= 1:
            M[0, 1] -= m * h * w
            M[1, 1] += m * (r**2 + h**2) + pitch[k]
            G[1] += g0 * m * r
        if k >= 2:
            r3, h3 = r - a2 * c2, h - a2 * s2
            M[0, 2] -= m * w * h3
            M[1, 2] += m * (r * r3 + h * h3) + pitch[k]
            M[2, 2] += m * (r3**2 + h3**2) + pitch[k]
            G[2] += g0 * m * r3
    M += np.diag([d.motor_inertia * d.gear_ratio**2 for d in desc.drives])
    return np.triu(M) + np.triu(M, 1).T, G


#: hand-derived closed forms (M, G) by robot name
CLOSED_FORMS: dict[str, Callable[[RobotDescription, np.ndarray], tuple[np.ndarray, np.ndarray]]] = {
    "puma560": puma560_closed_form,
    "planar2": planar2_closed_form,
}

#: reference values by robot name: x(0) [m] (closed form at q = 0) and literature G(0) [N m]
REFERENCE_VALUES: dict[str, dict[str, tuple[float, ...]]] = {
    # x(0) = (a2 + a3, −d3, d4), SPEC §1 (the paper prints −0.1500 for −d3 = −0.15005).
    # gravload(qz) of Corke's Robotics Toolbox for this data set, 4 decimals.
    "puma560": {"x0": (0.4521, -0.15005, 0.4318), "gravity0": (0.0, 37.4837, 0.2489)},
    # x(0) = (l1 + l2, 0): both links along the base x axis.
    "planar2": {"x0": (1.8, 0.0)},
}


def _references(robot: RobotModel) -> dict[str, tuple[float, ...]]:
    """The reference values of ``robot`` (none for a chain: the table is for the DH built-ins)."""
    if not isinstance(robot.description, RobotDescription):
        return {}
    return REFERENCE_VALUES.get(robot.name, {})


def check_closed_form(robot: RobotModel, q: np.ndarray) -> list[CheckResult]:
    """M(q) and G(q) against the hand-derived closed form of :data:`CLOSED_FORMS` at q (N×n)."""
    eq_m, eq_g = "(4), by hand", "(4), by hand"
    # closed forms are written for the built-in DH tables; a chain of the same name is not one
    form = CLOSED_FORMS.get(robot.name) if isinstance(robot.description, RobotDescription) else None
    if form is None:
        note = f"no hand-derived closed form for {robot.name}"
        return [_skip("M vs closed form (rel.)", eq_m, note), _skip("G vs closed form (rel.)", eq_g, note)]
    ref = [form(robot.description, qk) for qk in q]
    M_ref, G_ref = np.array([r[0] for r in ref]), np.array([r[1] for r in ref])
    M, (G,) = mass_matrices(robot, q), evaluate(robot.gravity, q)
    return [
        _result("M vs closed form (rel.)", eq_m, _rel(M - M_ref, M_ref), CLOSED_FORM_REL, len(q)),
        _result("G vs closed form (rel.)", eq_g, _rel(G[:, :, 0] - G_ref, G_ref), CLOSED_FORM_REL, len(q)),
    ]


def check_literature_gravity(robot: RobotModel) -> CheckResult:
    """G(0) against a published value (Corke's ``gravload(qz)`` for the PUMA 560) [N m]."""
    name, eq = "G(0) vs literature [N m]", "(4), Corke RTB"
    ref = _references(robot).get("gravity0")
    if ref is None:
        return _skip(name, eq, f"no literature G(0) for {robot.name}")
    G0 = np.array(robot.gravity(np.zeros(robot.n))).ravel()
    return _result(name, eq, np.max(np.abs(G0 - np.asarray(ref))), LITERATURE_ABS)


# --- energy of a free swing ------------------------------------------------------------
def energy_steps(robot: RobotModel) -> int:
    """RK4 steps of a free swing: ENERGY_DURATION / ENERGY_STEP, fewer for a large model
    (ENERGY_MAX_INSTRUCTIONS)."""
    full = round(ENERGY_DURATION / ENERGY_STEP)
    return max(1, min(full, int(ENERGY_MAX_INSTRUCTIONS / (4 * robot.forward_dynamics.n_instructions()))))


def _swing_label(robot: RobotModel) -> tuple[str, str]:
    """(duration as printed, note) of the free swing of ``robot``."""
    steps = energy_steps(robot)
    shortened = steps < round(ENERGY_DURATION / ENERGY_STEP)
    note = f"shortened from {ENERGY_DURATION:g} s: large model" if shortened else ""
    return f"{steps * ENERGY_STEP:g} s", note


def free_swing(robot: RobotModel, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Integrate τ = 0, τ_ed = 0 from x0 = (q, q̇) by RK4 (ENERGY_STEP) for ENERGY_DURATION
    (shorter for a large model: :func:`energy_steps`).

    Steps are rolled into one Function (``mapaccum``) over ``robot.forward_dynamics``.
    Returns (kinetic ½ q̇ᵀMq̇, kinetic + potential) [J] at every step, including t = 0.
    """
    n = robot.n
    # MX: the step calls forward_dynamics four times instead of inlining (and re-simplifying)
    # its expression; as fast to evaluate, and cheap to build for a large model.
    x = ca.MX.sym("x", 2 * n)
    zero = ca.DM.zeros(n)

    def rhs(state: ca.MX) -> ca.MX:
        return ca.vertcat(state[n:], robot.forward_dynamics(state[:n], state[n:], zero, zero))

    h = ENERGY_STEP
    k1 = rhs(x)
    k2 = rhs(x + h / 2 * k1)
    k3 = rhs(x + h / 2 * k2)
    k4 = rhs(x + h * k3)
    step = ca.Function("rk4_step", [x], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    n_steps = energy_steps(robot)
    states = np.hstack([np.reshape(x0, (-1, 1)), np.array(step.mapaccum(n_steps)(x0))])
    q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
    kinetic = 0.5 * ca.bilin(robot.mass_matrix(q), qd, qd)
    energy = ca.Function("energy", [q, qd], [kinetic, kinetic + robot.potential_energy(q)])
    T, E = evaluate(energy, states[:n].T, states[n:].T)
    return T.ravel(), E.ravel()


def _swing_start(robot: RobotModel, rng: np.random.Generator) -> np.ndarray:
    return np.concatenate([robot.sample_joints(rng, 1)[0], sample_velocities(robot, rng, 1)[0]])


def check_energy_conservation(robot: RobotModel, rng: np.random.Generator) -> CheckResult:
    """τ = 0, no friction, no disturbance: kinetic + potential energy constant (eq. 4).

    Error: max |E(t) − E(0)| over the swing, relative to the peak kinetic energy.
    """
    frictionless = variant(robot, friction=FrictionModel(viscous=False, coulomb=False))
    T, E = free_swing(frictionless, _swing_start(robot, rng))
    duration, note = _swing_label(robot)
    return _result(
        f"energy drift, no friction (rel.), {duration}",
        "(4)",
        np.max(np.abs(E - E[0])) / T.max(),
        ENERGY_REL,
        len(E),
        note,
    )


def check_energy_dissipation(robot: RobotModel, rng: np.random.Generator) -> CheckResult:
    """τ = 0, viscous + Coulomb friction on: energy never increases (q̇ᵀ F(q̇) ≥ 0, eq. 4).

    Error: largest one-step increase of E, relative to the peak kinetic energy; the check
    also requires the swing to lose energy overall (else friction would be inactive). A
    robot without friction data (e.g. a URDF without <dynamics>) is skipped.
    """
    duration, note = _swing_label(robot)
    name = f"energy rise per step, friction (rel.), {duration}"
    drives = robot.description.drives
    if not any(d.viscous or d.coulomb_pos or d.coulomb_neg for d in drives):
        return _skip(name, "(4)", f"no friction data for {robot.name}")
    rubbing = variant(robot, friction=FrictionModel(viscous=True, coulomb=True, v_s=robot.friction_model.v_s))
    T, E = free_swing(rubbing, _swing_start(robot, rng))
    rise = float(np.max(np.diff(E)) / T.max())
    lost = float(E[0] - E[-1])
    result = _result(
        name, "(4)", rise, ENERGY_MONOTONE_REL, len(E), "; ".join(filter(None, [f"E(0) − E(end) = {lost:.3g} J", note]))
    )
    return dataclasses.replace(result, passed=result.passed and lost > 0)


# --- all checks ---------------------------------------------------------------------------
def workspace_samples(robot: RobotModel, samples: int, seed: int) -> np.ndarray:
    """The seeded joint samples (samples×n) [rad] of the M checks and of the bounds m1, m2."""
    return robot.sample_joints(np.random.default_rng([seed, 0]), samples)


def check_staged_step(robot: RobotModel, n_hidden: int, rng: np.random.Generator, count: int) -> CheckResult:
    """The exported sampled step (``controller_step``: the staged form the C runs, SPEC §7)
    against the same step as one expression graph (``controller_step_reference``) for this
    robot with ``n_hidden`` neurons, at random measurements, states and bounds on either side
    of the traces (so the projection of (26)–(29) acts on about half): largest difference of
    any output relative to its largest entry."""
    from annsym.controller import ControllerBuilder
    from annsym.params import ControllerParams, weighted_trace

    b = ControllerBuilder(robot, n_hidden)
    staged, ref = b.controller_step, b.controller_step_reference
    params = ControllerParams.for_robot(robot.description, N_h=n_hidden).runtime_vectors(robot.description)
    sz = b.sizes
    worst = 0.0
    for _ in range(count):
        p = dict(params)
        p |= {name: rng.normal(size=sz["m"]) * 0.05 for name in ("x", "xd", "xd_dot", "xd_ddot")}
        p |= {"q": robot.sample_joints(rng, 1)[0], "qd": rng.normal(size=sz["n"]), "Ts": 2.5e-4}
        p["phi_hat"] = robot.phi_lo + (robot.phi_hi - robot.phi_lo) * rng.random(sz["p"])
        p["W"] = rng.normal(size=(sz["n"], sz["N_h"] + 1)) * 0.3
        p["V"] = rng.normal(size=(sz["N_h"], sz["N_z"])) * 0.3
        p["W_m"] = np.array([weighted_trace(p["W"], p["gamma_w"]) * rng.choice([0.9, 2.0])])
        p["V_m"] = np.array([weighted_trace(p["V"], p["gamma_v"]) * rng.choice([0.9, 2.0])])
        # the actuator limits of SPEC §9: none, or limits that act, with the memory of a sample
        p["tau_prev"], p["sat"] = rng.normal(size=sz["n"]) * 20, rng.integers(0, 2, sz["n"]).astype(float)
        if rng.random() < 0.5:
            p["tau_max"], p["dtau_max"] = rng.uniform(1, 30, sz["n"]), rng.uniform(1e3, 1e5, sz["n"])
        a = staged.call({k: p[k] for k in staged.name_in()})
        r = ref.call({k: p[k] for k in ref.name_in()})
        for name in ref.name_out():
            x, y = np.array(a[name]), np.array(r[name])
            worst = max(worst, _rel(x - y, y))
    return _result(
        f"staged step vs one graph, N_h = {n_hidden} [-]", "sampled (25)–(29), SPEC §7", worst, STAGED_STEP_REL, count
    )


def run_checks(
    robot: RobotModel,
    samples: int = DEFAULT_SAMPLES,
    seed: int = DEFAULT_SEED,
    n_hidden: int | None = None,
    bar: object | None = None,
) -> list[CheckResult]:
    """Every check for ``robot``, random parts with ``samples`` points from ``seed``; with
    ``n_hidden``, also the exported controller step for that N_h (:func:`check_staged_step`).

    Each random check draws from its own generator ``default_rng([seed, k])``, so adding a
    check does not change the samples of the others. ``bar`` (a progress bar,
    :func:`codegen.progress.progress`) advances by one per check.
    """

    def rng(k: int) -> np.random.Generator:
        return np.random.default_rng([seed, k])

    joints = workspace_samples(robot, samples, seed)
    closed_form_q = np.vstack([np.zeros(robot.n), robot.sample_joints(rng(9), max(1, min(samples, 20)))])
    checks: list[Callable[[], CheckResult | list[CheckResult]]] = [
        lambda: check_fk_zero(robot),
        lambda: check_fk_dh(robot, rng(1), samples),
        lambda: check_jacobian_fd(robot, rng(2), samples),
        lambda: check_regressor(robot, rng(3), samples),
        lambda: check_regressor_structure(robot),
        lambda: check_fk_linear(robot),
        lambda: check_mass_symmetric(robot, joints),
        lambda: check_mass_positive_definite(robot, joints),
        lambda: check_motor_inertia(robot, joints),
        lambda: check_mdot_fd(robot, rng(4), samples),
        lambda: check_skew(robot, rng(5), samples),
        lambda: check_coriolis_lagrange(robot, rng(6), samples),
        lambda: check_velocity_product(robot, rng(11), samples),
        lambda: check_gravity_fd(robot, joints),
        lambda: check_closed_form(robot, closed_form_q),
        lambda: check_literature_gravity(robot),
        lambda: check_energy_conservation(robot, rng(7)),
        lambda: check_energy_dissipation(robot, rng(8)),
    ]
    if n_hidden:
        checks.append(lambda: check_staged_step(robot, n_hidden, rng(10), max(1, min(samples, 10))))
    results: list[CheckResult] = []
    for check in checks:
        out = check()
        results += out if isinstance(out, list) else [out]
        if bar is not None:
            bar.update(1)  # type: ignore[attr-defined]
    return results


#: checks :func:`run_checks` runs (without the staged step of ``n_hidden``): the progress total
N_CHECKS = 18


def check_budget(desc: ArmDescription, samples: int, n_hidden: int | None, limits: object) -> None:
    """Refuse, before any work, a verification whose memory or time (:mod:`annsym.budget`: the
    chain's symbolic dynamics, the samples, the staged step of ``n_hidden``) exceeds ``limits``."""
    from annsym import budget

    estimate = budget.chain(desc.n) + budget.Estimate(budget.BASE_BYTES, 0.0, "joints", "joints")
    scale = max(1.0, samples / DEFAULT_SAMPLES)  # the chain's figures are for the default samples
    estimate = budget.Estimate(estimate.memory * scale, estimate.seconds * scale, "joints", "joints")
    if n_hidden:
        estimate = estimate + budget.build(desc.n, desc.m, desc.p, n_hidden)
    try:
        budget.check(estimate, limits, f"verifying {desc.n} joints")  # type: ignore[arg-type]
    except budget.BudgetError as exc:
        message = str(exc)
        for setting, option in (("joints:", "--robot"), ("N_h:", "--n-hidden")):
            if message.startswith(setting):
                message = f"{option} ({desc.n} joints):" if option == "--robot" else f"{option}:"
                message += str(exc).removeprefix(setting)
        raise ValueError(message) from None


def _width(text: str) -> int:
    """Printed width of ``text``: combining marks (the dot of q̇) take no column."""
    return sum(not unicodedata.combining(ch) for ch in text)


def _pad(text: str, width: int, right: bool = False) -> str:
    fill = " " * (width - _width(text))
    return fill + text if right else text + fill


def format_table(results: list[CheckResult]) -> str:
    """The results as a plain-text table: check, equation, max error, tolerance, result.

    A row with a note (why it was skipped, or a figure behind the verdict) ends with it.
    """

    def num(x: float) -> str:
        return "—" if math.isnan(x) else f"{x:.2e}"

    header = ("check", "equation", "max error", "tolerance", "result")
    rows = [(r.check, r.equation, num(r.max_error), num(r.tolerance), r.status) for r in results]
    widths = [max(_width(row[i]) for row in [header, *rows]) for i in range(len(header))]

    def line(row: tuple[str, ...], note: str = "") -> str:
        cells = [_pad(c, w, right=k in (2, 3)) for k, (c, w) in enumerate(zip(row, widths, strict=True))]
        return ("  ".join(cells) + (f"  ({note})" if note else "")).rstrip()

    out = [line(header), "  ".join("-" * w for w in widths)]
    out += [line(row, r.note) for r, row in zip(results, rows, strict=True)]
    return "\n".join(out)


# --- command line -------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``annsym verify``."""
    parser.add_argument(
        "--robot",
        default="puma560",
        metavar="NAME|FILE",
        help=f"built-in robot ({', '.join(ROBOTS)}, or all), a robot data file (.toml) or a URDF (default: puma560)",
    )
    parser.add_argument("--tip", help="URDF: tip link of the chain (needed when the tree has several leaves)")
    parser.add_argument("--base", help="URDF: base link of the chain (default: the root link)")
    parser.add_argument(
        "--uncertain",
        default="auto",
        help="URDF: uncertain parameters, comma-separated '<joint>.origin.<x|y|z>', or auto, all (default: auto)",
    )
    from annsym.cli import add_task_axes_argument

    add_task_axes_argument(parser)
    parser.add_argument(
        "--n-hidden",
        type=int,
        default=None,
        metavar="N",
        help="also check the exported controller step with N hidden neurons against its one-graph form",
    )
    parser.add_argument(
        "--samples", type=int, default=DEFAULT_SAMPLES, help=f"random samples per check (default: {DEFAULT_SAMPLES})"
    )
    parser.add_argument(
        "--seed", type=int, default=DEFAULT_SEED, help=f"seed of all random samples (default: {DEFAULT_SEED})"
    )
    from annsym.cli import add_limit_arguments

    add_limit_arguments(parser)


def _robots(args: argparse.Namespace) -> list[tuple[str, Callable[[], RobotModel]]]:
    """(label, builder) of the robots that ``args`` select."""
    if args.robot == "all":
        return list(ROBOTS.items())
    given = (args.tip, args.base, args.task_axes)
    if args.robot in ROBOTS and given == (None, None, None) and args.uncertain == "auto":
        return [(args.robot, ROBOTS[args.robot])]

    def build() -> RobotModel:
        return load_robot(args.robot, tip=args.tip, base=args.base, uncertain=args.uncertain, task_axes=args.task_axes)

    return [(args.robot, build)]


def run(args: argparse.Namespace) -> int:
    """Run every check for the chosen robot(s), print the tables; 1 if any check failed."""
    if args.seed < 0:
        raise ValueError(f"--seed must be an integer >= 0, got {args.seed}")
    if args.samples < 1:
        raise ValueError(f"--samples must be >= 1, got {args.samples}")
    if args.n_hidden is not None and args.n_hidden < 1:
        raise ValueError(f"--n-hidden must be >= 1, got {args.n_hidden}")
    from annsym.cli import limits_from_args
    from codegen.progress import progress

    limits = limits_from_args(args)
    failed = 0
    for label, build in _robots(args):
        start = time.perf_counter()
        robot = build()
        check_budget(robot.description, args.samples, args.n_hidden, limits)
        total = N_CHECKS + (1 if args.n_hidden else 0)
        with progress(total, f"verify {robot.name}", "check") as bar:
            results = run_checks(robot, args.samples, args.seed, args.n_hidden, bar)
        m1, m2 = inertia_bounds(robot, workspace_samples(robot, args.samples, args.seed))
        bad = [r for r in results if r.status == "FAIL"]
        failed += len(bad)
        sizes = f"n = {robot.n}, m = {robot.m}, p = {robot.p}"
        print(f"annsym verify: {robot.name} ({sizes}), {args.samples} samples, seed {args.seed}")
        if label != robot.name:
            desc = robot.description
            print(f"  from {label}: {desc.reference}" if desc.reference else f"  from {label}")
            print(f"  joints: {', '.join(robot.joint_names)}")
            print(f"  uncertain φ_J: {', '.join(desc.phi_names)}")
            rule = getattr(desc, "task_axes_rule", "")
            print(f"  task axes: {''.join('xyz'[k] for k in desc.task_axes)}" + (f" ({rule})" if rule else ""))
        print(format_table(results))
        print(
            f"Property 2 over {args.samples} seeded joint samples: m1 = min λ_min(M) = {m1:.6g} kg m², "
            f"m2 = max λ_max(M) = {m2:.6g} kg m²"
        )
        note = inertia_note(robot.description)
        if note:
            print(f"note: {note}")
        verdict = "all checks passed" if not bad else f"{len(bad)} check(s) FAILED: " + ", ".join(r.check for r in bad)
        print(f"{verdict} ({time.perf_counter() - start:.1f} s)\n")
    return 1 if failed else 0
