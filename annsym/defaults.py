"""Scenario defaults derived from a robot's model, for arms nobody tuned a scenario for.

Each rule is a named function of the model; :class:`annsym.scenario.Scenario` calls them only
where neither the user nor the robot's preset (:mod:`annsym.robots.presets`) gives a value.

- :func:`initial_configuration` — q(0): the middle of the joint ranges when the tip Jacobian
  is well conditioned there, else the best-conditioned of a seeded sample of the ranges;
- :func:`reach` — the largest ‖x(q) − x_base‖ over a seeded sample [m];
- :func:`derived_trajectories` — a circle around x(q0) (the default) and a line from x(q0),
  both sized from the reach as the paper's line is for the PUMA (5 cm off x(0) for a reach of
  about 0.9 m; 3.7 cm/s).
"""

from __future__ import annotations

import math

import numpy as np

from annsym.batch import evaluate
from annsym.robot import RobotModel
from annsym.trajectory import Circle, Line, Trajectory

#: seed of every sample drawn here (defaults are reproducible)
SEED = 20261215
#: joint samples for the reach and for the fallback initial configuration
SAMPLES = 512
#: normalised manipulability √det(JJᵀ)/s^m (as in the controller's singularity policy) that
#: the initial configuration must exceed to be kept [-]
MIN_MANIPULABILITY = 0.5
#: the paper's line relative to the PUMA's reach (0.86 m): x_d(0) − x(0) ≈ 0.058 reach per
#: axis and speed ≈ 0.043 reach per second
OFFSET_PER_REACH = 0.058
SPEED_PER_REACH = 0.043
#: period of the derived circle [s]
CIRCLE_PERIOD = 10.0


def manipulability(robot: RobotModel, q: np.ndarray) -> float:
    """√det(J Jᵀ) / s^m with s² = ‖J‖_F²/m: 1 for a Jacobian whose singular values are equal,
    0 at a singularity (J at the true φ_J)."""
    J = robot.jacobian(q, robot.phi_true).full()
    m = J.shape[0]
    s2 = float(np.sum(J * J)) / m
    if s2 <= 0:
        return 0.0
    return float(np.sqrt(max(np.linalg.det(J @ J.T), 0.0)) / s2 ** (m / 2))


def _samples(robot: RobotModel, count: int = SAMPLES) -> np.ndarray:
    return robot.sample_joints(np.random.default_rng(SEED), count)


def initial_configuration(robot: RobotModel) -> tuple[float, ...]:
    """q(0) [rad], see the module docstring."""
    ranges = robot.description.joint_ranges or ((-np.pi, np.pi),) * robot.n
    mid = np.array([(lo + hi) / 2 for lo, hi in ranges])
    if manipulability(robot, mid) >= MIN_MANIPULABILITY:
        return tuple(float(v) for v in mid)
    candidates = _samples(robot)
    scores = np.array([manipulability(robot, q) for q in candidates])
    good = scores >= MIN_MANIPULABILITY
    if not np.any(good):
        return tuple(float(v) for v in candidates[int(np.argmax(scores))])
    # the well-conditioned sample nearest the middle of the ranges (relative to their widths)
    width = np.array([hi - lo for lo, hi in ranges])
    dist = np.linalg.norm((candidates[good] - mid) / width, axis=1)
    return tuple(float(v) for v in candidates[good][int(np.argmin(dist))])


def reach(robot: RobotModel) -> float:
    """max ‖x(q) − x_base‖ over a seeded sample of the joint ranges [m] (x_base: the base
    origin on the task axes)."""
    xs = np.array([robot.fk(q, robot.phi_true).full().ravel() for q in _samples(robot, 256)])
    return float(np.max(np.linalg.norm(xs, axis=1)))


def derived_trajectories(robot: RobotModel, q0: tuple[float, ...]) -> tuple[tuple[str, Trajectory], ...]:
    """("circle", ...) then ("line", ...): see the module docstring."""
    x0 = robot.fk(np.array(q0), robot.phi_true).full().ravel()
    r = reach(robot)
    offset = OFFSET_PER_REACH * r
    # a line towards the base, so that it stays inside the reach for long
    inward = -x0 / max(float(np.linalg.norm(x0)), 1e-9)
    start = x0 - offset / np.sqrt(robot.m)
    line = Line(start=tuple(float(v) for v in start), velocity=tuple(float(v) for v in SPEED_PER_REACH * r * inward))
    out: list[tuple[str, Trajectory]] = [("line", line)]
    if robot.m >= 2:
        circle = Circle(centre=tuple(float(v) for v in x0), radius=offset, period=CIRCLE_PERIOD, plane=(0, 1))
        out.insert(0, ("circle", circle))
    return tuple(out)


#: the paper's disturbance amplitude (largest waveform, joint 1) [N m] and the PUMA's largest
#: gravity torque over its ranges (≈ 37.5 N m at q = 0 on joint 2): a derived disturbance keeps
#: their ratio
PAPER_DISTURBANCE_AMPLITUDE = 5.0
DISTURBANCE_PER_GRAVITY = 5.0 / 37.5


