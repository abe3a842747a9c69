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
