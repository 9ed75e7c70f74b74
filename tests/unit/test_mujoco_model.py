"""The MuJoCo model of a robot description against the symbolic model (eq. 4, Property 1's h).

MuJoCo is an independent implementation: it composes the frames from the MJCF it is given (DH
rows as a joint body and a constant offset, URDF joints as bodies at their origins) and computes
M(q) by its composite-rigid-body algorithm, the bias forces by recursive Newton–Euler. The arms:
the paper's PUMA (whose links 1 and 3 break A + B ≥ C and go into the compiled model
directly), the planar test arms, the SCARA as a DH file and as a URDF (a prismatic joint), and
example-robot-data's UR5, Panda (7 joints, fingers locked off the chain), Kinova Jaco
(continuous joints) and Z1.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from annsym import verify
from annsym.dynamics import FrictionModel
from annsym.robot import RobotModel
from annsym.robots import BUILTIN_ROBOTS, load_robot
from sim.mujoco_model import TIP_SITE, import_mujoco, joint_terms, mujoco_model
from tests import tolerances as tol
from tests.arms import ARMS, DATA, ORACLE_ARMS, urdf_path

try:
    mujoco = import_mujoco()  # before any other import of mujoco: it picks the offscreen renderer
except ImportError as exc:
    pytest.skip(str(exc), allow_module_level=True)

#: configurations per arm
SAMPLES = 25
SEED = 20261215
#: the arms: built-in robots, a robot data file and the URDFs of tests/arms.py
CASES = ("puma560", "planar2", "planar3", "scara_dh", *ORACLE_ARMS)


@cache
def robot(case: str) -> RobotModel:
    if case in BUILTIN_ROBOTS:
        return RobotModel(BUILTIN_ROBOTS[case])
    if case == "scara_dh":
        return load_robot(DATA / "scara_dh.toml")
    return load_robot(urdf_path(case), tip=ARMS[case][1])


def compiled(case: str, friction: FrictionModel = FrictionModel()) -> tuple:  # noqa: B008 (frozen)
    built = mujoco_model(robot(case).description, friction, 1e-4)
    model = built.compile()
    return built, model, mujoco.MjData(model)


def rel_error(ours: np.ndarray, ref: np.ndarray) -> float:
    """max |ours − ref| / max |ref| over all samples and entries (max |ours| where ref is 0:
    an arm without damping)."""
    scale = float(np.max(np.abs(ref)))
    return float(np.max(np.abs(ours - ref))) / (scale if scale > 0 else 1.0)


@pytest.mark.parametrize("case", CASES)
def test_mass_matrix_gravity_bias_and_tip_equal_the_symbolic_model(case: str) -> None:
    """Eq. (4) and h: MuJoCo's M(q) (mj_fullM, armature = J_m G² included), G(q) (qfrc_bias at
    q̇ = 0), V(q, q̇)q̇ + G (qfrc_bias at q̇ ≠ 0), the viscous friction B G² q̇ (−qfrc_passive
    with damping only) and the tip site's position equal the symbolic model's (true φ_J) to
    MUJOCO_MODEL_REL at SAMPLES seeded configurations."""
    rob = robot(case)
    desc = rob.description
    viscous = FrictionModel(viscous=True, coulomb=False)
    _, model, data = compiled(case, viscous)
    rng = np.random.default_rng([SEED, CASES.index(case)])
    qs, vs = rob.sample_joints(rng, SAMPLES), verify.sample_velocities(rob, rng, SAMPLES)
    friction = rob.with_friction(viscous).friction
    got: dict[str, list] = {"M": [], "G": [], "bias": [], "F": [], "x": []}
    ref: dict[str, list] = {"M": [], "G": [], "bias": [], "F": [], "x": []}
    M_mj = np.zeros((model.nv, model.nv))
    for q, v in zip(qs, vs, strict=True):
        data.qpos[:], data.qvel[:] = q, 0.0
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, M_mj)
        got["M"].append(M_mj.copy())
        got["G"].append(data.qfrc_bias.copy())
        got["x"].append(data.site_xpos[model.site(TIP_SITE).id][list(desc.task_axes)].copy())
        data.qvel[:] = v
        mujoco.mj_forward(model, data)
        got["bias"].append(data.qfrc_bias.copy())
        got["F"].append(-data.qfrc_passive.copy())
        G = np.array(rob.gravity(q)).ravel()
        ref["M"].append(np.array(rob.mass_matrix(q)))
        ref["G"].append(G)
        ref["bias"].append(np.array(rob.coriolis(q, v)) @ v + G)
        ref["F"].append(np.array(friction(v)).ravel())
        ref["x"].append(np.array(rob.fk(q, rob.phi_true)).ravel())
    for key in got:
        err = rel_error(np.array(got[key]), np.array(ref[key]))
        assert err <= tol.MUJOCO_MODEL_REL, f"{case}: {key} differs by {err:.2e} relative"


def test_puma_links_the_compiler_refuses_are_written_into_the_model() -> None:
    """SPEC §2's data as given: Corke's PUMA links 1 (0, 0.35, 0) and 3 (0.066, 0.086, 0.0125)
    break A + B ≥ C, which MuJoCo's compiler refuses; the compiled model carries their true mass
    and principal moments (and M(q) agrees, previous test)."""
    built, model, _ = compiled("puma560")
    assert [o.body for o in built.overrides] == ["link1", "link3"]
    links = robot("puma560").description.links
    for o, link in zip(built.overrides, (links[0], links[2]), strict=True):
        body = model.body(o.body).id
        assert model.body_mass[body] == link.mass
        assert sorted(model.body_inertia[body]) == pytest.approx(sorted(link.inertia), abs=1e-15)


def test_drive_terms_are_the_reflected_drive_data() -> None:
    """SPEC §2 at the link side: armature J_m G², damping B G², frictionloss |G| (Tc+ − Tc−)/2
    in the compiled joints; the mean |G| (Tc+ + Tc−)/2 is the part MuJoCo cannot represent."""
    desc = robot("puma560").description
    _, model, _ = compiled("puma560")
    for k, (d, t) in enumerate(zip(desc.drives, joint_terms(desc, FrictionModel()), strict=True)):
        assert model.dof_armature[k] == pytest.approx(d.motor_inertia * d.gear_ratio**2, rel=1e-15)
        assert model.dof_damping[k] == pytest.approx(d.viscous * d.gear_ratio**2, rel=1e-15)
        assert model.dof_frictionloss[k] == pytest.approx(abs(d.gear_ratio) * (d.coulomb_pos - d.coulomb_neg) / 2)
        assert t.coulomb_offset == pytest.approx(abs(d.gear_ratio) * (d.coulomb_pos + d.coulomb_neg) / 2)
    off = compiled("puma560", FrictionModel(viscous=False, coulomb=False))[1]
    assert not off.dof_damping.any() and not off.dof_frictionloss.any()


def test_dry_friction_holds_at_rest_where_the_smoothed_one_does_not() -> None:
    """How the two Coulomb models differ (README): at rest, a torque δ below the friction bound
    on top of gravity accelerates the symbolic plant by M⁻¹δ (its tanh(q̇/v_s) switch is 0 at
    q̇ = 0), while MuJoCo's frictionloss is a constraint that holds the joint: its friction force
    opposes δ, stays within the bound, and leaves only the soft constraint's creep (solimp's
    impedance d ≥ 0.9 by default: under 10 % of M⁻¹δ). Above the bound both models slide with
    the full friction: MuJoCo's force saturates at the bound."""
    rob = robot("puma560")
    built, model, data = compiled("puma560")
    bound = np.array([t.frictionloss for t in built.terms])
    q = np.array([0.3, -0.8, 1.1])
    delta = 0.5 * bound * np.array([1.0, -1.0, 1.0])
    data.qpos[:], data.qvel[:] = q, 0.0
    data.qfrc_applied[:] = np.array(rob.gravity(q)).ravel() + delta
    mujoco.mj_forward(model, data)
    free = np.linalg.solve(np.array(rob.mass_matrix(q)), delta)
    friction = data.qfrc_constraint
    assert np.all(np.sign(friction) == -np.sign(delta)) and np.all(np.abs(friction) <= bound)
    assert np.linalg.norm(data.qacc) < 0.1 * np.linalg.norm(free)
    data.qfrc_applied[:] = np.array(rob.gravity(q)).ravel() + 4 * delta  # twice the bound
    mujoco.mj_forward(model, data)
    assert data.qfrc_constraint == pytest.approx(-bound * np.sign(delta), rel=1e-12)


def test_compare_variants_isolate_the_friction_models(capsys: pytest.CaptureFixture[str]) -> None:
    """``python -m sim.mujoco_compare``'s variants: "coulomb-symmetric" gives both plants the
    symmetric Tc± = ±(Tc+ − Tc−)/2 — the very dry friction MuJoCo's frictionloss carries, with
    no mean left out —, "none" switches friction off; a bad --duration is one line."""
    import annsym
    from sim import mujoco_compare

    base = annsym.Scenario()
    sym = mujoco_compare.variant_scenario(base, "coulomb-symmetric")
    terms = joint_terms(sym.robot, sym.friction)
    for d, d0, t in zip(sym.robot.drives, base.robot.drives, terms, strict=True):
        assert d.coulomb_pos == -d.coulomb_neg == (d0.coulomb_pos - d0.coulomb_neg) / 2
        assert t.coulomb_offset == 0.0 and t.frictionloss == abs(d.gear_ratio) * d.coulomb_pos
    assert sym.params == base.params and sym.friction.coulomb
    none = mujoco_compare.variant_scenario(base, "none").friction
    assert not none.viscous and not none.coulomb
    assert mujoco_compare.main(["--duration", "-1"]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and "--duration" in err[0]
