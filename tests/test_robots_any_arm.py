"""Any arm, not only the default one: a user's own 3-joint arm in a temporary
folder (a model file and a motor file, nothing else) runs design, simulate,
the sampled servo and export with no edit of the package; the shipped iiwa 14
and planar arm load from their folders; Drake's actuator tags are compared
with the motor file; bad models and motor files are refused naming the file,
the joint, the value and what is allowed."""

from __future__ import annotations

import json
import logging
import shutil

import numpy as np
import pytest
import yaml

from drake_ff.cli import main
from drake_ff.config import load_config
from drake_ff.errors import ConfigError
from drake_ff.robots import get_robot, robot_from_files, shipped_robots

#: The paper's tracking bound [rad].
BOUND = 0.0014

#: A 3-joint arm: a vertical shoulder, a horizontal shoulder and an elbow
#: (z up), links of 0.4 m and 0.3 m; masses and inertias chosen for the test.
ARM3_URDF = """<?xml version="1.0"?>
<robot name="arm3">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0 0 0.1"/><mass value="2.0"/>
      <inertia ixx="0.02" iyy="0.02" izz="0.01" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.2 0 0"/><mass value="1.5"/>
      <inertia ixx="0.002" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="l3">
    <inertial><origin xyz="0.15 0 0"/><mass value="1.0"/>
      <inertia ixx="0.001" iyy="0.008" izz="0.008" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="shoulder_yaw" type="revolute">
    <parent link="base"/><child link="l1"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="100" velocity="2"/>
  </joint>
  <joint name="shoulder_pitch" type="revolute">
    <parent link="l1"/><child link="l2"/><origin xyz="0 0 0.2" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="100" velocity="2"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="l2"/><child link="l3"/><origin xyz="0.4 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="60" velocity="2"/>
  </joint>
</robot>
"""


def _motor(name: str, **changes) -> dict:
    motor = {
        "name": name,
        "rotor_inertia": {"value": 5.0e-5, "uncertainty": 0.2, "source": "assumed"},
        "viscous_friction": 1.0e-5,
        "coulomb_friction_positive": 0.01,
        "coulomb_friction_negative": -0.01,
        "gear_ratio": 100.0,
        "motor_direction": 1,
        "torque_constant": 0.1,
        "back_emf_constant": 0.1,
        "resistance": {"value": 1.0, "uncertainty": 0.3, "source": "assumed"},
        "inductance": 1.0e-3,
        "voltage_limit": 48.0,
        "current_limit": 10.0,
        "speed_limit": 500.0,
        "encoder_counts": 4000,
    }
    motor.update(changes)
    return motor


def _arm3(tmp_path, motors=None, *, order=None) -> dict:
    """Writes the 3-joint arm's files; returns the configuration's robot part."""
    (tmp_path / "arm3.urdf").write_text(ARM3_URDF)
    names = ["shoulder_yaw", "shoulder_pitch", "elbow"]
    motors = motors or [_motor(n) for n in (order or names)]
    (tmp_path / "motors.yaml").write_text(yaml.safe_dump({"joints": motors}))
    return {"model_file": "arm3.urdf", "motor_file": "motors.yaml"}


MOVE = {"start": [0.0, 0.2, 0.3], "goal": [0.5, 0.6, 0.9], "move_time": 1.0}


def _config(tmp_path, **sections) -> str:
    data = {
        "robot": _arm3(tmp_path),
        "simulation": {"duration": 1.2},
        **sections,
    }
    text = yaml.safe_dump(data).replace("trajectory:\n", "trajectory: !MinimumJerk\n")
    path = tmp_path / "arm3.yaml"
    path.write_text(text)
    return str(path)


SERVO = {
    "sampling": {"rate": 1000.0, "delay": 1, "method": "discrete"},
    "sensing": {"encoder": True, "estimator": "model", "observer_bandwidth": 600.0},
    "saturation": {"enabled": True},
}
FIXED_STEPS = {
    "duration": 1.2,
    "integrator": "runge_kutta3",
    "error_control": False,
    "max_step": 0.0005,
    "log_period": 0.001,
}


