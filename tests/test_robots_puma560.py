"""Tests of the PUMA560 robot folder (models/puma560) against Corke's toolbox."""

from __future__ import annotations

import logging
import os
import tempfile
import warnings

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.multibody.tree import MultibodyForces
from pydrake.systems.framework import DiagramBuilder

from drake_ff import robots
from drake_ff.errors import ConfigError
from drake_ff.robots import get_robot, load_motors, model_file

PUMA560_JOINTS = get_robot("puma560").joint_names
PUMA = robots.get_robot("puma560")

PUMA560_URDF = "puma560.urdf"

rtb = pytest.importorskip("roboticstoolbox")

SEED = 560
N_STATES = 200
# Effect of the link-3 fix (Izz3 0.0125 -> 0.020), as stated in the URDF's
# comment, with a small margin: largest |torque change| [N m] per joint.
LINK3_BOUND_RANDOM = np.array([0.11, 0.033, 0.033, 1e-12, 1e-12, 1e-12])
LINK3_BOUND_TRAJECTORY = np.array([0.038, 0.0091, 0.0091, 1e-12, 1e-12, 1e-12])


def toolbox(fix_link1: bool = True, fix_link3: bool = True):
    """The toolbox's Puma560 with Jm = 0, no friction and optionally the fixes."""
    r = rtb.models.DH.Puma560().nofriction(coulomb=True, viscous=True)
    for link in r.links:
        link.Jm = 0.0
    if fix_link1:
        r.links[0].m = 1.0
        r.links[0].I = np.diag([0.18, 0.35, 0.18])
    if fix_link3:
        r.links[2].I = np.diag([0.066, 0.086, 0.020])
    return r


@pytest.fixture(scope="module")
def bare():
    plant = PUMA.make_plant(kind="bare")
    return plant, plant.CreateDefaultContext()


@pytest.fixture(scope="module")
def states(bare):
    plant, _ = bare
    lo, hi = robots.joint_positions_limits(plant)
    rng = np.random.default_rng(SEED)
    out = []
    for _ in range(N_STATES):
        q = rng.uniform(lo, hi)
        v = rng.uniform(-3.0, 3.0, 6)
        vdot = rng.uniform(-10.0, 10.0, 6)
        out.append((q, v, vdot))
    return out


def paper_trajectory(n: int = 401):
    t = np.linspace(0.0, 2.0, n)
    ones = np.ones(6)
    q = 0.5 * (1 - np.cos(np.pi * t))[:, None] * ones
    v = 0.5 * np.pi * np.sin(np.pi * t)[:, None] * ones
    vdot = 0.5 * np.pi**2 * np.cos(np.pi * t)[:, None] * ones
    return list(zip(q, v, vdot, strict=True))


def rel(x, ref) -> float:
    return float(np.linalg.norm(np.asarray(x) - ref) / np.linalg.norm(ref))


# --- bare arm against the toolbox -------------------------------------------


def test_bare_arm_matches_toolbox_with_same_fixes(bare, states):
    plant, context = bare
    ref = toolbox()
    worst = {"M": 0.0, "Cv": 0.0, "g": 0.0, "tau": 0.0}
    for q, v, vdot in states:
        M, Cv, g = robots.bare_arm_dynamics(plant, context, q, v)
        tau = robots.bare_arm_inverse_dynamics(plant, context, q, v, vdot)
        worst["M"] = max(worst["M"], rel(M, ref.inertia(q)))
        worst["Cv"] = max(worst["Cv"], rel(Cv, ref.coriolis(q, v) @ v))
        worst["g"] = max(worst["g"], rel(g, ref.gravload(q)))
        worst["tau"] = max(worst["tau"], rel(tau, ref.rne(q, v, vdot)))
    for name, err in worst.items():
        assert err < 1e-9, f"{name}: worst relative error {err:.3e} >= 1e-9"


def test_drake_inverse_dynamics_with_gravity_matches(bare, states):
    # Drake's own CalcInverseDynamics needs the force elements (gravity) passed.
    plant, context = bare
    ref = toolbox()
    for q, v, vdot in states[:20]:
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        forces = MultibodyForces(plant)
        plant.CalcForceElementsContribution(context, forces)
        tau = plant.CalcInverseDynamics(context, vdot, forces)
        err = rel(tau, ref.rne(q, v, vdot))
        assert err < 1e-9, f"CalcInverseDynamics + gravity: rel. error {err:.3e}"


