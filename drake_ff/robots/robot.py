"""A robot as data: a folder with its model file, motor file and descriptor.

A robot folder holds

- the multibody model (URDF or SDFormat) of the arm: its revolute joints, in
  the model's velocity order, are the joints drake_ff drives, with their
  names, position limits and the base and end-effector frames;
- the motor file (:mod:`drake_ff.robots.motors`): one DC motor per joint,
  matched to the model's joints by name;
- ``robot.yaml``, the descriptor (:class:`RobotDescriptor`): the robot's name,
  the two files, the frames, a default move inside the joint limits, an
  optional design file of default poles (:mod:`drake_ff.robots.presets`) and
  the citations of its data.

No Python is needed for a new arm. :class:`Robot` builds its Drake plant in
three kinds, so that the plant together with the DC-motor electrical system
is exactly the paper's eq. (30):

- ``kind="actuated"``: the arm, gravity on, one JointActuator per joint
  (named like the joint) with rotor inertia ``Jm`` and gear ratio ``|G|`` of
  the motor file (Drake adds ``G^2 Jm`` to the mass-matrix diagonal) and joint
  viscous damping ``G^2 Bm``. Its input is the joint torque ``G Km i``.
- ``kind="rotors_only"``: no arm (the paper's no-disturbance scenario):
  massless bodies ``rotor1..n`` on revolute joints named as the arm's, the
  same actuators and damping, no gravity: ``M = diag(G^2 Jm)`` exactly.
- ``kind="bare"``: the arm alone: actuators with zero rotor inertia, no joint
  damping, gravity on. Its inverse dynamics are the load torques
  ``tau_l = M(q) qdd + C(q, qd) qd + g(q)``.

Drake's actuator tags (``drake:gear_ratio``, ``drake:rotor_inertia``) in the
model are read and compared with the motor file, which stays the one source
of the simulated values: a disagreement is a warning, the parsed actuators are
replaced by the motor file's (so the reflected inertia is counted once), and
Drake's gear ratio is never a torque multiplier (the actuation input is the
joint torque). A continuous-time plant does not enforce the model's joint
limits. Units are SI throughout (m, kg, s, rad, N m).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from drake_ff.errors import ConfigError
from drake_ff.loader import from_dict, read_yaml
from drake_ff.robots.motors import MotorSet, load_motor_data

_log = logging.getLogger("drake_ff")

#: The descriptor's file name inside a robot folder.
DESCRIPTOR_FILE = "robot.yaml"
#: The plant kinds :meth:`Robot.add_plant` builds.
KINDS = ("actuated", "rotors_only", "bare")
#: Joint counts drake_ff drives.
MAX_JOINTS = 12
#: Gravity [m/s^2] for the arm kinds (the model's world z points up).
GRAVITY = (0.0, 0.0, -9.81)
#: Radius [m] of the solid sphere that models a payload (nearly a point mass).
PAYLOAD_RADIUS = 0.01
#: Relative disagreement of a model tag with the motor file that is warned of.
TAG_TOLERANCE = 1e-9


@dataclass
class RobotDescriptor:
    """The descriptor ``robot.yaml`` of a robot folder."""

    # The robot's name (``robot.name`` selects a shipped robot by it).
    name: str
    # The model (URDF or SDFormat), relative to the folder.
    model_file: str = field(default="", metadata={"path": True})
    # The motor file, relative to the folder.
    motor_file: str = field(default="", metadata={"path": True})
    # A longer name for reports ("" = the name).
    title: str = ""
    # Design presets (drake_ff.robots.presets), relative to the folder; "" =
    # none: the gains then follow the rule relative to each motor's model.
    design_file: str = field(default="", metadata={"path": True})
    # The frame welded to the world; "" = the model's root link (a model
    # that already welds a link to ``world`` is left as it is).
    base_frame: str = ""
    # The frame a payload is welded to; "" = the last driven joint's child
    # link.
    end_effector_frame: str = ""
    # The folder of a ``package.xml`` for ``package://`` URIs of the model;
    # "" = a ``package.xml`` beside the model file, if there is one.
    package_path: str = field(default="", metadata={"path": True})
    # The default move (a trajectory of drake_ff.config, as YAML data: e.g.
    # ``!MinimumJerk {start: [...], goal: [...], move_time: 1}``) inside the
    # joint limits; null = none (then a configuration names its trajectory).
    default_move: Any = None
    # Where the data come from (one entry per source).
    citations: list[str] = field(default_factory=list)
    # Notes on the model for the summary (fixes of the sourced data, ...).
    notes: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class JointData:
    """A driven joint as the model gives it (SI units)."""

    name: str
    lower: float
    upper: float
    velocity_limit: float
    # The child link of the joint.
    child: str
    # Drake's actuator tags of the model for this joint, or None.
    gear_ratio_tag: float | None = None
    rotor_inertia_tag: float | None = None


def _check_number(name: str, value, *, positive: bool) -> float:
    rule = "a finite number > 0" if positive else "a finite number >= 0"
    if isinstance(value, bool) or not isinstance(value, int | float | np.number):
        raise ConfigError(f"{name} = {value!r}; allowed: {rule}")
    value = float(value)
    ok = math.isfinite(value) and (value > 0.0 if positive else value >= 0.0)
    if not ok:
        raise ConfigError(f"{name} = {value!r}; allowed: {rule}")
    return value


def _check_kind(kind) -> None:
    if kind not in KINDS:
        raise ConfigError(
            f"kind = {kind!r} is not a plant kind; allowed: {', '.join(KINDS)}"
        )


def _model_format(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in (".urdf", ".sdf", ".xml"):
        raise ConfigError(
            f"model file '{path}': the extension {suffix!r} is not a model "
            "format; allowed: a URDF (.urdf) or SDFormat (.sdf) file"
        )
    return "sdf" if suffix == ".sdf" else "urdf"


def scaled_model_text(path: Path, links: Sequence[str], scales) -> str:
    """The model's text with each named link's mass and inertia scaled.

    URDF ``<inertial><mass value=..>`` and ``<inertia ixx=.. />`` attributes
    and SDFormat ``<mass>`` / ``<inertia><ixx>..`` elements alike; the centre
    of mass stays where it is.
    """
    tree = ET.parse(path)
    for link in tree.getroot().iter("link"):
        name = link.get("name")
        if name not in links:
            continue
        s = scales[list(links).index(name)]
        inertial = link.find("inertial")
        if inertial is None:
            continue
        mass = inertial.find("mass")
        if mass is not None and mass.get("value") is not None:
            mass.set("value", repr(float(mass.get("value")) * s))
        elif mass is not None:
            mass.text = repr(float(mass.text) * s)
        inertia = inertial.find("inertia")
        if inertia is None:
            continue
        for key in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"):
            if inertia.get(key) is not None:
                inertia.set(key, repr(float(inertia.get(key)) * s))
            elif inertia.find(key) is not None:
                element = inertia.find(key)
                element.text = repr(float(element.text) * s)
    return ET.tostring(tree.getroot(), encoding="unicode")


#: Radius [m] of the simple shapes drawn for a model without visual geometry.
SHAPE_RADIUS = 0.03


def _add_simple_shapes(plant, instance, joints) -> None:
    """Visual shapes for a model that has none, so that it still animates.

    Only with a SceneGraph (``add_plant``) and only when no body of the model
    has visual geometry: a sphere at each moving link's frame and a cylinder
    from it to each joint it carries. Visual geometry plays no part in the
    dynamics.
    """
    from pydrake.geometry import Cylinder, Sphere
    from pydrake.math import RigidTransform, RotationMatrix

    if not plant.geometry_source_is_registered():
        return
    bodies = [plant.get_body(b) for b in plant.GetBodyIndices(instance)]
    if any(plant.GetVisualGeometriesForBody(b) for b in bodies):
        return
    color = np.array([0.55, 0.6, 0.7, 1.0])
    for joint in joints:
        body = joint.child_body()
        plant.RegisterVisualGeometry(
            body, RigidTransform(), Sphere(SHAPE_RADIUS), f"{body.name()}_sphere", color
        )
    for joint in joints:
        parent = joint.parent_body()
        if parent.index() == plant.world_body().index():
            continue
        p = joint.frame_on_parent().GetFixedPoseInBodyFrame().translation()
        length = float(np.linalg.norm(p))
        if length < 1e-9:
            continue
        pose = RigidTransform(RotationMatrix.MakeFromOneVector(p / length, 2), p / 2)
        plant.RegisterVisualGeometry(
            parent,
            pose,
            Cylinder(0.6 * SHAPE_RADIUS, length),
            f"{parent.name()}_to_{joint.name()}",
            color,
        )


def _actuators_of(plant, instance) -> list:
    """The joint actuators of a model instance (before Finalize, where
    ``GetJointActuatorIndices(instance)`` returns none)."""
    return [
        i
        for i in plant.GetJointActuatorIndices()
        if plant.get_joint_actuator(i).joint().model_instance() == instance
    ]


class Robot:
    """One robot: its descriptor, model, motors and plant builders.

    Args:
        descriptor: the descriptor, its paths absolute (or relative to the
            working folder).
        folder: the robot's folder (None for a robot made of a model and a
            motor file only).
    """

    def __init__(self, descriptor: RobotDescriptor, folder: Path | None = None):
        self.descriptor = descriptor
        self.folder = folder
        if not descriptor.model_file:
            raise ConfigError(
                f"robot '{descriptor.name}': model_file = ''; allowed: the path "
                "of a URDF or SDFormat file"
            )
        if not descriptor.motor_file:
            raise ConfigError(
                f"robot '{descriptor.name}': motor_file = ''; allowed: the path "
                "of a motor YAML file"
            )
        self.model_path = Path(descriptor.model_file)
        self.motor_path = Path(descriptor.motor_file)
        self._format = _model_format(self.model_path)
        if not self.model_path.is_file():
            raise ConfigError(
                f"model file '{self.model_path}' does not exist; allowed: the "
                "path of a URDF or SDFormat file"
            )

    # -- identity -----------------------------------------------------------

    @property
    def name(self) -> str:
        return self.descriptor.name

    @property
    def title(self) -> str:
        return self.descriptor.title or self.descriptor.name

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, model={str(self.model_path)!r})"

    # -- the model ------------------------------------------------------------

    def _package_xml(self) -> Path | None:
        if self.descriptor.package_path:
            folder = Path(self.descriptor.package_path)
            xml = folder / "package.xml" if folder.is_dir() else folder
            if not xml.is_file():
                raise ConfigError(
                    f"robot '{self.name}': package_path = "
                    f"'{self.descriptor.package_path}' has no package.xml; "
                    "allowed: the folder of a package.xml (for package:// URIs)"
                )
            return xml
        beside = self.model_path.parent / "package.xml"
        return beside if beside.is_file() else None

    def _parse(self, plant, scales=None):
        """Adds the model to ``plant`` (links scaled by ``scales``); its instance."""
        from pydrake.multibody.parsing import Parser

        parser = Parser(plant)
        parser.SetAutoRenaming(False)
        package = self._package_xml()
        if package is not None:
            parser.package_map().AddPackageXml(str(package))
        try:
            if scales is None or all(s == 1.0 for s in scales):
                instances = parser.AddModels(str(self.model_path))
            else:
                text = scaled_model_text(self.model_path, self.link_names, scales)
                instances = parser.AddModelsFromString(text, self._format)
        except (RuntimeError, ValueError) as e:
            raise ConfigError(
                f"model file '{self.model_path}' cannot be parsed: "
                f"{str(e).splitlines()[0]}; allowed: a URDF or SDFormat file "
                "with one model"
            ) from None
        if len(instances) != 1:
            raise ConfigError(
                f"model file '{self.model_path}' holds {len(instances)} models; "
                "allowed: exactly one"
            )
        return instances[0]

    def _weld_base(self, plant, instance) -> None:
        world = plant.world_body()
        for index in plant.GetJointIndices(instance):
            joint = plant.get_joint(index)
            if joint.parent_body().index() == world.index():
                if self.descriptor.base_frame:
                    raise ConfigError(
                        f"robot '{self.name}': base_frame = "
                        f"'{self.descriptor.base_frame}' but the model already "
                        f"joins '{joint.child_body().name()}' to the world; "
                        "allowed: base_frame '' for such a model"
                    )
                return
        name = self.descriptor.base_frame or self._root_link(plant, instance)
        if not plant.HasFrameNamed(name, instance):
            raise ConfigError(
                f"robot '{self.name}': base_frame = '{name}' is not a frame of "
                f"model file '{self.model_path}'; allowed: a link or frame name "
                "of the model"
            )
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(name, instance))

    @staticmethod
    def _root_link(plant, instance) -> str:
        children = {
            plant.get_joint(i).child_body().index()
            for i in plant.GetJointIndices(instance)
        }
        roots = [
            plant.get_body(b).name()
            for b in plant.GetBodyIndices(instance)
            if b not in children
        ]
        if len(roots) != 1:
            raise ConfigError(
                f"model file '{plant.GetModelInstanceName(instance)}' has "
                f"{len(roots)} root links ({', '.join(roots)}); allowed: one "
                "kinematic tree, or base_frame naming the link to weld"
            )
        return roots[0]

    @cached_property
    def joints(self) -> tuple[JointData, ...]:
        """The driven joints, in the model's velocity order.

        Raises:
            ConfigError: a joint the compensator cannot drive (prismatic,
                continuous or without finite limits, ...), a floating base,
                or a joint count outside 1..MAX_JOINTS.
        """
        from pydrake.multibody.plant import MultibodyPlant
        from pydrake.multibody.tree import RevoluteJoint

        plant = MultibodyPlant(0.0)
        instance = self._parse(plant)
        self._weld_base(plant, instance)
        tags = {}
        for index in _actuators_of(plant, instance):
            actuator = plant.get_joint_actuator(index)
            tags[actuator.joint().name()] = (
                float(actuator.default_gear_ratio()),
                float(actuator.default_rotor_inertia()),
            )
        plant.Finalize()
        found = []
        for index in plant.GetJointIndices(instance):
            joint = plant.get_joint(index)
            if joint.num_velocities() == 0:
                continue
            if joint.num_velocities() == 6 and joint.parent_body().index() == 0:
                raise ConfigError(
                    f"model file '{self.model_path}': '{joint.child_body().name()}'"
                    " floats (no joint or weld to the world); allowed: a "
                    "fixed-base arm, its base welded by base_frame"
                )
            where = f"model file '{self.model_path}': joint '{joint.name()}'"
            allowed = (
                "allowed: revolute joints with finite position limits (fixed "
                "joints are kept as welds)"
            )
            if not isinstance(joint, RevoluteJoint):
                raise ConfigError(f"{where} is a {joint.type_name()} joint; {allowed}")
            lo = float(joint.position_lower_limits()[0])
            hi = float(joint.position_upper_limits()[0])
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise ConfigError(
                    f"{where} has position limits [{lo}, {hi}] (a continuous "
                    f"joint); {allowed}"
                )
            vmax = float(joint.velocity_upper_limits()[0])
            g, jm = tags.get(joint.name(), (None, None))
            found.append(
                (
                    joint.velocity_start(),
                    JointData(
                        name=joint.name(),
                        lower=lo,
                        upper=hi,
                        velocity_limit=vmax,
                        child=joint.child_body().name(),
                        gear_ratio_tag=g,
                        rotor_inertia_tag=jm,
                    ),
                )
            )
        if plant.num_velocities() != len(found):
            raise ConfigError(
                f"model file '{self.model_path}' has {plant.num_velocities()} "
                f"velocities but {len(found)} revolute joints (a floating "
                "base?); allowed: a fixed-base arm, its base welded by "
                "base_frame"
            )
        if not 1 <= len(found) <= MAX_JOINTS:
            raise ConfigError(
                f"model file '{self.model_path}' has {len(found)} revolute "
                f"joints; allowed: 1 to {MAX_JOINTS}"
            )
        return tuple(j for _, j in sorted(found, key=lambda x: x[0]))

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def link_names(self) -> tuple[str, ...]:
        """The arm's moving links: the child link of each driven joint."""
        return tuple(j.child for j in self.joints)

    @property
    def joint_count(self) -> int:
        return len(self.joints)

    def position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """The joints' position limits ``(lower, upper)`` [rad], each (n,)."""
        return (
            np.array([j.lower for j in self.joints]),
            np.array([j.upper for j in self.joints]),
        )

    def default_move_data(self):
        """The default move as YAML data (a ``!Tag`` mapping of drake_ff.config).

        The descriptor's ``default_move``; for a robot without one, a
        minimum-jerk move of 1 s from ``q = 0`` (clipped into the limits) a
        fifth of the way to each joint's upper limit, at most 0.5 rad.
        """
        from drake_ff.loader import Tagged

        if self.descriptor.default_move is not None:
            return self.descriptor.default_move
        lower, upper = self.position_limits()
        start = np.clip(0.0, lower, upper)
        goal = start + np.minimum(0.2 * (upper - start), 0.5)
        return Tagged(
            "MinimumJerk",
            {
                "start": [float(x) for x in start],
                "goal": [float(x) for x in goal],
                "move_time": 1.0,
                "start_time": 0.0,
            },
        )

    def base_name(self) -> str:
        """The frame welded to the world (the descriptor's, or the root link)."""
        if self.descriptor.base_frame:
            return self.descriptor.base_frame
        from pydrake.multibody.plant import MultibodyPlant

        plant = MultibodyPlant(0.0)
        return self._root_link(plant, self._parse(plant))

    def end_effector_name(self) -> str:
        return self.descriptor.end_effector_frame or self.joints[-1].child

    # -- the motors ---------------------------------------------------------

    def load_motors(self, path=None) -> MotorSet:
        """The motor file (the robot's own by default), matched to the model.

        Motors are matched to the model's joints by name and returned in the
        model's joint order. A gear ratio or rotor inertia the motor file
        leaves out (or gives as 0) is taken from the model's Drake tag; the
        motor file's values otherwise, with a warning where a tag disagrees.

        Raises:
            ConfigError: a missing, extra or misnamed joint (naming both
                lists), or a motor value that is not allowed.
        """
        path = Path(path) if path else self.motor_path
        source = f"motor file '{path}'"
        names = self.joint_names
        entries = load_motor_data(path)
        given = [e.get("name") if isinstance(e, dict) else None for e in entries]
        for i, g in enumerate(given):
            if g in given[:i]:
                raise ConfigError(
                    f"{source}: joints[{i}].name = '{g}' appears twice; allowed: "
                    "each joint once"
                )
        missing = [n for n in names if n not in given]
        extra = [str(g) for g in given if g not in names]
        if missing or extra:
            raise ConfigError(
                f"{source}: its joints ({', '.join(map(str, given))}) do not "
                f"match model file '{self.model_path}' ({', '.join(names)})"
                + (f": missing {', '.join(missing)}" if missing else "")
                + (f"; not in the model: {', '.join(extra)}" if extra else "")
                + "; allowed: one motor per model joint, named as the joint"
            )
        by_name = {e["name"]: e for e in entries}
        ordered = []
        for joint in self.joints:
            entry = dict(by_name[joint.name])
            for key, tag in (
                ("gear_ratio", joint.gear_ratio_tag),
                ("rotor_inertia", joint.rotor_inertia_tag),
            ):
                value = entry.get(key)
                value = value.get("value") if isinstance(value, dict) else value
                if value in (None, 0, 0.0):
                    if tag is None or tag <= 0.0:
                        raise ConfigError(
                            f"{source}: joint '{joint.name}': {key} = {value!r} "
                            "and the model has no drake:"
                            f"{key} tag; allowed: a number > 0 in the motor "
                            "file (or a tag in the model)"
                        )
                    entry[key] = {"value": tag, "source": "model tag drake:" + key}
            ordered.append(entry)
        motors = MotorSet.from_entries(ordered, source=source, robot=self)
        self._compare_tags(motors, source)
        return motors

    def _compare_tags(self, motors: MotorSet, source: str) -> None:
        for joint, m in zip(self.joints, motors, strict=True):
            for key, tag, value in (
                ("gear_ratio", joint.gear_ratio_tag, m.gear_ratio),
                ("rotor_inertia", joint.rotor_inertia_tag, m.rotor_inertia),
            ):
                if tag is None:
                    continue
                if abs(tag - value) > TAG_TOLERANCE * max(abs(tag), abs(value)):
                    _log.warning(
                        "joint '%s': model file '%s' has drake:%s = %r, %s has "
                        "%s = %r; the motor file's value is simulated",
                        joint.name,
                        self.model_path,
                        key,
                        tag,
                        source,
                        key,
                        value,
                    )

    # -- design defaults ----------------------------------------------------

    @cached_property
    def presets(self):
        """The design presets of the robot's design file, or None."""
        from drake_ff.robots.presets import load_presets

        if not self.descriptor.design_file:
            return None
        return load_presets(self.descriptor.design_file)

    # -- plants ---------------------------------------------------------------

    def _mass_scales(self, mass_scale) -> tuple[float, ...]:
        n = self.joint_count
        rule = f"a finite number > 0, or a sequence of {n} such numbers (links 1..{n})"
        if isinstance(mass_scale, Sequence | np.ndarray) and not isinstance(
            mass_scale, str
        ):
            values = list(np.asarray(mass_scale, dtype=object).ravel())
            if len(values) != n:
                raise ConfigError(
                    f"mass_scale = {mass_scale!r} has {len(values)} entries; "
                    f"allowed: {rule}"
                )
            out = []
            for i, v in enumerate(values):
                try:
                    out.append(_check_number(f"mass_scale[{i}]", v, positive=True))
                except ConfigError as e:
                    raise ConfigError(f"{e}; mass_scale allowed: {rule}") from None
            return tuple(out)
        try:
            s = _check_number("mass_scale", mass_scale, positive=True)
        except ConfigError:
            raise ConfigError(f"mass_scale = {mass_scale!r}; allowed: {rule}") from None
        return (s,) * n

    def _populate(self, plant, motors, kind, payload_mass, mass_scale) -> None:
        """Adds the model of ``kind`` to an unfinalized plant and finalizes it."""
        from pydrake.math import RigidTransform
        from pydrake.multibody.tree import RevoluteJoint, SpatialInertia

        _check_kind(kind)
        payload_mass = _check_number("payload_mass", payload_mass, positive=False)
        scales = self._mass_scales(mass_scale)
        if kind == "rotors_only" and (
            payload_mass != 0.0 or any(s != 1 for s in scales)
        ):
            raise ConfigError(
                f"payload_mass = {payload_mass!r}, mass_scale = {mass_scale!r} "
                "with kind = 'rotors_only', which has no arm; allowed: "
                "payload_mass = 0 and mass_scale = 1 (or kind 'actuated' or 'bare')"
            )
        if kind != "bare" and motors is None:
            motors = self.load_motors()
        if motors is not None and list(motors.names) != list(self.joint_names):
            raise ConfigError(
                f"motor set ({', '.join(motors.names)}) does not match the "
                f"joints of model file '{self.model_path}' "
                f"({', '.join(self.joint_names)}); allowed: one motor per joint, "
                "in the model's order"
            )
        if kind == "rotors_only":
            instance = plant.AddModelInstance(self.name)
            joints = []
            for i, name in enumerate(self.joint_names):
                # Massless: the rotor's whole inertia is the actuator's reflected
                # inertia G^2 Jm, so M = diag(G^2 Jm) exactly.
                body = plant.AddRigidBody(
                    f"rotor{i + 1}", instance, SpatialInertia.Zero()
                )
                joints.append(
                    plant.AddJoint(
                        RevoluteJoint(
                            name,
                            plant.world_frame(),
                            body.body_frame(),
                            [0.0, 0.0, 1.0],
                        )
                    )
                )
            plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
        else:
            instance = self._parse(plant, scales)
            self._weld_base(plant, instance)
            # The model's own actuators (from drake:gear_ratio / rotor_inertia
            # tags) are replaced by the motor file's, in the joints' order.
            for index in _actuators_of(plant, instance):
                plant.RemoveJointActuator(plant.get_joint_actuator(index))
            joints = [plant.GetJointByName(n, instance) for n in self.joint_names]
            if payload_mass > 0.0:
                payload = plant.AddRigidBody(
                    "payload",
                    instance,
                    SpatialInertia.SolidSphereWithMass(payload_mass, PAYLOAD_RADIUS),
                )
                plant.WeldFrames(
                    self._frame(plant, self.end_effector_name(), instance),
                    payload.body_frame(),
                    RigidTransform(),
                )
            plant.mutable_gravity_field().set_gravity_vector(list(GRAVITY))
            _add_simple_shapes(plant, instance, joints)

        for j, joint in enumerate(joints):
            actuator = plant.AddJointActuator(joint.name(), joint, math.inf)
            if kind == "bare":
                actuator.set_default_rotor_inertia(0.0)
                actuator.set_default_gear_ratio(1.0)
                joint.set_default_damping(0.0)
            else:
                m = motors[j]
                actuator.set_default_rotor_inertia(m.rotor_inertia)
                actuator.set_default_gear_ratio(m.gear_ratio)
                joint.set_default_damping(m.joint_damping)
        plant.Finalize()

    def _frame(self, plant, name: str, instance=None):
        has = (
            plant.HasFrameNamed(name)
            if instance is None
            else plant.HasFrameNamed(name, instance)
        )
        if not has:
            raise ConfigError(
                f"robot '{self.name}': end_effector_frame = '{name}' is not a "
                f"frame of model file '{self.model_path}'; allowed: a link or "
                "frame name of the model"
            )
        return (
            plant.GetFrameByName(name)
            if instance is None
            else plant.GetFrameByName(name, instance)
        )

    def add_plant(
        self,
        builder,
        motors: MotorSet | None = None,
        *,
        kind: str = "actuated",
        time_step: float = 0.0,
        payload_mass: float = 0.0,
        mass_scale: float | Sequence[float] = 1.0,
    ):
        """Adds a finalized plant and a SceneGraph to a DiagramBuilder.

        Args:
            builder: a ``pydrake.systems.framework.DiagramBuilder``.
            motors: the motor set; defaults to :meth:`load_motors` (not used by
                ``kind="bare"``).
            kind: ``"actuated"``, ``"rotors_only"`` or ``"bare"`` (module
                docstring).
            time_step: the plant's discrete period [s]; 0 for a continuous plant.
            payload_mass: mass [kg] >= 0 of a small solid sphere (radius
                ``PAYLOAD_RADIUS``) welded at the end-effector frame.
            mass_scale: factor > 0, or one per moving link, multiplying each
                link's mass and rotational inertia (its COM stays).

        Returns:
            ``(plant, scene_graph)``. Actuators are named as the joints; the
            actuation input is the joint torque [N m], in the joints' order.
        """
        from pydrake.multibody.plant import AddMultibodyPlantSceneGraph

        _check_kind(kind)
        plant, scene_graph = AddMultibodyPlantSceneGraph(
            builder, _check_number("time_step", time_step, positive=False)
        )
        self._populate(plant, motors, kind, payload_mass, mass_scale)
        return plant, scene_graph

    def make_plant(self, motors: MotorSet | None = None, *, kind="actuated", **kwargs):
        """A standalone finalized plant (no SceneGraph) for computations.

        Args:
            motors, kind: as for :meth:`add_plant`.
            **kwargs: ``time_step``, ``payload_mass``, ``mass_scale`` as for
                :meth:`add_plant`.
        """
        from pydrake.multibody.plant import MultibodyPlant

        allowed = ("time_step", "payload_mass", "mass_scale")
        for key in kwargs:
            if key not in allowed:
                raise ConfigError(
                    f"make_plant got unknown argument '{key}'; allowed: "
                    f"motors, kind, {', '.join(allowed)}"
                )
        _check_kind(kind)
        plant = MultibodyPlant(
            _check_number("time_step", kwargs.get("time_step", 0.0), positive=False)
        )
        self._populate(
            plant,
            motors,
            kind,
            kwargs.get("payload_mass", 0.0),
            kwargs.get("mass_scale", 1.0),
        )
        return plant

    def end_effector_frame(self, plant):
        """The end-effector frame of an arm plant.

        Raises:
            ConfigError: the plant has no such frame (e.g. ``kind="rotors_only"``).
        """
        name = self.end_effector_name()
        if not plant.HasFrameNamed(name):
            raise ConfigError(
                f"plant has no frame '{name}'; allowed: a plant of kind "
                "'actuated' or 'bare'"
            )
        return plant.GetFrameByName(name)

    def summary_text(self, motors: MotorSet | None = None) -> str:
        """A short human-readable summary of the model and the motors."""
        motors = self.load_motors() if motors is None else motors
        plant = self.make_plant(kind="bare")
        lower, upper = self.position_limits()
        d = self.descriptor
        lines = [f"{self.title} (model file {self.model_path.name})"]
        lines += [f"  source: {c}" for c in d.citations]
        lines.append("  link         mass [kg]   joint           limits [deg]")
        for i, joint in enumerate(self.joints):
            body = plant.GetBodyByName(joint.child)
            lines.append(
                f"  {joint.child:<12} {body.default_mass():9.3f}   "
                f"{joint.name:<14} [{math.degrees(lower[i]):7.1f}, "
                f"{math.degrees(upper[i]):6.1f}]"
            )
        lines += [f"  {note}" for note in d.notes]
        lines += [
            f"  end effector: frame '{self.end_effector_name()}'. Gravity "
            f"{GRAVITY[2]:g} z.",
            "",
            "Motors (|G| convention; joint side: G^2 Jm, G^2 Bm)",
            "  joint          |G|    Jm[kg m2]  G2Jm[kg m2] G2Bm[Nms]  Km[Nm/A]  "
            "R[ohm]   L[H]     Vmax[V] Imax[A]",
        ]
        for m in motors:
            lines.append(
                f"  {m.name:<12} {m.gear_ratio:7.3f}  {m.rotor_inertia:9.3g}  "
                f"{m.reflected_inertia:9.4f}  {m.joint_damping:9.4f}  "
                f"{m.torque_constant:8.3f}  {m.resistance:6.2f}  "
                f"{m.inductance:8.2e}  {m.voltage_limit:6.1f}  "
                f"{m.current_limit:6.2f}"
            )
        assumed = {
            name: ", ".join(fields) if fields else "none"
            for name, fields in motors.assumed_fields().items()
        }
        lines.append("  assumed (not sourced) values, per the motor file:")
        lines += _grouped(assumed)
        uncertain = {
            m.name: ", ".join(f"{k} +-{100 * v:g} %" for k, v in m.uncertainty.items())
            for m in motors
            if m.uncertainty
        }
        if uncertain:
            lines.append("  relative uncertainties of the motor file:")
            lines += _grouped(uncertain)
        return "\n".join(lines)