def test_the_model_gives_the_joints_and_the_motors_follow_it(tmp_path):
    _arm3(tmp_path, order=["elbow", "shoulder_yaw", "shoulder_pitch"])
    robot = robot_from_files(tmp_path / "arm3.urdf", tmp_path / "motors.yaml")
    assert robot.joint_names == ("shoulder_yaw", "shoulder_pitch", "elbow")
    lower, upper = robot.position_limits()
    np.testing.assert_array_equal(lower, [-2.5, -2.0, -2.5], "limits from the model")
    assert robot.end_effector_name() == "l3", "default: the last link"
    motors = robot.load_motors()
    assert motors.names == list(robot.joint_names), "model order, matched by name"
    assert motors[0].uncertainty == {"rotor_inertia": 0.2, "resistance": 0.3}
    plant = robot.make_plant(motors)
    assert plant.num_actuators() == 3 and plant.num_velocities() == 3
    M = plant.CalcMassMatrix(plant.CreateDefaultContext())
    bare = robot.make_plant(kind="bare")
    Mb = bare.CalcMassMatrix(bare.CreateDefaultContext())
    np.testing.assert_allclose(
        np.diag(M - Mb), [100.0**2 * 5e-5] * 3, rtol=1e-12, err_msg="G^2 Jm once"
    )


def test_design_simulate_servo_and_export_of_a_users_3_joint_arm(tmp_path, capsys):
    path = _config(tmp_path, trajectory=MOVE)
    assert main(["design", "--config", path]) == 0
    text = capsys.readouterr().out
    assert "motor-rule" in text and text.count("outer poles") == 3, text

    from drake_ff.sim.closed_loop import simulate

    cfg = load_config(path)
    res = simulate(cfg)
    err = np.abs(res.q - res.q_desired)
    assert res.q.shape[1] == 3
    assert err.max() < BOUND, f"continuous run max error {err.max():.3g} rad"

    servo = _config(tmp_path, trajectory=MOVE, deviations=SERVO, simulation=FIXED_STEPS)
    res = simulate(load_config(servo))
    err = np.abs(res.q - res.q_desired)
    assert err.max() < BOUND, f"1 kHz servo max error {err.max():.3g} rad"

    # The motor rule (a robot without a design file) is not certified on
    # every arm: this one misses PM >= 45 deg by 2.5 deg on a box corner, so
    # the export needs the override (the tuner is the way to a certified one).
    out = tmp_path / "c"
    code = main(
        ["export", "--config", servo, "--out", str(out), "--json"]
        + ["--allow-uncertified"]
    )
    report = capsys.readouterr().out
    assert code == 0, report
    header = (out / "drake_ff_controller.h").read_text()
    assert "const long counts[3]" in header, "the C law sized for 3 joints"
    law = json.loads((out / "controller.json").read_text())
    assert law["joints"] == 3, law["joints"]
    if shutil.which("cc") or shutil.which("gcc"):
        check = json.loads(report)["open_loop_check"]
        assert check["differing"] == 0 and check["max_abs_diff"] == 0.0, check
        # The move starts away from 0: the held start is measured from
        # theta_d(0) in C as in Drake.
        assert check["init_differing"] == 0 and check["driver_status"] == 0, check


def test_shipped_robots_load_from_their_folders():
    assert {"puma560", "iiwa14", "planar2"} <= set(shipped_robots())
    iiwa = get_robot("iiwa14")
    assert iiwa.joint_count == 7 and iiwa.joint_names[0] == "iiwa_joint_1"
    motors = iiwa.load_motors()
    assert [m.gear_ratio for m in motors] == [160, 160, 160, 160, 100, 160, 160]
    plant = iiwa.make_plant(motors)
    assert plant.num_actuators() == 7, "the model's tagged actuators replaced"
    planar = get_robot("planar2")
    assert planar.joint_count == 2
    cfg = load_config(None)
    assert cfg.robot.resolve().name == "puma560", "the default robot"


