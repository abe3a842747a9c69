"""The load torques the arm puts on the motors (the paper's Fig. 3).

``tau_l = M(q) qddot + C(q, qdot) qdot + g(q)`` of the *bare* arm (no rotor
inertia, no joint damping, gravity on), at the simulated state and
acceleration. This is an output only, for logging and analysis: in the loop
the arm's reaction reaches the motors through the actuated MultibodyPlant.
Drake's ``InverseDynamics`` on the bare plant computes it in C++; on the
actuated plant it would wrongly include ``G^2 Jm qddot`` and the damping.
"""

from __future__ import annotations

from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import Diagram, DiagramBuilder


class LoadTorque(Diagram):
    """Bare-arm inverse dynamics as a system.

    .. pydrake_system::

        name: LoadTorque
        input_ports:
        - state
        - acceleration
        output_ports:
        - load_torque

    - ``state`` [rad, rad/s]: ``[q; qdot]`` of the simulated arm.
    - ``acceleration`` [rad/s^2]: ``qddot``.
    - ``load_torque`` [N m]: ``tau_l`` per joint, joint side.

    Args:
        bare_plant: a finalized MultibodyPlant of the bare arm
            (``drake_ff.robots.make_plant(kind="bare")``).
    """

    def __init__(self, bare_plant):
        super().__init__()
        b = DiagramBuilder()
        inv = b.AddNamedSystem(
            "inverse_dynamics",
            InverseDynamics(
                bare_plant, InverseDynamics.InverseDynamicsMode.kInverseDynamics
            ),
        )
        b.ExportInput(inv.get_input_port_estimated_state(), "state")
        b.ExportInput(inv.get_input_port_desired_acceleration(), "acceleration")
        b.ExportOutput(inv.get_output_port_generalized_force(), "load_torque")
        b.BuildInto(self)
        self.set_name("load_torque")
        self.bare_plant = bare_plant


def add_load_torque(builder, bare_plant, state, acceleration):
    """Adds the load torque's block to ``builder`` flat: no wrapper Diagram.

    The same Drake ``InverseDynamics`` of the bare arm as :class:`LoadTorque`,
    named "load_torque", its inputs connected to ``state`` ([q; qdot], rad and
    rad/s) and ``acceleration`` (qddot, rad/s^2). The closed loop uses this
    form: a Diagram boundary costs every derivative evaluation (its context
    is marked stale with every change of time and state), which this one
    would add for a signal that is only logged.

    Returns:
        The block; its output ``get_output_port_generalized_force()`` is the
        load torque [N m] per joint. It keeps ``bare_plant`` alive.
    """
    inv = builder.AddNamedSystem(
        "load_torque",
        InverseDynamics(
            bare_plant, InverseDynamics.InverseDynamicsMode.kInverseDynamics
        ),
    )
    inv.bare_plant = bare_plant
    builder.Connect(state, inv.get_input_port_estimated_state())
    builder.Connect(acceleration, inv.get_input_port_desired_acceleration())
    return inv