def _grouped(by_joint: dict) -> list[str]:
    """Lines ``joints: text``, the joints with the same text on one line."""
    groups: dict = {}
    for name, text in by_joint.items():
        groups.setdefault(text, []).append(name)
    return [f"    {', '.join(names)}: {text}" for text, names in groups.items()]


# --------------------------------------------------------------------------
# Loading robots.


def models_dir() -> Path:
    """The folder of the shipped robot folders.

    A source tree's own ``models/`` wins (so a checkout on ``PYTHONPATH`` reads
    its data files, not those of another, editable install); an installed
    wheel's ``drake_ff.models`` otherwise.
    """
    from importlib import resources

    tree = Path(__file__).resolve().parents[2] / "models"
    if (tree / "__init__.py").exists():
        return tree
    try:
        return Path(str(resources.files("drake_ff.models")))
    except ModuleNotFoundError:
        return tree


def shipped_robots() -> list[str]:
    """The names of the shipped robots (folders of models/ with a descriptor)."""
    return sorted(p.parent.name for p in models_dir().glob(f"*/{DESCRIPTOR_FILE}"))


def read_descriptor(path: Path) -> RobotDescriptor:
    """The descriptor at ``path``, its paths resolved against its folder."""
    path = Path(path)
    data = read_yaml(path)
    return from_dict(
        RobotDescriptor,
        data,
        where=f"robot descriptor '{path}'",
        base_dir=path.resolve().parent,
    )