def test_link1_fix_changes_no_torque(states):
    fixed, orig = toolbox(True, False), toolbox(False, False)
    for q, v, vdot in states:
        d = np.abs(fixed.rne(q, v, vdot) - orig.rne(q, v, vdot))
        scale = np.abs(orig.rne(q, v, vdot)).max()
        assert d.max() <= 1e-12 * scale, f"link-1 fix changed torques by {d}"


def test_link3_fix_effect_against_unmodified_toolbox(bare, states):
    plant, context = bare
    orig = toolbox(False, False)
    for label, samples, bound in (
        ("random states", states, LINK3_BOUND_RANDOM),
        ("paper trajectory", paper_trajectory(), LINK3_BOUND_TRAJECTORY),
    ):
        worst = np.zeros(6)
        for q, v, vdot in samples:
            tau = robots.bare_arm_inverse_dynamics(plant, context, q, v, vdot)
            worst = np.maximum(worst, np.abs(tau - orig.rne(q, v, vdot)))
        assert np.all(worst <= bound), (
            f"{label}: link-3 fix changed torques by {worst} N m, stated bound {bound}"
        )
        assert worst[0] > 0.01, f"{label}: expected a visible joint-1 change {worst}"


def test_link3_fix_changes_only_m00(bare, states):
    plant, context = bare
    orig = toolbox(False, False)
    for q, v, _ in states[:50]:
        M, _, _ = robots.bare_arm_dynamics(plant, context, q, v)
        d = np.abs(M - orig.inertia(q))
        d[0, 0] = 0.0
        assert d.max() < 1e-12, f"M differs outside [0, 0] by {d.max():.3e}"


def test_paper_trajectory_peak_torques(bare):
    plant, context = bare
    peak = np.zeros(6)
    for q, v, vdot in paper_trajectory():
        tau = robots.bare_arm_inverse_dynamics(plant, context, q, v, vdot)
        peak = np.maximum(peak, np.abs(tau))
    expected = np.array([14.2, 49.1, 10.3, 0.018, 0.020, 0.0006])
    assert np.allclose(peak, expected, rtol=0.05, atol=0.0005), (
        f"peak torques {peak}, expected about {expected}"
    )


# --- actuated and rotors-only plants ----------------------------------------


def test_actuated_adds_reflected_inertia_and_damping(bare, states):
    motors = load_motors()
    plant_b, ctx_b = bare
    plant_a = PUMA.make_plant(motors, kind="actuated")
    ctx_a = plant_a.CreateDefaultContext()
    reflected = np.array([m.gear_ratio**2 * m.rotor_inertia for m in motors])
    for q, v, _ in states[:50]:
        plant_a.SetPositions(ctx_a, q)
        plant_b.SetPositions(ctx_b, q)
        Ma = plant_a.CalcMassMatrix(ctx_a)
        Mb = plant_b.CalcMassMatrix(ctx_b)
        diag = np.diag(Ma) - np.diag(Mb)
        assert np.allclose(diag, reflected, rtol=1e-12, atol=0), (
            f"diag(M_act - M_bare) = {diag}, expected G^2 Jm = {reflected}"
        )
        off = Ma - Mb - np.diag(diag)
        assert np.abs(off).max() < 1e-14, f"off-diagonals differ by {off}"
        # bare_arm_dynamics takes the rotor inertia out again.
        M, _, _ = robots.bare_arm_dynamics(plant_a, ctx_a, q, v)
        assert np.allclose(M, Mb, rtol=0, atol=1e-12), "bare_arm_dynamics(actuated)"
    for m in motors:
        joint = plant_a.GetJointByName(m.name)
        damping = joint.default_damping()
        expected = m.gear_ratio**2 * m.viscous_friction
        assert damping == pytest.approx(expected, rel=1e-12), (
            f"{m.name}: damping {damping}, expected Bm G^2 = {expected}"
        )
        actuator = plant_a.GetJointActuatorByName(m.name)
        assert actuator.default_gear_ratio() == m.gear_ratio, f"{m.name}: |G|"
        assert actuator.default_rotor_inertia() == m.rotor_inertia, f"{m.name}: Jm"
        assert actuator.effort_limit() == np.inf, f"{m.name}: effort limit"
    g = plant_a.gravity_field().gravity_vector()
    assert np.allclose(g, [0, 0, -9.81]), f"gravity {g}"


