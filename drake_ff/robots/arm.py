"""The rigid-body terms of any arm plant: the load torques of the paper's eq. (30).

Drake API notes: ``CalcInverseDynamics`` leaves gravity and joint damping out
unless the forces from ``CalcForceElementsContribution`` are passed to it;
``CalcGravityGeneralizedForces`` returns ``tau_g = -g(q)`` (minus the
toolbox's ``gravload``); ``CalcMassMatrix`` includes actuators' reflected
inertia, which :func:`bare_arm_dynamics` takes back out.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant


def joint_positions_limits(plant: MultibodyPlant) -> tuple[np.ndarray, np.ndarray]:
    """The joints' position limits ``(lower, upper)`` [rad], each of shape (nq,)."""
    return (
        np.asarray(plant.GetPositionLowerLimits()),
        np.asarray(plant.GetPositionUpperLimits()),
    )


def _reflected_inertia(plant: MultibodyPlant, context) -> np.ndarray:
    """Per-velocity reflected rotor inertia G^2 Jm [kg m^2] the plant carries."""
    out = np.zeros(plant.num_velocities())
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        out[actuator.joint().velocity_start()] += actuator.calc_reflected_inertia(
            context
        )
    return out


def bare_arm_dynamics(plant: MultibodyPlant, context, q, v):
    """The arm's rigid-body terms at ``(q, v)``: ``tau = M qdd + Cv + g``.

    Sets the plant's state in ``context``. Any actuators' reflected rotor
    inertia is taken out of ``M`` and joint damping is not included, so on an
    actuated plant this still gives the bare arm's terms.

    Args:
        plant: an arm plant (``Robot.make_plant``, any kind).
        context: the plant's context (modified: positions and velocities).
        q: joint positions [rad], shape (n,).
        v: joint velocities [rad/s], shape (n,).

    Returns:
        ``(M, Cv, g)``: mass matrix [kg m^2] (n, n), Coriolis/centrifugal
        torques ``C(q, v) v`` [N m] and the gravity load ``g(q)`` [N m] with the
        toolbox's sign (the torque that holds the arm still;
        ``g = -CalcGravityGeneralizedForces``).
    """
    plant.SetPositions(context, np.asarray(q, dtype=float))
    plant.SetVelocities(context, np.asarray(v, dtype=float))
    M = plant.CalcMassMatrix(context) - np.diag(_reflected_inertia(plant, context))
    Cv = plant.CalcBiasTerm(context)
    g = -plant.CalcGravityGeneralizedForces(context)
    return M, Cv, g


def bare_arm_inverse_dynamics(plant: MultibodyPlant, context, q, v, vdot):
    """Load torques ``tau_l = M(q) vdot + C(q, v) v + g(q)`` [N m], shape (n,).

    Uses :func:`bare_arm_dynamics`, so rotor inertia and damping are excluded
    whatever the plant's kind.
    """
    M, Cv, g = bare_arm_dynamics(plant, context, q, v)
    return M @ np.asarray(vdot, dtype=float) + Cv + g