_CACHE: dict = {}


def robot_from_folder(folder) -> Robot:
    """The robot of a folder holding ``robot.yaml`` (cached per folder)."""
    folder = Path(folder).resolve()
    key = ("folder", str(folder))
    if key not in _CACHE:
        path = folder / DESCRIPTOR_FILE
        if not path.is_file():
            raise ConfigError(
                f"robot folder '{folder}' has no {DESCRIPTOR_FILE}; allowed: a "
                "folder with a descriptor (name, model_file, motor_file)"
            )
        _CACHE[key] = Robot(read_descriptor(path), folder)
    return _CACHE[key]


def get_robot(name: str | None = None) -> Robot:
    """The shipped robot ``name`` (None: the default robot).

    Raises:
        ConfigError: an unknown name, listing the shipped ones.
    """
    name = DEFAULT_ROBOT if name is None else name
    names = shipped_robots()
    if name not in names:
        raise ConfigError(
            f"robot.name = {name!r}; allowed: {', '.join(names)} (or "
            "robot.model_file and robot.motor_file of your own arm)"
        )
    return robot_from_folder(models_dir() / name)


def robot_from_files(model_file, motor_file, like: Robot | None = None) -> Robot:
    """A robot of a user's model file and motor file.

    Args:
        model_file: the URDF or SDFormat file.
        motor_file: the motor file.
        like: a robot whose descriptor (frames, default move, design file)
            applies when the model file is that robot's own; a different
            model gets a descriptor of its own (frames from the model, no
            default move, no design file) or the ``robot.yaml`` beside it.
    """
    model_file, motor_file = Path(model_file).resolve(), Path(motor_file).resolve()
    key = ("files", str(model_file), str(motor_file), like.name if like else "")
    if key in _CACHE:
        return _CACHE[key]
    if like is not None and Path(like.model_path).resolve() == model_file:
        descriptor = dataclasses.replace(like.descriptor, motor_file=str(motor_file))
        folder = like.folder
    elif (model_file.parent / DESCRIPTOR_FILE).is_file():
        beside = read_descriptor(model_file.parent / DESCRIPTOR_FILE)
        if Path(beside.model_file).resolve() == model_file:
            descriptor = dataclasses.replace(beside, motor_file=str(motor_file))
        else:
            descriptor = RobotDescriptor(
                name=model_file.stem,
                model_file=str(model_file),
                motor_file=str(motor_file),
            )
        folder = model_file.parent
    else:
        descriptor = RobotDescriptor(
            name=model_file.stem, model_file=str(model_file), motor_file=str(motor_file)
        )
        folder = None
    _CACHE[key] = Robot(descriptor, folder)
    return _CACHE[key]


#: The robot of a configuration that names none.
DEFAULT_ROBOT = "puma560"