def test_actuated_damping_in_dynamics():
    # The damping is a real force in the continuous dynamics: with zero input
    # and gravity compensated by the bare terms, qdd = -M^-1 (D v + Cv + tau_g..)
    motors = load_motors()
    plant = PUMA.make_plant(motors, kind="actuated")
    ctx = plant.CreateDefaultContext()
    q = np.array([0.1, 0.2, -0.3, 0.4, 0.5, 0.6])
    v = np.array([0.5, -0.4, 0.3, -0.2, 0.1, 0.7])
    M, Cv, g = robots.bare_arm_dynamics(plant, ctx, q, v)
    M_act = plant.CalcMassMatrix(ctx)
    damping = np.array([m.joint_damping for m in motors])
    u = np.zeros(6)
    plant.get_actuation_input_port().FixValue(ctx, u)
    vdot = plant.EvalTimeDerivatives(ctx).CopyToVector()[6:]
    expected = np.linalg.solve(M_act, u - Cv - g - damping * v)
    assert np.allclose(vdot, expected, rtol=1e-10, atol=1e-10), (
        f"actuated vdot {vdot}, expected {expected}"
    )


def test_rotors_only_plant():
    motors = load_motors()
    plant = PUMA.make_plant(motors, kind="rotors_only")
    ctx = plant.CreateDefaultContext()
    reflected = np.array([m.reflected_inertia for m in motors])
    rng = np.random.default_rng(SEED)
    for _ in range(10):
        plant.SetPositions(ctx, rng.uniform(-3, 3, 6))
        plant.SetVelocities(ctx, rng.uniform(-3, 3, 6))
        M = plant.CalcMassMatrix(ctx)
        assert np.array_equal(M, np.diag(reflected)), f"M = {M}"
        tg = plant.CalcGravityGeneralizedForces(ctx)
        assert np.all(tg == 0), f"gravity forces {tg}"
        cv = plant.CalcBiasTerm(ctx)
        assert np.all(cv == 0), f"bias term {cv}"
    names = [
        plant.get_joint_actuator(i).name() for i in plant.GetJointActuatorIndices()
    ]
    assert names == list(PUMA560_JOINTS), f"actuator names {names}"
    for m in motors:
        d = plant.GetJointByName(m.name).default_damping()
        assert d == pytest.approx(m.joint_damping, rel=1e-12), f"{m.name} damping"


def test_add_puma560_with_scene_graph():
    builder = DiagramBuilder()
    plant, scene_graph = PUMA.add_plant(builder, kind="actuated")
    assert plant.is_finalized(), "plant not finalized"
    assert plant.num_positions() == 6, f"nq = {plant.num_positions()}"
    assert plant.num_actuators() == 6, f"actuators = {plant.num_actuators()}"
    inspector = scene_graph.model_inspector()
    assert inspector.num_geometries() >= 7, "expected visual geometry per link"
    builder.Build()
    for kind in robots.KINDS:
        p, _ = PUMA.add_plant(DiagramBuilder(), kind=kind, time_step=1e-3)
        assert p.time_step() == 1e-3, f"{kind}: time step {p.time_step()}"


def test_end_effector_frame_is_dh_frame_6(bare):
    plant, context = bare
    ref = toolbox()
    frame = PUMA.end_effector_frame(plant)
    for q, _, _ in paper_trajectory(5):
        plant.SetPositions(context, q)
        X = frame.CalcPoseInWorld(context).GetAsMatrix4()
        T = ref.fkine(q).A
        assert np.allclose(X, T, atol=1e-12), f"ee pose {X} vs toolbox {T}"
    with pytest.raises(ConfigError, match="ee"):
        PUMA.end_effector_frame(PUMA.make_plant(kind="rotors_only"))


def test_joint_limits_match_toolbox(bare):
    plant, _ = bare
    lo, hi = robots.joint_positions_limits(plant)
    qlim = toolbox().qlim
    assert np.allclose(lo, qlim[0], atol=1e-12), f"lower {lo} vs {qlim[0]}"
    assert np.allclose(hi, qlim[1], atol=1e-12), f"upper {hi} vs {qlim[1]}"


# --- loading cleanly ----------------------------------------------------------


class _Records(logging.Handler):
    def __init__(self):
        super().__init__(logging.DEBUG)
        self.records = []

    def emit(self, record):
        self.records.append(record)