def disturbance_scale(robot: RobotModel) -> tuple[float, ...]:
    """Per-joint scale of the paper's waveforms so that their amplitude relative to the largest
    gravity torque over the joint ranges is the paper's on the PUMA (one scale for all joints;
    1 N m of gravity is assumed for an arm that gravity does not load)."""
    g_max = max(float(np.max(np.abs(robot.gravity(q).full()))) for q in _samples(robot, 256))
    s = DISTURBANCE_PER_GRAVITY * max(g_max, 1.0) / PAPER_DISTURBANCE_AMPLITUDE
    return (s,) * robot.n


# --- controller parameters --------------------------------------------------------------------
#: The PUMA's figures the paper's gains were tuned for (this model, SPEC §2): Property 2
#: bounds of M over the joint ranges [kg m²] (``annsym verify``: m1 = 0.838, m2 = 5.296) and
#: the largest gravity torque [N m]. A derived parameter keeps its ratio to these.
REFERENCE_M1 = 0.838
REFERENCE_M2 = 5.296
REFERENCE_GRAVITY = 37.5
#: posture gain k_λ of redundant arms [1/s] **(choice)**
POSTURE_GAIN = 1.0
#: the derived sample rate is at least this [Hz] and at least RATE_MARGIN times the
#: sampled-stability limit; rounded up to RATE_STEP
MIN_RATE = 4000.0
RATE_MARGIN = 3.0
RATE_STEP = 500.0


#: M(q) counts as singular when its smallest eigenvalue is below this fraction of its largest:
#: the rounding of its entries (a joint that moves nothing gives 0 up to ~1e-16 relative)
SINGULAR_REL = 1e-12


def _mass_matrices(robot: RobotModel, count: int = 256) -> np.ndarray:
    """M(q) (count×n×n) [kg m²] at the seeded sample of the joint ranges, in one mapped call."""
    return evaluate(robot.mass_matrix, _samples(robot, count))[0]


def inertia_bounds(robot: RobotModel) -> tuple[float, float, np.ndarray]:
    """Property 2 over a seeded sample of the joint ranges: the smallest and largest eigenvalue
    of M(q) [kg m²] (m1, m2) and per joint the smallest diagonal entry min_q M_ii [kg m²].
    ValueError when M(q) is not positive definite there (m1 <= 0)."""
    Ms = _mass_matrices(robot)
    eig = np.linalg.eigvalsh(Ms)
    m1, m2 = float(eig.min()), float(eig.max())
    if not m1 > SINGULAR_REL * m2:  # also NaN
        raise ValueError(
            f"{robot.name}: the mass matrix M(q) is not positive definite (smallest eigenvalue {m1:.3g} kg m² "
            "over a sample of the joint ranges; Property 2 needs it): a joint moves no inertia, e.g. its "
            "links' mass lies on its axis"
        )
    return m1, m2, np.diagonal(Ms, axis1=1, axis2=2).min(axis=0)


def largest_diagonal_inertia(robot: RobotModel) -> np.ndarray:
    """Per joint max_q M_ii over a seeded sample of the joint ranges [kg m²]."""
    return np.diagonal(_mass_matrices(robot), axis1=1, axis2=2).max(axis=0)


def gravity_load(robot: RobotModel) -> float:
    """max_q ‖G(q)‖∞ over a seeded sample of the joint ranges [N m]."""
    return float(np.max(np.abs(evaluate(robot.gravity, _samples(robot, 256))[0])))


def stability_rate(robot: RobotModel, K2: np.ndarray, delta_M: float, epsilon: float, k_u: float) -> float:
    """The lowest controller rate [Hz] at which the held torque is stable in the small, per SPEC
    §8: T_s ≲ 2 M_ii / (K2_i + 2 k_u δ_M1² / ε1) on every joint, M_ii at its smallest over the
    ranges (the PUMA's joint 3: 2·0.94/2278 s, about 1.2 kHz)."""
    _, _, m_ii = inertia_bounds(robot)
    slope = 2 * k_u * delta_M**2 / epsilon
    return float(np.max((np.asarray(K2, dtype=float) + slope) / (2 * np.maximum(m_ii, 1e-12))))


# --- plant step -------------------------------------------------------------------------------
#: Safety factor c of the plant step rule h <= c / λ (:func:`plant_step_rule`) **(choice)**:
#: RK4 on ẋ = −λx is stable for hλ <= 2.785; c = 1 keeps the stiffest friction mode well
#: inside it (and covers a study's φ_J changing M by a little).
PLANT_STEP_SAFETY = 1.0


