"""Scenario defaults derived from a robot's model, for arms nobody tuned a scenario for.

Each rule is a named function of the model; :class:`annsym.scenario.Scenario` calls them only
where neither the user nor the robot's preset (:mod:`annsym.robots.presets`) gives a value.

- :func:`initial_configuration` — q(0): the middle of the joint ranges when the tip Jacobian
  is well conditioned there (and, with effort limits, gravity takes at most half of each),
  else the nearest such configuration of a seeded sample of the ranges;
- :func:`reach` — the largest ‖x(q) − x_base‖ over a seeded sample [m] (sizes the trajectories);
- :func:`chain_reach` — the reach the tracking goal is measured against (issue 18): the
  distances from the first moving joint to the next and so on to the tip, plus prismatic travel;
- :func:`derived_trajectories` — a circle around x(q0) (the default) and a line from x(q0),
  both sized from the reach as the paper's line is for the PUMA (5 cm off x(0) for a reach of
  about 0.9 m; 3.7 cm/s);
- :func:`disturbance_scale` — the paper's τ_ed scaled per joint by the joint's own load;
- :func:`derived_params` — the controller's gains and bounds (the rule, and
  :func:`rule_numbers` its figures for ``summary.json``).
"""

from __future__ import annotations

import itertools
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
#: below this normalised manipulability at every sampled configuration, J is taken to have rank
#: < m everywhere: the tip cannot move along every task axis, and no q(0) can be derived [-]
SINGULAR_EVERYWHERE = 1e-6
#: the largest share of a joint's effort limit that gravity may take at q(0) [-]
GRAVITY_SHARE = 0.5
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


def holds_itself(robot: RobotModel, qs: np.ndarray) -> np.ndarray:
    """For each configuration of ``qs`` (k×n): True when gravity takes at most GRAVITY_SHARE of
    every joint's effort limit there, |G_i(q)| ≤ GRAVITY_SHARE · effort_i (always True without
    effort limits)."""
    effort = np.asarray(robot.description.effort_limits, dtype=float)
    qs = np.atleast_2d(qs)
    if effort.size != robot.n:
        return np.ones(len(qs), dtype=bool)
    g = np.abs(evaluate(robot.gravity, qs)[0].reshape(len(qs), robot.n))
    return np.all(g <= GRAVITY_SHARE * effort[None, :], axis=1)


def initial_configuration(robot: RobotModel) -> tuple[float, ...]:
    """q(0) [rad], see the module docstring; with effort limits, also one where gravity takes at
    most GRAVITY_SHARE of each joint's limit (:func:`holds_itself`), so that the arm can hold
    itself there and track with the rest."""
    ranges = robot.description.joint_ranges or ((-np.pi, np.pi),) * robot.n
    mid = np.array([(lo + hi) / 2 for lo, hi in ranges])
    if manipulability(robot, mid) >= MIN_MANIPULABILITY and holds_itself(robot, mid)[0]:
        return tuple(float(v) for v in mid)
    candidates = _samples(robot)
    scores = np.array([manipulability(robot, q) for q in candidates])
    holds = holds_itself(robot, candidates)
    good = (scores >= MIN_MANIPULABILITY) & holds
    if not np.any(good):
        good = scores >= MIN_MANIPULABILITY
    if not np.any(good):
        best = float(scores.max())
        if not best > SINGULAR_EVERYWHERE:
            raise ValueError(
                f"robot {robot.description.name!r}: the tip cannot move along every task axis: J(q) has rank < "
                f"{robot.m} at all {len(candidates)} sampled configurations (largest normalised manipulability "
                f"{best:.1e}); a tip on the last joint's axis does not move with it: choose another tip link "
                "(--tip) or fewer task axes (--task-axes)"
            )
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


def _travel(ranges: tuple, k: int) -> float:
    """The travel hi − lo [m] of actuated joint ``k`` from its range (0 without a range)."""
    return float(ranges[k][1] - ranges[k][0]) if ranges else 0.0


