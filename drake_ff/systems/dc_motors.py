"""The six DC motors' electrical dynamics.

Per joint ``L di/dt = v - R i - Kb G qdot`` with joint torque ``G Km i``
(``G = |G|``, every signal in the joint's positive direction). The mechanical
side, ``G^2 Jm`` of rotor inertia and ``G^2 Bm`` of damping, lives in the
MultibodyPlant's actuators and joints (see the robot's plant, drake_ff.robots), so
that together
they are exactly the paper's eq. (30) with the arm's rigid-body torque as the
load ``tau_l``. The torque output depends on the current (the state) only,
never directly on the voltage, so the loop through the plant's acceleration
output is not algebraic.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import Demultiplexer, LinearSystem, Multiplexer
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_ff.robots.motors import MotorSet


def motor_arrays(motors: MotorSet):
    """Per-joint arrays (R, L, Kb, Km, |G|) of a motor set, SI units."""
    col = motors.column
    return (
        np.array(col("resistance")),
        np.array(col("inductance")),
        np.array(col("back_emf_constant")),
        np.array(col("torque_constant")),
        np.array(col("gear_ratio")),
    )


def motor_state_space(motors: MotorSet):
    """(A, B, C, D) of the motors: state i, input [v; qdot], output [tau; i]."""
    R, L, Kb, Km, G = motor_arrays(motors)
    n = len(motors)
    A = np.diag(-R / L)
    B = np.hstack([np.diag(1.0 / L), np.diag(-Kb * G / L)])
    C = np.vstack([np.diag(G * Km), np.eye(n)])
    D = np.zeros((2 * n, 2 * n))
    return A, B, C, D


class DCMotors(Diagram):
    """The motors' armature circuits, built from one C++ LinearSystem.

    .. pydrake_system::

        name: DCMotors
        input_ports:
        - voltage
        - joint_velocity
        output_ports:
        - joint_torque
        - current

    - ``voltage`` [V], one per joint: the armature voltages.
    - ``joint_velocity`` [rad/s]: the joints' speeds (for the back-emf).
    - ``joint_torque`` [N m]: ``G Km i``, what the plant's actuators take.
    - ``current`` [A]: the armature currents, the state.

    Args:
        motors: the motors actually simulated (they may differ from the ones
            a controller was designed for).
    """

    def __init__(self, motors: MotorSet):
        super().__init__()
        n = len(motors)
        b = DiagramBuilder()
        mux = b.AddNamedSystem("inputs", Multiplexer([n, n]))
        circuits = b.AddNamedSystem(
            "circuits", LinearSystem(*motor_state_space(motors))
        )
        demux = b.AddNamedSystem("outputs", Demultiplexer([n, n]))
        b.Connect(mux.get_output_port(), circuits.get_input_port())
        b.Connect(circuits.get_output_port(), demux.get_input_port())
        b.ExportInput(mux.get_input_port(0), "voltage")
        b.ExportInput(mux.get_input_port(1), "joint_velocity")
        b.ExportOutput(demux.get_output_port(0), "joint_torque")
        b.ExportOutput(demux.get_output_port(1), "current")
        b.BuildInto(self)
        self.set_name("dc_motors")
        self._circuits = circuits
        self.num_joints = n

    def set_current(self, diagram_context, current) -> None:
        """Sets the armature currents [A] in a (root) diagram context."""
        ctx = self._circuits.GetMyMutableContextFromRoot(diagram_context)
        ctx.SetContinuousState(np.asarray(current, dtype=float))


def loop_motor_state_space(motors: MotorSet):
    """(A, B, C, D) of the motors on the plant's state: input ``[q; qdot; v]``.

    The same circuits as :func:`motor_state_space` (state ``i``, output
    ``[tau; i]``), with the input columns of the plant's state output
    ``[q; qdot]`` followed by the voltage, so that the closed loop needs no
    Demultiplexer to take ``qdot`` out of the plant's state (the benchmark's
    native floor takes its motors' input the same way).
    """
    R, L, Kb, Km, G = motor_arrays(motors)
    n = len(motors)
    A = np.diag(-R / L)
    B = np.hstack([np.zeros((n, n)), np.diag(-Kb * G / L), np.diag(1.0 / L)])
    C = np.vstack([np.diag(G * Km), np.eye(n)])
    D = np.zeros((2 * n, 3 * n))
    return A, B, C, D


class DCMotorBlocks:
    """The motors of :class:`DCMotors` added flat to a loop's DiagramBuilder.

    :func:`add_dc_motors` adds the three C++ blocks (the input Multiplexer
    ``[q; qdot; v]``, the circuits' LinearSystem, the output Demultiplexer
    ``[tau; i]``) to the closed loop's own builder, without DCMotors'
    wrapper Diagram: every derivative evaluation of the loop then crosses one
    Diagram boundary and one Demultiplexer fewer (same arithmetic: the
    circuits' rows are those of the benchmark's floor; the manual's
    performance page has the measured saving). This handle gives the loop
    what it used of DCMotors, by the same names:

    - ``GetInputPort("joint_state")`` (the plant's ``[q; qdot]``, 2n) and
      ``GetInputPort("voltage")`` [V];
    - ``GetOutputPort("joint_torque")`` [N m] and ``GetOutputPort("current")``
      [A], both of the output Demultiplexer, whose context
      ``GetMyContextFromRoot(root)`` returns;
    - ``set_current(root_context, current)``; ``get_name()`` is the circuits'
      name ("dc_motors"), the system holding the currents as its state.
    """

    _OUTPUTS = ("joint_torque", "current")
    _INPUTS = ("joint_state", "voltage")

    def __init__(self, inputs, circuits, outputs, num_joints: int):
        self._inputs, self._circuits, self._outputs = inputs, circuits, outputs
        self.num_joints = num_joints

    def get_name(self) -> str:
        return self._circuits.get_name()

    def HasInputPort(self, name: str) -> bool:
        return name in self._INPUTS

    def HasOutputPort(self, name: str) -> bool:
        return name in self._OUTPUTS

    def GetInputPort(self, name: str):
        if name not in self._INPUTS:
            raise KeyError(f"motors have no input '{name}'; allowed: {self._INPUTS}")
        return self._inputs.get_input_port(self._INPUTS.index(name))

    def GetOutputPort(self, name: str):
        if name not in self._OUTPUTS:
            raise KeyError(f"motors have no output '{name}'; allowed: {self._OUTPUTS}")
        return self._outputs.get_output_port(self._OUTPUTS.index(name))

    def GetMyContextFromRoot(self, root_context):
        """The output Demultiplexer's context (where both outputs evaluate)."""
        return self._outputs.GetMyContextFromRoot(root_context)

    def set_current(self, diagram_context, current) -> None:
        """Sets the armature currents [A] in a (root) diagram context."""
        ctx = self._circuits.GetMyMutableContextFromRoot(diagram_context)
        ctx.SetContinuousState(np.asarray(current, dtype=float))


def add_dc_motors(builder, motors: MotorSet) -> DCMotorBlocks:
    """Adds the motors' three blocks to ``builder``; returns their handle.

    The equations and ports of :class:`DCMotors`, except that the back-emf
    input is the plant's whole state ``[q; qdot]`` (``joint_state``, 2n).
    """
    n = len(motors)
    inputs = builder.AddNamedSystem("dc_motors_inputs", Multiplexer([2 * n, n]))
    circuits = builder.AddNamedSystem(
        "dc_motors", LinearSystem(*loop_motor_state_space(motors))
    )
    outputs = builder.AddNamedSystem("dc_motors_outputs", Demultiplexer([n, n]))
    builder.Connect(inputs.get_output_port(), circuits.get_input_port())
    builder.Connect(circuits.get_output_port(), outputs.get_input_port())
    return DCMotorBlocks(inputs, circuits, outputs, n)


@TemplateSystem.define("DCMotorsLeaf_")
def DCMotorsLeaf_(T):
    class Impl(LeafSystem_[T]):
        """The six DC motors as one pure-Python LeafSystem.

        The same equations, ports and ``set_current`` helper as
        :class:`DCMotors`, written out per joint instead of as matrices::

            di/dt = (v - R i - Kb G qdot) / L        [A/s]
            tau   = G Km i                           [N m]

        Written with ``TemplateSystem``, so it scalar-converts to AutoDiffXd
        (Drake's linearization) and to symbolic Expression; each evaluation
        runs in Python, so a simulation with it is slower than with
        :class:`DCMotors`. Both outputs depend on the state only (declared as
        their prerequisite), so Drake sees no feedthrough from either input.

        .. pydrake_system::

            name: DCMotorsLeaf
            input_ports:
            - voltage
            - joint_velocity
            output_ports:
            - joint_torque
            - current

        - ``voltage`` [V], one per joint: the armature voltages.
        - ``joint_velocity`` [rad/s]: the joints' speeds (for the back-emf).
        - ``joint_torque`` [N m]: ``G Km i``, what the plant's actuators take.
        - ``current`` [A]: the armature currents, the state.

        Args:
            motors: the motors actually simulated.
        """

        def _construct(self, motors, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._motors = motors
            self._R, self._L, self._Kb, self._Km, self._G = motor_arrays(motors)
            n = len(motors)
            self.num_joints = n
            self._state = self.DeclareContinuousState(n)
            self._voltage = self.DeclareVectorInputPort("voltage", n)
            self._joint_velocity = self.DeclareVectorInputPort("joint_velocity", n)
            state_only = {self.all_state_ticket()}
            self._joint_torque = self.DeclareVectorOutputPort(
                "joint_torque",
                n,
                self._calc_joint_torque,
                prerequisites_of_calc=state_only,
            )
            self._current = self.DeclareVectorOutputPort(
                "current", n, self._calc_current, prerequisites_of_calc=state_only
            )
            self.set_name("dc_motors")

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._motors, converter=converter)

        def set_current(self, diagram_context, current) -> None:
            """Sets the armature currents [A] in a (root) diagram context."""
            ctx = self.GetMyMutableContextFromRoot(diagram_context)
            ctx.SetContinuousState(np.asarray(current, dtype=float))

        def DoCalcTimeDerivatives(self, context, derivatives):
            i = context.get_continuous_state_vector().CopyToVector()
            v = self._voltage.Eval(context)
            qd = self._joint_velocity.Eval(context)
            di = (v - self._R * i - self._Kb * self._G * qd) / self._L
            derivatives.get_mutable_vector().SetFromVector(di)

        def _calc_joint_torque(self, context, output):
            i = context.get_continuous_state_vector().CopyToVector()
            output.SetFromVector(self._G * self._Km * i)

        def _calc_current(self, context, output):
            output.SetFromVector(context.get_continuous_state_vector().CopyToVector())

    return Impl


#: The float instantiation: ``DCMotorsLeaf(motors)``.
DCMotorsLeaf = DCMotorsLeaf_[None]