def friction_slopes(robot: RobotModel) -> np.ndarray:
    """Per joint the largest slope ∂F_i/∂q̇_i of the plant's friction (SPEC §2, the model's
    :attr:`annsym.robot.RobotModel.friction_model`) [N m s/rad]:
    B G² (viscous) plus |G| max(|Tc+|, |Tc−|) / v_s (the smoothed Coulomb term |G| Tc(q̇) has
    slope |G| (1 − s²)(a + 2bs) / v_s, s = tanh(q̇/v_s), a, b the odd and even halves of Tc;
    its largest magnitude is at most max(|Tc+|, |Tc−|) / v_s, reached at q̇ = 0 when Tc is odd)."""
    friction = robot.friction_model
    slopes = []
    for drive in robot.description.drives:
        k = drive.viscous * drive.gear_ratio**2 if friction.viscous else 0.0
        if friction.coulomb:
            k += abs(drive.gear_ratio) * max(abs(drive.coulomb_pos), abs(drive.coulomb_neg)) / friction.v_s
        slopes.append(abs(k))
    return np.array(slopes, dtype=float)


def plant_step_rule(robot: RobotModel) -> dict:
    """The plant's stiffness bound on its RK4 step (SPEC §7): h <= c / λ [s], λ [1/s] the
    largest eigenvalue of M(q)⁻¹ K over the seeded sample of the joint ranges, K = diag(k_i)
    the friction slopes (:func:`friction_slopes`), c = :data:`PLANT_STEP_SAFETY`. λ is at least
    max_i k_i / min_q M_ii (the joint alone) and at most max_i k_i / m1 (Property 2): the
    joint-by-joint ratio is not enough where the inertia couples, as on an arm whose light
    wrist rides on heavier joints (the eigenvalue counts the inertia the wrist sees).

    Returns ``bound_s`` (inf without friction), ``stiffness_per_s`` (λ), ``safety``, the
    largest ``slope`` k_i [N m s/rad] and the ``joint`` (1-based) of the largest k_i / M_ii
    with that ratio ``joint_stiffness_per_s`` [1/s] (None and 0 without friction)."""
    k = friction_slopes(robot)
    out = {"bound_s": math.inf, "stiffness_per_s": 0.0, "safety": PLANT_STEP_SAFETY, "slope": float(k.max())}
    out |= {"joint": None, "joint_stiffness_per_s": 0.0}
    if not np.any(k > 0):
        return out
    Ms = _mass_matrices(robot)
    root = np.sqrt(k)
    scaled = root[:, None] * np.linalg.inv(Ms) * root[None, :]  # K^½ M⁻¹ K^½: the eigenvalues of M⁻¹ K
    lam = float(np.linalg.eigvalsh(scaled).max())
    ratio = k / np.diagonal(Ms, axis1=1, axis2=2).min(axis=0)
    i = int(np.argmax(ratio))
    out |= {"bound_s": PLANT_STEP_SAFETY / lam, "stiffness_per_s": lam, "joint": i + 1}
    out["joint_stiffness_per_s"] = float(ratio[i])
    return out


def derived_params(robot: RobotModel, base: dict) -> tuple[dict, tuple[str, ...]]:
    """Controller parameters for an arm nobody tuned, from the paper's values in ``base`` (the
    keys of :class:`annsym.params.ControllerParams`), and the names of those derived:

    - K2_i = K2_paper · max_q M_ii / m2_PUMA (the same damping per unit inertia, joint by
      joint: a light wrist joint gets a small gain, so the held torque stays stable at a rate
      set by the robust term);
    - δ_M1 = δ_paper · max(g / g_PUMA, m2 / m2_PUMA) (the same bound relative to the gravity
      load, or to the inertia for an arm that gravity does not load);
    - ε1 = ε_paper · (δ_M1/δ_paper)² · m1_PUMA / m1 (the slope 2 k_u δ_M1²/ε1 of (23) per unit
      of the smallest inertia stays the PUMA's, so the sampled-stability limit does too);
    - sample_rate: the larger of MIN_RATE and RATE_MARGIN × :func:`stability_rate`;
    - k_lambda = POSTURE_GAIN for a redundant arm (n > m).
    """
    m1, m2, _ = inertia_bounds(robot)
    m_ii = largest_diagonal_inertia(robot)
    g = gravity_load(robot)
    out = dict(base)
    inertia = m2 / REFERENCE_M2
    out["K2"] = tuple(k * mi / REFERENCE_M2 for k, mi in zip(base["K2"], m_ii, strict=True))
    delta = base["delta_M"] * max(g / REFERENCE_GRAVITY, inertia)
    out["delta_M"] = delta
    out["epsilon"] = base["epsilon"] * (delta / base["delta_M"]) ** 2 * REFERENCE_M1 / max(m1, 1e-12)
    f_min = stability_rate(robot, np.array(out["K2"]), delta, out["epsilon"], base["k_u"])
    out["sample_rate"] = max(MIN_RATE, RATE_STEP * np.ceil(RATE_MARGIN * f_min / RATE_STEP))
    derived = ["K2", "delta_M", "epsilon", "sample_rate"]
    if robot.n > robot.m:
        out["k_lambda"] = POSTURE_GAIN
        derived.append("k_lambda")
    return out, tuple(derived)