def test_each_shipped_default_move_stays_inside_the_limits():
    from drake_ff.config import defaults_for

    for name in shipped_robots():
        spec = defaults_for({"name": name})
        robot = spec.robot.resolve()
        if name == "puma560":
            continue  # the paper's eq. (32) takes joint 3 beyond +45 deg
        lower, upper = robot.position_limits()
        for q in (spec.trajectory.start, spec.trajectory.goal):
            assert np.all(np.asarray(q) > lower) and np.all(np.asarray(q) < upper), (
                f"{name}: {q} outside {lower}..{upper}"
            )


def test_a_tag_that_disagrees_with_the_motor_file_is_a_warning(tmp_path, caplog):
    tagged = ARM3_URDF.replace(
        "</robot>",
        """  <transmission name="t1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="elbow"/>
    <actuator name="m1"><drake:gear_ratio value="90.0"/>
      <drake:rotor_inertia value="5.0e-5"/></actuator>
  </transmission>
</robot>""",
    ).replace(
        '<robot name="arm3">', '<robot name="arm3" xmlns:drake="http://drake.mit.edu">'
    )
    _arm3(tmp_path)
    (tmp_path / "arm3.urdf").write_text(tagged)
    robot = robot_from_files(tmp_path / "arm3.urdf", tmp_path / "motors.yaml")
    assert robot.joints[2].gear_ratio_tag == 90.0
    with caplog.at_level(logging.WARNING, logger="drake_ff"):
        motors = robot.load_motors()
    text = caplog.text
    assert "elbow" in text and "drake:gear_ratio = 90.0" in text and "100.0" in text
    assert "rotor_inertia" not in text, "an agreeing tag is no warning"
    plant = robot.make_plant(motors)
    M = plant.CalcMassMatrix(plant.CreateDefaultContext())
    bare = robot.make_plant(kind="bare")
    Mb = bare.CalcMassMatrix(bare.CreateDefaultContext())
    assert M[2, 2] - Mb[2, 2] == pytest.approx(100.0**2 * 5e-5, rel=1e-12), (
        "the motor file's G, the reflected inertia counted once"
    )


BAD = [
    (
        "prismatic joint",
        lambda t: t.replace(
            'name="elbow" type="revolute"', 'name="elbow" type="prismatic"'
        ),
        None,
        ["arm3.urdf", "elbow", "prismatic", "allowed: revolute joints"],
    ),
    (
        "continuous joint",
        lambda t: t.replace(
            'name="elbow" type="revolute"', 'name="elbow" type="continuous"'
        ).replace('lower="-2.5" upper="2.5" effort="60"', 'effort="60"'),
        None,
        ["elbow", "continuous", "allowed: revolute joints with finite"],
    ),
    (
        "unparsable model",
        lambda t: "<robot name='x'><link></robot>",
        None,
        ["cannot be parsed", "allowed"],
    ),
    (
        "misnamed motor",
        None,
        [_motor("shoulder_yaw"), _motor("shoulder_pitch"), _motor("knee")],
        ["motors.yaml", "knee", "missing elbow", "shoulder_yaw, shoulder_pitch, elbow"],
    ),
    (
        "zero rotor inertia without a tag",
        None,
        [
            _motor("shoulder_yaw"),
            _motor("shoulder_pitch"),
            _motor("elbow", rotor_inertia=0.0),
        ],
        ["motors.yaml", "elbow", "rotor_inertia = 0.0", "no drake:rotor_inertia tag"],
    ),
    (
        "uncertainty outside [0, 1)",
        None,
        [
            _motor("shoulder_yaw"),
            _motor("shoulder_pitch", resistance={"value": 1.0, "uncertainty": 1.5}),
            _motor("elbow"),
        ],
        ["motors.yaml", "shoulder_pitch", "resistance.uncertainty = 1.5", "[0, 1)"],
    ),
]