def chain_reach(robot: RobotModel) -> float:
    """The reach of the tracking goal [m] (issue 18): the distance from the first moving joint to
    the next, and so on to the tip, plus the travel of every prismatic joint (hi − lo of its
    range); uncertain lengths at their true values φ_J.

    The joints' origins are taken at q = 0 (the distance between two consecutive moving joints,
    or from the last one to the tip, rides on one rigid body: it does not depend on q): a chain
    (URDF) uses each actuated joint's origin, a DH table the origin of frame i−1, which lies on
    joint i's axis; fixed joints and locked DH rows only carry the next origin. An upper bound of
    max_q ‖x(q) − x(joint 1)‖ (triangle inequality): planar2 1.8 m (l1 + l2), the PUMA
    a2 + ‖(a3, d3, d4)‖ = 0.889 m (its wrist locked), the SCARA's DH file 1.122 m.
    """
    import casadi as ca

    from annsym.kinematics import link_frames

    desc = robot.description
    q, phi = ca.SX.sym("q", robot.n), ca.SX.sym("phi", desc.p)
    frames = ca.Function("reach_frames", [q, phi], [T[0:3, 3] for T in link_frames(desc, q, phi)])
    origins = [np.ravel(v.full()) for v in frames(np.zeros(robot.n), np.array(desc.phi_true))]
    if hasattr(desc, "dh"):  # joint i turns about z_{i-1}: the origin of frame i − 1
        joints = [np.zeros(3), *origins[: desc.n_actuated - 1]]
        prismatic = [row.prismatic for row in desc.dh[: desc.n_actuated]]
    else:  # joint k's child frame sits at joint k's origin
        moving = [k for k, joint in enumerate(desc.joints) if joint.actuated]
        joints = [origins[k] for k in moving]
        prismatic = [desc.joints[k].type == "prismatic" for k in moving]
    points = [*joints, origins[-1]]
    length = sum(float(np.linalg.norm(b - a)) for a, b in itertools.pairwise(points))
    return length + sum(_travel(desc.joint_ranges, k) for k, moves in enumerate(prismatic) if moves)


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
#: their ratio, joint by joint
PAPER_DISTURBANCE_AMPLITUDE = 5.0
DISTURBANCE_PER_GRAVITY = 5.0 / 37.5


def disturbance_scale(robot: RobotModel) -> tuple[float, ...]:
    """Per-joint scale s_i [-] of the paper's waveforms: the paper's 5 N m are to the PUMA what
    τ_ed,i is to joint i's own load, its largest gravity torque max_q |G_i| or its largest
    inertia max_q M_ii, whichever is the larger relative to the PUMA's (37.5 N m, m2 = 5.296 kg m²):
    s_i = max(max_q |G_i| / 37.5 N m, max_q M_ii / 5.296 kg m²).

    One scale for every joint (from the largest gravity torque of the arm) put the shoulder's
    disturbance on the wrist: 16 N m on a UR10 wrist of 0.0005 kg m², which no feedback at a
    few kHz can reject (SPEC §8: its gain is bounded by 2 M_ii / T_s)."""
    g_max = np.max(np.abs(evaluate(robot.gravity, _samples(robot, 256))[0]), axis=0).ravel()
    m_max = largest_diagonal_inertia(robot)
    scale = np.maximum(g_max / REFERENCE_GRAVITY, m_max / REFERENCE_M2)
    return tuple(float(v) for v in scale)


