"""The arm's reflected inertia per joint: the range of M_jj(q) the motors see.

The paper designs each joint on its rotor alone (``G^2 Jm`` at the joint) and
treats the arm as a disturbance. An arm's own diagonal inertia ``M_jj(q)``
can be several times the rotor's, so the design's nominal model can be far
from the real one. This module measures how far: ``M_jj`` of the bare arm (no
rotors) over a grid of the joint-limit workspace and along a trajectory,
without and with a payload. ``q1`` plays no part (a fixed-base arm's mass
matrix does not depend on its first joint: turning the whole arm about that
axis changes no distance between its bodies). ``M`` is affine in the payload
mass, so the extremes over ``[0, m]`` are at 0 and at ``m``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from drake_ff.robots.motors import MotorSet
from drake_ff.robots.robot import get_robot


def _robot(motors: MotorSet):
    return motors.robot if getattr(motors, "robot", None) is not None else get_robot()


#: Grid points per joint (q2..qn) of the workspace grid ...
GRID_POINTS = 7
#: ... as long as the grid has at most this many points (7 per joint for up
#: to six joints); with more joints, fewer points per joint.
GRID_BUDGET = 7**5


def grid_points_for(n: int, points: int = GRID_POINTS) -> int:
    """Points per joint of the workspace grid of an ``n``-joint arm (>= 2)."""
    if n <= 1:
        return points
    most = int(GRID_BUDGET ** (1.0 / (n - 1)) + 1e-9)
    return max(2, min(points, most))


@dataclass
class JointInertia:
    """One joint's inertias [kg m^2], joint side.

    Attributes:
        name: the joint.
        rotor: ``G^2 Jm``, the rotor's reflected inertia.
        grid: ``(min, mean, max)`` of ``M_jj`` over the workspace grid, bare arm.
        trajectory: ``(min, mean, max)`` along the trajectory, bare arm (None
            without a trajectory).
        payload_mass: the payload [kg] of the ``*_payload`` figures.
        grid_payload, trajectory_payload: the same with the payload.
    """

    name: str
    rotor: float
    grid: tuple
    trajectory: tuple | None
    payload_mass: float
    grid_payload: tuple
    trajectory_payload: tuple | None

    @property
    def arm_min(self) -> float:
        """Smallest arm inertia: grid or trajectory, without the payload."""
        lo = [self.grid[0]] + ([self.trajectory[0]] if self.trajectory else [])
        return float(min(lo))

    @property
    def arm_max(self) -> float:
        """Largest arm inertia: grid or trajectory, with the payload."""
        hi = [self.grid_payload[2]]
        if self.trajectory_payload:
            hi.append(self.trajectory_payload[2])
        return float(max(hi))

    @property
    def arm_mean(self) -> float:
        """Mean along the trajectory (grid mean without one), no payload."""
        return float(self.trajectory[1] if self.trajectory else self.grid[1])

    def to_json(self) -> dict:
        return {
            "name": self.name,
            "rotor_reflected_kg_m2": self.rotor,
            "grid_min_mean_max": list(self.grid),
            "trajectory_min_mean_max": (
                list(self.trajectory) if self.trajectory else None
            ),
            "payload_mass_kg": self.payload_mass,
            "grid_with_payload_min_mean_max": list(self.grid_payload),
            "trajectory_with_payload_min_mean_max": (
                list(self.trajectory_payload) if self.trajectory_payload else None
            ),
            "range_kg_m2": [self.arm_min, self.arm_max],
        }


def _diagonals(plant, qs) -> np.ndarray:
    ctx = plant.CreateDefaultContext()
    out = np.empty((len(qs), plant.num_positions()))
    for k, q in enumerate(qs):
        plant.SetPositions(ctx, q)
        out[k] = np.diag(plant.CalcMassMatrix(ctx))
    return out


def workspace_grid(plant, points: int = GRID_POINTS) -> np.ndarray:
    """Joint angles on a grid of the joint limits, q1 = 0 (M does not depend on it).

    ``points`` per joint, fewer for a long arm (:func:`grid_points_for`).
    """
    lo = np.asarray(plant.GetPositionLowerLimits(), float)
    hi = np.asarray(plant.GetPositionUpperLimits(), float)
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    points = grid_points_for(lo.size, points)
    axes = [np.array([0.0])] + [
        np.linspace(lo[i], hi[i], points) for i in range(1, lo.size)
    ]
    return np.array(list(itertools.product(*axes)))


def _stats(values) -> tuple:
    return (float(np.min(values)), float(np.mean(values)), float(np.max(values)))


def arm_inertia(
    motors: MotorSet,
    *,
    trajectory_q=None,
    payload_mass: float = 0.0,
    grid_points: int = GRID_POINTS,
    mass_scale=1.0,
) -> list[JointInertia]:
    """The range of the arm's ``M_jj(q)`` per joint, beside ``G^2 Jm``.

    Args:
        motors: the motor set (for ``G^2 Jm``; its robot's arm).
        trajectory_q: joint angles along a trajectory [rad], shape (m, n), or None.
        payload_mass: the payload [kg] (a small sphere at the flange).
        grid_points: grid points per joint of the workspace grid (>= 2).
        mass_scale: the links' mass scale, as for the plant.
    """
    robot = _robot(motors)
    bare = robot.make_plant(motors, kind="bare", mass_scale=mass_scale)
    grid_q = workspace_grid(bare, grid_points)
    grid = _diagonals(bare, grid_q)
    traj = None if trajectory_q is None else _diagonals(bare, np.asarray(trajectory_q))
    if payload_mass > 0:
        loaded = robot.make_plant(
            motors, kind="bare", payload_mass=payload_mass, mass_scale=mass_scale
        )
        grid_p = _diagonals(loaded, grid_q)
        traj_p = (
            None
            if trajectory_q is None
            else _diagonals(loaded, np.asarray(trajectory_q))
        )
    else:
        grid_p, traj_p = grid, traj
    out = []
    for j, m in enumerate(motors):
        out.append(
            JointInertia(
                name=m.name,
                rotor=float(m.reflected_inertia),
                grid=_stats(grid[:, j]),
                trajectory=None if traj is None else _stats(traj[:, j]),
                payload_mass=float(payload_mass),
                grid_payload=_stats(grid_p[:, j]),
                trajectory_payload=None if traj_p is None else _stats(traj_p[:, j]),
            )
        )
    return out


def trajectory_mean_inertia(motors: MotorSet, trajectory_q, mass_scale=1.0):
    """Mean of the bare arm's ``M_jj`` along ``trajectory_q`` [kg m^2], per joint."""
    bare = _robot(motors).make_plant(motors, kind="bare", mass_scale=mass_scale)
    return _diagonals(bare, np.asarray(trajectory_q)).mean(axis=0)