@pytest.mark.parametrize("case", BAD, ids=[c[0] for c in BAD])
def test_bad_arms_are_refused_in_one_line(case, tmp_path, capsys):
    _, edit, motors, words = case
    robot = _arm3(tmp_path, motors)
    if edit:
        (tmp_path / "arm3.urdf").write_text(edit(ARM3_URDF))
    (tmp_path / "c.yaml").write_text(yaml.safe_dump({"robot": robot}))
    out = tmp_path / "out"
    code = main(["simulate", "--config", str(tmp_path / "c.yaml"), "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    for w in words:
        assert w in err[0], f"{w!r} not in {err[0]!r}"
    assert not out.exists(), "nothing written"
    with pytest.raises(ConfigError):
        load_config(tmp_path / "c.yaml")


def test_a_model_without_visuals_gets_simple_shapes(tmp_path):
    from pydrake.systems.framework import DiagramBuilder

    _arm3(tmp_path)
    robot = robot_from_files(tmp_path / "arm3.urdf", tmp_path / "motors.yaml")
    plant, scene_graph = robot.add_plant(DiagramBuilder())
    inspector = scene_graph.model_inspector()
    # A sphere per moving link and a cylinder to each joint a link (the base
    # included) carries.
    assert inspector.num_geometries() == 3 + 3, inspector.num_geometries()
    puma = get_robot("puma560")
    plant, scene_graph = puma.add_plant(DiagramBuilder())
    text = puma.model_path.read_text()
    assert scene_graph.model_inspector().num_geometries() == text.count("<visual"), (
        "a model with visuals keeps its own, nothing added"
    )


OBJ = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n"


def test_package_uris_resolve_through_a_package_xml_beside_the_model(tmp_path):
    text = ARM3_URDF.replace(
        '<link name="l3">',
        '<link name="l3"><visual><geometry>'
        '<mesh filename="package://arm3_description/meshes/l3.obj"/>'
        "</geometry></visual>",
    )
    _arm3(tmp_path)
    (tmp_path / "arm3.urdf").write_text(text)
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "l3.obj").write_text(OBJ)
    from pydrake.systems.framework import DiagramBuilder

    robot = robot_from_files(tmp_path / "arm3.urdf", tmp_path / "motors.yaml")
    with pytest.raises(ConfigError, match="cannot be parsed"):
        robot.add_plant(DiagramBuilder())
    (tmp_path / "package.xml").write_text(
        '<?xml version="1.0"?><package format="2"><name>arm3_description</name>'
        "<version>0.0.0</version><description>test</description>"
        '<maintainer email="a@b.c">x</maintainer><license>BSD</license></package>'
    )
    plant, scene_graph = robot.add_plant(DiagramBuilder())
    assert plant.num_actuators() == 3
    assert scene_graph.model_inspector().num_geometries() == 1, "the mesh, only"


ARM2_SDF = """<?xml version="1.0"?>
<sdf version="1.9">
  <model name="arm2">
    <link name="base"/>
    <link name="a">
      <pose>0 0 0.1 0 0 0</pose>
      <inertial><mass>2.0</mass><pose>0.2 0 0 0 0 0</pose>
        <inertia><ixx>0.002</ixx><iyy>0.03</iyy><izz>0.03</izz>
          <ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>
    </link>
    <link name="b">
      <pose>0.4 0 0.1 0 0 0</pose>
      <inertial><mass>1.0</mass><pose>0.15 0 0 0 0 0</pose>
        <inertia><ixx>0.001</ixx><iyy>0.01</iyy><izz>0.01</izz>
          <ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>
    </link>
    <joint name="j_a" type="revolute">
      <parent>base</parent><child>a</child>
      <axis><xyz>0 1 0</xyz><limit><lower>-2</lower><upper>2</upper></limit></axis>
    </joint>
    <joint name="j_b" type="revolute">
      <parent>a</parent><child>b</child>
      <axis><xyz>0 1 0</xyz><limit><lower>-2</lower><upper>2</upper></limit></axis>
    </joint>
  </model>
</sdf>
"""


def test_an_sdformat_arm_and_its_link_scaling(tmp_path):
    (tmp_path / "arm2.sdf").write_text(ARM2_SDF)
    (tmp_path / "motors.yaml").write_text(
        yaml.safe_dump({"joints": [_motor("j_b"), _motor("j_a")]})
    )
    robot = robot_from_files(tmp_path / "arm2.sdf", tmp_path / "motors.yaml")
    assert robot.joint_names == ("j_a", "j_b") and robot.base_name() == "base"
    bare = robot.make_plant(kind="bare")
    heavy = robot.make_plant(kind="bare", mass_scale=[1.0, 2.0])
    assert heavy.GetBodyByName("b").default_mass() == 2.0, "link b scaled in SDF"
    assert heavy.GetBodyByName("a").default_mass() == 2.0, "link a not"
    # Joint a (axis +y), the arm horizontal along +x: gravity turns it about
    # +y with m g x_com of both links, so the holding torque is minus that.
    g = -bare.CalcGravityGeneralizedForces(bare.CreateDefaultContext())
    assert g[0] == pytest.approx(-9.81 * (2.0 * 0.2 + 1.0 * 0.55), rel=1e-12)


@pytest.mark.parametrize("name", ["planar2", "iiwa14"])
def test_shipped_arms_run_design_simulate_servo_and_export(name, tmp_path, capsys):
    from pathlib import Path

    examples = Path(__file__).resolve().parents[1] / "examples"
    cont, servo = examples / f"{name}.yaml", examples / f"{name}_servo.yaml"
    assert main(["design", "--config", str(cont)]) == 0
    capsys.readouterr()
    from drake_ff.sim.closed_loop import simulate

    n = get_robot(name).joint_count
    for path in (cont, servo):
        res = simulate(load_config(path))
        err = np.abs(res.q - res.q_desired).max()
        assert res.q.shape[1] == n and err < BOUND, f"{path.name}: {err:.3g} rad"
    # The motor rule certifies the planar arm, not the iiwa (the tuner's job).
    extra = [] if name == "planar2" else ["--allow-uncertified"]
    out = tmp_path / "c"
    code = main(["export", "--config", str(servo), "--out", str(out), "--json", *extra])
    report = json.loads(capsys.readouterr().out)
    assert code == 0 and report["certification"]["certified"] == (name == "planar2")
    if shutil.which("cc") or shutil.which("gcc"):
        check = report["open_loop_check"]
        assert check["differing"] == 0 and check["max_abs_diff"] == 0.0, check
    # drake_ff_init against the state the Drake servo started from: the same
    # bits on the planar arm; on the iiwa the Drake start reads the plant's
    # acceleration at the held start, which rounds to ~1e-19 rad/s^2 instead
    # of 0 (the C init assumes rest exactly).
    from drake_ff.export.runs import controller_and_law, record_run

    exported = controller_and_law(load_config(servo))
    run = record_run(exported)
    state = exported.law.initial_state(run.q0, run.v_hold)
    flat = np.concatenate([np.ravel(state[s.name]) for s in exported.law.states])
    gap = np.abs(flat - run.state0).max()
    assert gap == 0.0 if name == "planar2" else gap < 1e-15, gap


@pytest.mark.parametrize("name", ["iiwa14", "planar2"])
def test_every_shipped_motor_value_has_a_source_or_says_assumed(name):
    """Each value line of the motor file: a mapping's ``source`` (a key the
    header defines, or ``assumed``) or a trailing comment citing ``[KEY]`` or
    saying ``assumed`` (Kb may say ``= Km``)."""
    import re

    path = get_robot(name).motor_path
    text = path.read_text()
    header = "\n".join(line for line in text.splitlines() if line.startswith("#"))
    rows = re.findall(r"^    (\w+): (.*)$", text, re.M)
    assert len(rows) == 14 * get_robot(name).joint_count, len(rows)
    for field, rest in rows:
        m = re.search(r"source: ([\w-]+)", rest)
        comment = rest.split("#", 1)[1] if "#" in rest else ""
        if m:
            key = m.group(1)
            assert key == "assumed" or re.search(
                rf"^#\s+\[?{key}\]?\s", header, re.M
            ), (
                field,
                key,
            )
        else:
            assert (
                "assumed" in comment.lower()
                or re.search(r"\[\w+\]", comment)
                or "= Km" in comment
            ), (field, rest)