# --- controller parameters --------------------------------------------------------------------
#: The PUMA's figures the paper's gains were tuned for (this model, SPEC §2): Property 2
#: bounds of M over the joint ranges [kg m²] (``annsym verify``: m1 = 0.838, m2 = 5.296) and
#: the largest gravity torque [N m]. A derived parameter keeps its ratio to these.
REFERENCE_M1 = 0.838
REFERENCE_M2 = 5.296
REFERENCE_GRAVITY = 37.5
#: posture gain k_λ of redundant arms [1/s] **(choice)**
POSTURE_GAIN = 1.0
#: the derived sample rate [Hz] (the paper-like rate of SPEC §6); the gains are sized so that
#: it is RATE_MARGIN times the sampled-stability limit of SPEC §8 (with GAIN_RESERVE to spare)
MIN_RATE = 4000.0
RATE_MARGIN = 3.0
RATE_STEP = 500.0
#: the derived per-joint gains use this fraction of what RATE_MARGIN allows [-]
GAIN_RESERVE = 0.9
#: the share of the lightest joint's gain budget given to the robust term's slope [-]
ROBUST_SHARE = 0.5
#: K1 per controller rate [-]: K1 = K1_PER_RATE · f (10 /s at 4 kHz: twice the paper's 5 /s, the
#: outer loop's pole still 400× below the rate); e1's ultimate bound falls as 1/K1 (deviation 11)
K1_PER_RATE = 1.0 / 400.0
#: smallest inertia a joint is sized for [kg m²] (a massless joint would get no gain)
MIN_INERTIA = 1e-9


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
    ranges (the PUMA's joint 3: 2·0.94/2278 s, about 1.2 kHz). Optimistic for a coupled M (see
    :func:`coupled_stability_rate`)."""
    _, _, m_ii = inertia_bounds(robot)
    slope = 2 * k_u * delta_M**2 / epsilon
    return float(np.max((np.asarray(K2, dtype=float) + slope) / (2 * np.maximum(m_ii, 1e-12))))


def _largest_rate_per_gain(robot: RobotModel, gains: np.ndarray) -> float:
    """max_q λ_max(M(q)⁻¹ diag(gains)) [1/s] over the seeded sample (``gains``: n, N m s/rad)."""
    Ms = _mass_matrices(robot)
    root = np.sqrt(np.asarray(gains, dtype=float))
    # λ(M⁻¹ G) = λ(G^½ M⁻¹ G^½), symmetric: eigvalsh of the batch
    sym = root[None, :, None] * np.linalg.inv(Ms) * root[None, None, :]
    return float(np.max(np.linalg.eigvalsh(sym)))


def coupled_stability_rate(robot: RobotModel, K2: np.ndarray, delta_M: float, epsilon: float, k_u: float) -> float:
    """The lowest controller rate [Hz] at which the held torque is stable in the small, with the
    coupling of M: the velocity error obeys ė2 ≈ −M(q)⁻¹ (K2 + s I) e2 in the small (s = 2 k_u
    δ_M1²/ε1, the slope of (23) at e2 = 0), and a torque held for T_s keeps it stable when
    T_s λ_max(M⁻¹(K2 + s I)) < 2: f_min = max_q λ_max / 2 over the seeded sample. Equal to
    :func:`stability_rate` for a diagonal M, larger otherwise (the Panda's derived gains of a
    per-joint rule: 8×)."""
    slope = 2 * k_u * delta_M**2 / epsilon
    return _largest_rate_per_gain(robot, np.asarray(K2, dtype=float) + slope) / 2


def gain_per_inertia(rate: float) -> float:
    """κ [1/s]: the small-signal gain per unit of inertia (K2_i + 2 k_u δ_M1²/ε1) / M_ii that a
    sampled loop at ``rate`` [Hz] holds with RATE_MARGIN to the limit of SPEC §8,
    T_s ≲ 2 M_ii / (K2_i + 2 k_u δ_M1²/ε1), and GAIN_RESERVE to spare: κ = GAIN_RESERVE · 2 f / RATE_MARGIN
    (4 kHz: 2400 /s; the paper's PUMA has (50 + 2228)/0.94 ≈ 2420 /s on joint 3)."""
    return GAIN_RESERVE * 2.0 * rate / RATE_MARGIN


def effective_inertia(robot: RobotModel) -> np.ndarray:
    """Per joint d_i = min_q 1 / (M(q)⁻¹)_ii [kg m² or kg] over the seeded sample: the inertia
    joint i shows when the other joints are free (M_ii minus what they take, a Schur
    complement; ≤ M_ii), at its smallest."""
    inverse = np.linalg.inv(_mass_matrices(robot))
    return np.maximum(1.0 / np.max(np.diagonal(inverse, axis1=1, axis2=2), axis=0), MIN_INERTIA)


def coupling(robot: RobotModel) -> float:
    """ρ ≥ 1 [-]: max_q λ_max(M(q)⁻¹ diag(d)) over the seeded sample (d:
    :func:`effective_inertia`), how much the coupling of M raises the per-unit-inertia gain of a
    loop whose gains are proportional to d (1 for a diagonal M; 1.4–2.6 for the zoo's arms)."""
    return max(1.0, _largest_rate_per_gain(robot, effective_inertia(robot)))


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
    lam = _largest_rate_per_gain(robot, k)  # max_q λ_max(M⁻¹ K)
    ratio = k / np.diagonal(_mass_matrices(robot), axis1=1, axis2=2).min(axis=0)
    i = int(np.argmax(ratio))
    out |= {"bound_s": PLANT_STEP_SAFETY / lam, "stiffness_per_s": lam, "joint": i + 1}
    out["joint_stiffness_per_s"] = float(ratio[i])
    return out


def derived_params(robot: RobotModel, base: dict) -> tuple[dict, tuple[str, ...]]:
    """Controller parameters for an arm nobody tuned, from the paper's values in ``base`` (the
    keys of :class:`annsym.params.ControllerParams`), and the names of those derived. The rule
    gives every joint the PUMA's high small-signal gain per unit of inertia that the sampled
    loop allows (SPEC §8), through K2 rather than through the one robust term shared by a heavy
    shoulder and a light wrist:

    - sample_rate f = MIN_RATE; κ = :func:`gain_per_inertia` (f) / ρ (2400 /s at 4 kHz over the
      coupling ρ of M, :func:`coupling`), so that max_q λ_max(M⁻¹(K2 + s I)) = κ ρ = GAIN_RESERVE · 2 f /
      RATE_MARGIN over the sample: the rate is RATE_MARGIN / GAIN_RESERVE times the coupled limit
      (:func:`coupled_stability_rate`);
    - δ_M1 = δ_paper · max(g / g_PUMA, m2 / m2_PUMA) (the same bound relative to the gravity
      load, or to the inertia for an arm that gravity does not load);
    - ε1 such that the robust term's slope s = 2 k_u δ_M1²/ε1 of (23) is ROBUST_SHARE of the
      lightest joint's budget: s = ROBUST_SHARE · κ · min_i d_i (d: :func:`effective_inertia`);
    - K2_i = κ · d_i − s (every joint at the same margin to the sampled-stability limit);
    - K1 = K1_PER_RATE · f on every task axis (10 /s at 4 kHz; e1's ultimate bound falls as
      1/K1, README deviation 11; the initial offset's transient is what limits it, through the
      torque limits: a larger K1 is what ``annsym tune`` buys under its constraints);
    - tau_max = "effort" where the description gives effort limits (a URDF's);
    - k_lambda = POSTURE_GAIN for a redundant arm (n > m).
    """
    _, m2, _ = inertia_bounds(robot)
    g = gravity_load(robot)
    rate = MIN_RATE
    m_ii = effective_inertia(robot)
    kappa = gain_per_inertia(rate) / coupling(robot)
    out = dict(base)
    delta = base["delta_M"] * max(g / REFERENCE_GRAVITY, m2 / REFERENCE_M2)
    slope = ROBUST_SHARE * kappa * float(np.min(m_ii))
    out["delta_M"] = delta
    out["epsilon"] = 2 * base["k_u"] * delta**2 / slope
    out["K2"] = tuple(float(v) for v in kappa * m_ii - slope)
    out["sample_rate"] = rate
    out["K1"] = (K1_PER_RATE * rate,) * robot.m
    derived = ["K1", "K2", "delta_M", "epsilon", "sample_rate"]
    if len(robot.description.effort_limits) == robot.n:
        out["tau_max"] = "effort"
        derived.append("tau_max")
    if robot.n > robot.m:
        out["k_lambda"] = POSTURE_GAIN
        derived.append("k_lambda")
    return out, tuple(derived)


def rule_numbers(robot: RobotModel, params: dict) -> dict:
    """The derived-defaults rule and its numbers for ``robot`` (JSON-able, SI units), as
    ``summary.json["derived_defaults"]`` reports them beside the names of what was derived."""
    m_ii = effective_inertia(robot)
    rate = float(params["sample_rate"])
    rho = coupling(robot)
    slope = 2 * params["k_u"] * params["delta_M"] ** 2 / params["epsilon"]
    K2 = np.broadcast_to(np.asarray(params["K2"], dtype=float), (robot.n,))
    limit = coupled_stability_rate(robot, K2, params["delta_M"], params["epsilon"], params["k_u"])
    return {
        "rule": (
            "K2_i = kappa * d_i - s, d_i = min_q 1 / (M^-1)_ii, s = 2 k_u delta_M^2 / epsilon = ROBUST_SHARE * kappa "
            "* min_i d_i, kappa = GAIN_RESERVE * 2 f / RATE_MARGIN / rho, rho = max_q lambda_max(M^-1 diag(d)); "
            "delta_M = 20 N m * max(gravity load / 37.5 N m, "
            "m2 / 5.296 kg m^2); K1 = K1_PER_RATE * f; tau_max the effort limits where given; "
            "disturbance_i = max(max_q |G_i| / 37.5 N m, max_q M_ii / 5.296 kg m^2)"
        ),
        "reach_m": chain_reach(robot),
        "sample_rate_hz": rate,
        "rate_margin": RATE_MARGIN,
        "gain_reserve": GAIN_RESERVE,
        "robust_share": ROBUST_SHARE,
        "K1_per_rate": K1_PER_RATE,
        "coupling_rho": rho,
        "kappa_per_s": gain_per_inertia(rate) / rho,
        "effective_inertia_d": [float(v) for v in m_ii],
        "robust_slope": float(slope),
        "K1": [float(v) for v in np.atleast_1d(params["K1"])],
        "K2": [float(v) for v in K2],
        "delta_M": float(params["delta_M"]),
        "epsilon": float(params["epsilon"]),
        "stability_rate_hz": limit,
        "stability_rate_per_joint_hz": stability_rate(robot, K2, params["delta_M"], params["epsilon"], params["k_u"]),
        "rate_over_limit": rate / limit,
        "disturbance_scale": list(disturbance_scale(robot)),
    }
