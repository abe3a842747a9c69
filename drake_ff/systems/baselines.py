"""Baseline controllers that drive the same six motors through their voltages.

Each baseline is a Drake Diagram of C++ blocks that keeps the controller
contract of :mod:`drake_ff.systems.controller` (ports ``measured_state``,
``desired_state``, ``desired_jerk`` -> ``voltage``, and
``set_initial_state``); :func:`drake_ff.sim.factories.control_law` builds each
from its specification (``controller: !ComputedTorque {...}`` etc.).

- :class:`ComputedTorqueController`: Drake's ``InverseDynamicsController`` on
  the nominal actuated plant (arm + reflected rotor inertia + joint damping)
  gives the joint torques ``tau = M(q)(qdd_d + kd e' + kp e) + C v + g + D v``;
  a PI current loop per motor, with back-emf feedforward, turns them into
  voltages. It needs the measured armature currents: an extra input port
  ``current``, which ``build_closed_loop`` wires from the motors.
- :class:`PDVoltageController`: independent-joint PD on the voltage,
  ``v = kp (theta_d - theta) + kd (theta_d' - theta')``; no model, no
  feedforward, no integral action.
- :func:`feedforward_only`: the paper's compensator without the mu loop
  (``RobustFeedforwardCompensator(design, feedback=False)``): plant-inversion
  feedforward plus the inner state feedback ``-K x``.

Gains (documented defaults, all overridable):

- computed torque: outer error dynamics ``e'' + 2 w_n e' + w_n^2 e = 0`` with
  ``w_n = CT_BANDWIDTH`` (critically damped); current loop
  ``v = R i_d + Kb G qdot + L w_c (i_d - i) + R w_c \\int (i_d - i)``, which
  cancels the armature's pole ``R/L`` and leaves ``i / i_d = w_c / (s + w_c)``
  with ``w_c = CURRENT_LOOP_BANDWIDTH``, 20 times faster than ``w_n`` (the
  usual cascade separation is 5-10x).
- PD: per joint the nominal motor model's closed loop
  ``s^3 + a2 s^2 + (a1 + b kd) s + b kp`` is given a pair of poles with
  damping ``PD_DAMPING`` at the paper design's outer bandwidth of that joint
  (the geometric mean of its outer poles' magnitudes, capped at ``a2 / 2``
  so that the third pole, which with two gains lands at ``-(a2 - 2 zeta w)``,
  stays in the left half-plane with room to spare).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Demultiplexer,
    LinearSystem,
    MatrixGain,
    Multiplexer,
    PassThrough,
)

from drake_ff.design import Design
from drake_ff.errors import DesignError
from drake_ff.robots.motors import MotorSet
from drake_ff.systems import RobustFeedforwardCompensator
from drake_ff.systems.compensator import export_controller_ports
from drake_ff.systems.controller import hold_linear_law
from drake_ff.systems.dc_motors import motor_arrays

#: Natural frequency w_n [rad/s] of computed torque's outer error dynamics.
CT_BANDWIDTH = 100.0
#: Bandwidth w_c [rad/s] of computed torque's armature current loop.
CURRENT_LOOP_BANDWIDTH = 2000.0
#: Damping ratio of the PD controller's dominant pole pair [-].
PD_DAMPING = 0.7

#: The controllers' names, in the order compare reports them (the
#: specification's kinds: drake_ff.config.CONTROLLER_NAMES).
CONTROLLERS = (
    "robust_feedforward",
    "feedforward_only",
    "computed_torque",
    "pd_voltage",
)


def current_loop_matrices(motors: MotorSet, bandwidth: float = CURRENT_LOOP_BANDWIDTH):
    """(A, B, C, D) of the PI current loop with back-emf feedforward.

    Input ``[tau (n); i (n); qdot (n)]`` [N m, A, rad/s], state the integral
    of the current error ``\\int (i_d - i)`` [A s], output the voltages [V],
    with ``i_d = tau / (G Km)``.
    """
    R, L, Kb, Km, G = motor_arrays(motors)
    n = len(motors)
    to_current = np.diag(1.0 / (G * Km))
    kp, ki = L * bandwidth, R * bandwidth
    A = np.zeros((n, n))
    B = np.hstack([to_current, -np.eye(n), np.zeros((n, n))])
    C = np.diag(ki)
    D = np.hstack([np.diag(R + kp) @ to_current, -np.diag(kp), np.diag(Kb * G)])
    return A, B, C, D


class ComputedTorqueController(Diagram):
    """Computed torque (inverse dynamics) plus a PI current loop per motor.

    .. pydrake_system::

        name: ComputedTorqueController
        input_ports:
        - measured_state
        - desired_state
        - desired_jerk
        - current
        output_ports:
        - voltage
        - desired_torque

    - ``measured_state`` [rad, rad/s, rad/s^2]: ``[q; qdot; qddot]`` (3n);
      ``qddot`` is not used.
    - ``desired_state``: ``[theta_d; theta_d'; theta_d'']`` (3n).
    - ``desired_jerk`` [rad/s^3]: not used (kept for the common ports).
    - ``current`` [A]: the measured armature currents (n).
    - ``voltage`` [V]: the armature voltages (n).
    - ``desired_torque`` [N m]: the inverse-dynamics joint torques (n).

    Args:
        model_plant: the controller's finalized model of the arm, kind
            ``"actuated"`` (with the *nominal* motors and masses: a mismatch
            study changes the simulated plant, not this one).
        motors: the nominal motors (R, L, Kb, Km, G of the current loop).
        bandwidth: ``w_n`` of the outer error dynamics [rad/s].
        current_bandwidth: ``w_c`` of the current loop [rad/s].
    """

    def __init__(
        self,
        model_plant,
        motors: MotorSet,
        *,
        bandwidth: float = CT_BANDWIDTH,
        current_bandwidth: float = CURRENT_LOOP_BANDWIDTH,
    ):
        super().__init__()
        for name, value in (
            ("bandwidth", bandwidth),
            ("current_bandwidth", current_bandwidth),
        ):
            if not (np.isfinite(value) and value > 0):
                raise DesignError(
                    f"computed torque: {name} = {value!r}; "
                    "allowed: a number > 0 [rad/s]"
                )
        n = len(motors)
        self.model_plant, self.motors = model_plant, motors
        self.bandwidth, self.current_bandwidth = bandwidth, current_bandwidth
        b = DiagramBuilder()
        meas = b.AddNamedSystem("split_measured", Demultiplexer([2 * n, n]))
        des = b.AddNamedSystem("split_desired", Demultiplexer([2 * n, n]))
        speed = b.AddNamedSystem("speed", Demultiplexer([n, n]))
        idc = b.AddNamedSystem(
            "inverse_dynamics",
            InverseDynamicsController(
                model_plant,
                kp=np.full(n, bandwidth**2),
                ki=np.zeros(n),
                kd=np.full(n, 2.0 * bandwidth),
                has_reference_acceleration=True,
            ),
        )
        mux = b.AddNamedSystem("current_loop_inputs", Multiplexer([n, n, n]))
        loop = b.AddNamedSystem(
            "current_loop",
            LinearSystem(*current_loop_matrices(motors, current_bandwidth)),
        )
        jerk = b.AddNamedSystem("unused_jerk", PassThrough(n))
        b.Connect(meas.get_output_port(0), idc.get_input_port_estimated_state())
        b.Connect(des.get_output_port(0), idc.get_input_port_desired_state())
        b.Connect(des.get_output_port(1), idc.get_input_port_desired_acceleration())
        b.Connect(meas.get_output_port(0), speed.get_input_port())
        b.Connect(idc.GetOutputPort("generalized_force"), mux.get_input_port(0))
        b.Connect(speed.get_output_port(1), mux.get_input_port(2))
        b.Connect(mux.get_output_port(), loop.get_input_port())
        b.ExportInput(meas.get_input_port(), "measured_state")
        b.ExportInput(des.get_input_port(), "desired_state")
        b.ExportInput(jerk.get_input_port(), "desired_jerk")
        b.ExportInput(mux.get_input_port(1), "current")
        b.ExportOutput(loop.get_output_port(), "voltage")
        b.ExportOutput(idc.GetOutputPort("generalized_force"), "desired_torque")
        b.BuildInto(self)
        self.set_name("computed_torque")
        self._loop, self._meas, self._des = loop, meas, des

    def set_initial_state(self, root_context, voltage) -> None:
        """The held start: the current loop's integrals give ``voltage`` [V].

        Facing theta_d(0) at rest, the inverse dynamics ask
        ``tau = M(q) kp (theta_d - q) + g(q)`` (q at rest); the integrals are
        set so that the loop's output for that torque is ``voltage``.
        """
        n = len(self.motors)
        loop_ctx = self._loop.GetMyContextFromRoot(root_context)
        u = np.array(self._loop.get_input_port().Eval(loop_ctx))
        meas = self._meas.GetMyContextFromRoot(root_context)
        x = np.asarray(self._meas.get_input_port().Eval(meas))
        des = self._des.GetMyContextFromRoot(root_context)
        xd = np.asarray(self._des.get_input_port().Eval(des))
        ctx = self.model_plant.CreateDefaultContext()
        self.model_plant.SetPositions(ctx, x[:n])
        e = xd[:n] - x[:n]
        M = self.model_plant.CalcMassMatrix(ctx)
        tau_g = self.model_plant.CalcGravityGeneralizedForces(ctx)
        u[:n] = M @ (self.bandwidth**2 * e) - tau_g
        hold_linear_law(self._loop, root_context, voltage, u=u)


def _outer_bandwidth(d) -> float:
    """Geometric-mean magnitude of a joint design's outer poles [rad/s]."""
    return float(np.exp(np.mean(np.log(np.abs(d.outer_poles)))))


def pd_gains(design: Design, damping: float = PD_DAMPING) -> tuple:
    """Per-joint PD gains ``(kp [V/rad], kd [V s/rad])`` by the module's rule.

    ``damping`` is the damping ratio of the dominant pole pair [-].

    Raises:
        DesignError: when the rule asks for a negative kd (the motor's own
            back-emf damping already exceeds the requested pair's).
    """
    kp, kd = [], []
    for d in design:
        m = d.model
        w = min(_outer_bandwidth(d), 0.5 * m.a2)
        alpha = m.a2 - 2.0 * damping * w
        if not alpha > 0:
            raise DesignError(
                f"PD, joint '{d.name}': a pole pair at {w} rad/s needs a third pole "
                f"at {-alpha:g} rad/s; allowed: w < a2 / (2 zeta) = "
                f"{m.a2 / (2 * damping):g} rad/s"
            )
        s_coeff = w**2 + 2.0 * damping * w * alpha
        kd_j = (s_coeff - m.a1) / m.b
        if kd_j < 0:
            # The pair is slower than the motor's own back-emf damping allows:
            # raise w to the smallest bandwidth with kd >= 0 (a pure P law).
            # (1 - 4 z^2) w^2 + 2 z a2 w - a1 = 0, the smaller positive root.
            z = PD_DAMPING
            qa, qb, qc = 1.0 - 4.0 * z**2, 2.0 * z * m.a2, -m.a1
            disc = qb**2 - 4.0 * qa * qc
            if disc >= 0 and qa != 0:
                roots = sorted(
                    r for r in np.roots([qa, qb, qc]).real if r > w and r > 0
                )
                if roots and roots[0] < 0.5 * m.a2 / z:
                    w = float(roots[0]) * (1.0 + 1e-12)
                    alpha = m.a2 - 2.0 * z * w
                    kd_j = max(0.0, (w**2 + 2.0 * z * w * alpha - m.a1) / m.b)
        if kd_j < 0:
            raise DesignError(
                f"PD, joint '{d.name}': kd = {kd_j:g} < 0; allowed: kd >= 0 (choose "
                "a faster pole pair)"
            )
        kp.append(alpha * w**2 / m.b)
        kd.append(kd_j)
    return np.array(kp), np.array(kd)


class PDVoltageController(Diagram):
    """Independent-joint PD voltage control, ``v = kp e_theta + kd e_theta'``.

    .. pydrake_system::

        name: PDVoltageController
        input_ports:
        - measured_state
        - desired_state
        - desired_jerk
        output_ports:
        - voltage

    Ports as for the paper's compensator; only ``theta``, ``theta'`` and their
    desired values are used. Errors are ``desired - measured``.

    Args:
        kp: per-joint position gains [V/rad].
        kd: per-joint velocity gains [V s/rad].
    """

    def __init__(self, kp, kd):
        super().__init__()
        kp, kd = np.asarray(kp, float), np.asarray(kd, float)
        n = kp.size
        self.kp, self.kd = kp, kd
        Z = np.zeros((n, n))
        # Input [x (3n); x_d (3n); jerk (n)], the same stacking as the compensator.
        D = np.hstack([-np.diag(kp), -np.diag(kd), Z, np.diag(kp), np.diag(kd), Z, Z])
        b = DiagramBuilder()
        law = b.AddNamedSystem("law", MatrixGain(D))
        export_controller_ports(b, law, n)
        b.BuildInto(self)
        self.set_name("pd_voltage")

    def set_initial_state(self, root_context, voltage) -> None:
        """No state: the held start has nothing to set."""


def feedforward_only(design: Design) -> RobustFeedforwardCompensator:
    """The paper's feedforward branch and inner loop, without the mu loop."""
    c = RobustFeedforwardCompensator(design, feedback=False)
    c.set_name("feedforward_only")
    return c


# --- Cost of one control update -------------------------------------------------

#: Luh, Walker & Paul (1980), "On-line computational scheme for mechanical
#: manipulators", ASME J. Dyn. Syst. Meas. Control 102: the recursive
#: Newton-Euler inverse dynamics of an n-joint arm costs 150 n - 48
#: multiplications and 131 n - 48 additions (the figure quoted in Craig's and
#: Featherstone's textbooks).
RNEA_MULTIPLIES = (150, -48)
RNEA_ADDS = (131, -48)


def _linear_ops(A, B, C, D) -> tuple[int, int]:
    """Multiplies and adds of one update of a linear law, from its nonzeros.

    ``y = C x + D u`` and ``x += h (A x + B u)`` (explicit Euler: p more
    multiplies and adds per state).
    """
    out = np.hstack([C, D]) if C.size else D
    dyn = np.hstack([A, B]) if A.size else np.zeros((0, 1))
    mul = int(np.count_nonzero(out) + np.count_nonzero(dyn))
    add = int(
        sum(max(int(np.count_nonzero(r)) - 1, 0) for r in out)
        + sum(max(int(np.count_nonzero(r)) - 1, 0) for r in dyn)
    )
    live = int(np.count_nonzero(np.any(dyn != 0, axis=1))) if dyn.size else 0
    return mul + live, add + live


def operation_counts(name: str, design: Design) -> dict:
    """Arithmetic operations of one control update, per joint and in total.

    Worked out from the implemented law (nonzero entries of its matrices);
    for computed torque the inverse dynamics are counted as the recursive
    Newton-Euler algorithm (:data:`RNEA_MULTIPLIES`, :data:`RNEA_ADDS`).
    """
    from drake_ff.systems.compensator import compensator_matrices

    n = len(design)
    if name in ("robust_feedforward", "feedforward_only"):
        mul, add = _linear_ops(
            *compensator_matrices(design, feedback=name == "robust_feedforward")
        )
        how = "nonzeros of the compensator's (A, B, C, D) + Euler integration"
    elif name == "pd_voltage":
        mul, add = 2 * n, 3 * n
        how = (
            "v = kp (th_d - th) + kd (th_d' - th'): 2 subtractions, 2 multiplies, 1 add"
        )
    elif name == "computed_torque":
        motors = MotorSet(joints=[d.motor for d in design])
        cm, ca = _linear_ops(*current_loop_matrices(motors))
        # Outer loop per joint: vd_ref = vd_d + kp e + kd e' (2 mul, 4 add);
        # rotor inertia and damping terms added to the RNEA (2 mul, 2 add).
        mul = RNEA_MULTIPLIES[0] * n + RNEA_MULTIPLIES[1] + 4 * n + cm
        add = RNEA_ADDS[0] * n + RNEA_ADDS[1] + 6 * n + ca
        how = (
            "recursive Newton-Euler 150n-48 mul, 131n-48 add (Luh, Walker & Paul "
            "1980) + PD outer loop + rotor/damping terms + PI current loop"
        )
    else:
        raise DesignError(f"controller = {name!r}; allowed: {', '.join(CONTROLLERS)}")
    return {
        "multiplies": int(mul),
        "adds": int(add),
        "total": int(mul + add),
        "per_joint": (mul + add) / n,
        "how": how,
    }


def time_update(
    controller, n_joints: int, *, repeats: int = 2000, seed: int = 0
) -> dict:
    """Measured wall time of one ``CalcOutput`` of a controller [s].

    Each repetition fixes new random inputs (so the cache is invalidated) and
    evaluates the voltage; the cost of fixing the inputs alone is measured
    the same way and subtracted.
    """
    import time

    rng = np.random.default_rng(seed)
    ctx = controller.CreateDefaultContext()
    ports = [
        controller.GetInputPort(name)
        for name in ("measured_state", "desired_state", "desired_jerk", "current")
        if controller.HasInputPort(name)
    ]
    values = [rng.standard_normal((repeats, p.size())) * 0.1 for p in ports]
    values = [[np.ascontiguousarray(row) for row in v] for v in values]
    out = controller.GetOutputPort("voltage")

    def run(evaluate: bool) -> float:
        start = time.perf_counter()
        for k in range(repeats):
            for p, v in zip(ports, values, strict=True):
                p.FixValue(ctx, v[k])
            if evaluate:
                out.Eval(ctx)
        return (time.perf_counter() - start) / repeats

    # The machine is shared: the minimum over batches is the least disturbed.
    total = min(run(True) for _ in range(5))
    fix = min(run(False) for _ in range(5))
    return {"seconds": max(total - fix, 0.0), "with_input_fixing_s": total}


def time_inverse_dynamics(plant, *, repeats: int = 2000, seed: int = 0) -> float:
    """Measured wall time of one ``plant.CalcInverseDynamics`` (with forces) [s]."""
    import time

    from pydrake.multibody.tree import MultibodyForces

    rng = np.random.default_rng(seed)
    ctx = plant.CreateDefaultContext()
    n = plant.num_velocities()
    forces = MultibodyForces(plant)
    x = rng.standard_normal((repeats, 3 * n)) * 0.1

    def run() -> float:
        start = time.perf_counter()
        for k in range(repeats):
            plant.SetPositionsAndVelocities(ctx, x[k, : 2 * n])
            plant.CalcForceElementsContribution(ctx, forces)
            plant.CalcInverseDynamics(ctx, x[k, 2 * n :], forces)
        return (time.perf_counter() - start) / repeats

    return min(run() for _ in range(5))