def test_urdf_loads_without_any_warning():
    handler = _Records()
    drake_logger = logging.getLogger("drake")
    drake_logger.addHandler(handler)
    saved = os.dup(2)
    with tempfile.TemporaryFile() as err, warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        os.dup2(err.fileno(), 2)
        try:
            builder = DiagramBuilder()
            plant, _ = AddMultibodyPlantSceneGraph(builder, 0.0)
            Parser(plant).AddModels(str(model_file(PUMA560_URDF)))
            plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link"))
            plant.Finalize()
            for kind in robots.KINDS:
                PUMA.add_plant(DiagramBuilder(), kind=kind)
            PUMA.make_plant(kind="actuated", payload_mass=1.0, mass_scale=1.2)
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            drake_logger.removeHandler(handler)
        err.seek(0)
        stderr = err.read().decode(errors="replace")
    assert not [r for r in handler.records if r.levelno >= logging.WARNING], (
        f"Drake logged: {[r.getMessage() for r in handler.records]}"
    )
    assert "warning" not in stderr.lower(), f"stderr had: {stderr}"
    assert not w, f"Python warnings: {[str(x.message) for x in w]}"


def test_model_file_is_found():
    path = model_file(PUMA560_URDF)
    assert path.exists(), f"{path} does not exist"
    assert model_file("make_puma560_urdf.py").exists(), "generator script missing"


def test_generator_reproduces_shipped_urdf():
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "make_puma560_urdf", model_file("make_puma560_urdf.py")
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    shipped = model_file(PUMA560_URDF).read_text()
    assert module.make_urdf() == shipped, "puma560.urdf is not the generator's output"


# --- robustness options and errors -------------------------------------------


def test_payload_and_mass_scale_increase_mass_matrix():
    q = np.array([0.3, 0.5, -0.4, 0.2, 0.6, -0.1])
    v = np.zeros(6)

    def mass(**kw):
        plant = PUMA.make_plant(kind="bare", **kw)
        ctx = plant.CreateDefaultContext()
        return robots.bare_arm_dynamics(plant, ctx, q, v)

    M0, _, g0 = mass()
    M1, _, g1 = mass(payload_mass=2.0)
    M2, _, _ = mass(mass_scale=1.5)
    M3, _, _ = mass(mass_scale=[1, 1, 1, 1, 1, 2.0])
    for label, M in (("payload", M1), ("mass_scale", M2), ("link-6 scale", M3)):
        eig = np.linalg.eigvalsh(M - M0)
        assert eig.min() > -1e-12 and eig.max() > 1e-6, (
            f"{label}: M - M0 not positive semidefinite & nonzero, eig {eig}"
        )
    assert abs(g1[1]) > abs(g0[1]), f"payload should load joint 2: {g1} vs {g0}"
    assert np.allclose(M2, 1.5 * M0, rtol=1e-12), "uniform mass_scale scales M"
    plant = PUMA.make_plant(kind="actuated", payload_mass=2.0)
    body = plant.GetBodyByName("payload")
    assert body.default_mass() == 2.0, "payload mass"


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"kind": "arm"}, ["kind", "'arm'", "actuated", "rotors_only", "bare"]),
        ({"payload_mass": -1.0}, ["payload_mass", "-1.0", ">= 0"]),
        ({"payload_mass": float("nan")}, ["payload_mass", "nan"]),
        ({"mass_scale": 0.0}, ["mass_scale", "0.0", "> 0"]),
        ({"mass_scale": -2}, ["mass_scale", "-2", "> 0"]),
        ({"mass_scale": [1, 1, 1]}, ["mass_scale", "3 entries", "6"]),
        ({"mass_scale": [1, 1, 0, 1, 1, 1]}, ["mass_scale[2]", "0.0", "> 0"]),
        ({"mass_scale": "big"}, ["mass_scale", "'big'"]),
        ({"time_step": -0.1}, ["time_step", "-0.1", ">= 0"]),
        ({"kind": "rotors_only", "payload_mass": 1.0}, ["rotors_only", "payload"]),
        ({"speed": 1}, ["speed", "allowed"]),
    ],
)
def test_bad_arguments_raise_config_error(kwargs, words):
    with pytest.raises(ConfigError) as info:
        PUMA.make_plant(**kwargs)
    for word in words:
        assert word in str(info.value), f"'{word}' not in message: {info.value}"
    if "kind" in kwargs and len(kwargs) == 1:
        with pytest.raises(ConfigError, match="allowed"):
            PUMA.add_plant(DiagramBuilder(), **kwargs)


def test_summary_text():
    text = PUMA.summary_text()
    for word in ("link3", "0.020", "joint6", "assumed", "G^2 Jm", "76.686"):
        assert word in text, f"'{word}' missing from summary:\n{text}"
    assert len(text.splitlines()) < 40, "summary should be short"
