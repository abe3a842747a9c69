"""The robust feedforward compensator: feedforward v_d plus the mu loop v'.

Per joint (state ``x = [theta, theta', theta'']``, desired ``x_d``)::

    u   = -K x + k0 (v_d + v')                                    (eqs. 3, 26)
    v_d = (theta_d''' + al2 theta_d'' + al1 theta_d' + al0 theta_d) / (b k0)
                                                          (eq. 28, Fig. 1)

with ``s^3 + al2 s^2 + al1 s + al0`` the inner closed-loop polynomial. The
paper's outer law (eqs. 23-25) needs derivatives of the error beyond theta'';
integrated once (p = 1) or twice (p = 2) it needs only measured signals.
With ``e = x - x_d``, ``e_th = theta - theta_d`` and ``w = v' + mu_z . e``::

    p = 1:  w'  - b1 w          = -mu_y1 e_th
    p = 2:  w'' - b1 w' - b2 w  = -mu_y1 e_th - mu_y2 e_th'

(for b = 0: an integral, or a double and a single integral, of the angle
error, plus full-state feedback ``-mu_z . e``). The compensator's state is
``w`` (and ``w'`` for p = 2) per joint; everything is linear in the inputs, so
the whole compensator is one C++ LinearSystem
(:class:`RobustFeedforwardCompensator`). :data:`RobustFeedforwardCompensatorLeaf`
writes the same law out in a pure-Python LeafSystem.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import LinearSystem, Multiplexer
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_ff.design import Design
from drake_ff.systems.controller import desired_motion_entries, hold_linear_law


def compensator_matrices(design: Design, *, feedback: bool = True):
    """(A, B, C, D) of the compensator as one linear system.

    Input ``[x (3n); x_d (3n); theta_d''' (n)]`` with ``x = [q; qdot; qddot]``
    stacked by quantity; state ``[w_1..w_n]`` for p = 1 and
    ``[w_1, w_1', ..., w_n, w_n']`` for p = 2; output the voltages (n).

    Args:
        design: the verified gains.
        feedback: False drops the mu loop (v' = 0): the feedforward branch
            with the inner state feedback only.
    """
    n, p = len(design), design.p
    nu = 7 * n
    A = np.zeros((p * n, p * n))
    B = np.zeros((p * n, nu))
    C = np.zeros((n, p * n))
    D = np.zeros((n, nu))

    def x_idx(j, k):  # measured quantity k of joint j
        return k * n + j

    def xd_idx(j, k):  # desired quantity k of joint j
        return 3 * n + k * n + j

    for j, d in enumerate(design):
        m = d.model
        al2, al1, al0 = d.inner_coeffs
        gain_ff = 1.0 / m.b  # k0 * v_d = (jerk + al2 th'' + al1 th' + al0 th) / b
        D[j, 6 * n + j] += gain_ff
        for k, coef in enumerate((al0, al1, al2)):
            D[j, xd_idx(j, k)] += gain_ff * coef
        for k in range(3):
            D[j, x_idx(j, k)] -= d.K[k]
        if not feedback:
            continue
        s = p * j  # first state of joint j
        mu_y, mu_z = d.mu_y, d.mu_z
        # v' = w - mu_z . e  (w = state s), scaled by k0 in u.
        C[j, s] = d.k0
        for k in range(3):
            D[j, x_idx(j, k)] -= d.k0 * mu_z[k]
            D[j, xd_idx(j, k)] += d.k0 * mu_z[k]
        # The last state's derivative: sum_j b_j w^(p-j) - mu_y . [e_th, e_th'].
        last = s + p - 1
        for i in range(p - 1):
            A[s + i, s + i + 1] = 1.0
        for jj, bj in enumerate(d.b_coeffs, start=1):
            A[last, s + p - jj] += bj
        for k in range(p):
            B[last, x_idx(j, k)] -= mu_y[k]
            B[last, xd_idx(j, k)] += mu_y[k]
    return A, B, C, D


def holding_state(design: Design, voltage) -> np.ndarray:
    """Compensator state that outputs ``voltage`` [V] at rest with zero error.

    At rest on a constant desired position the output is ``k0 w`` (v_d = 0 at
    theta_d = 0 and K x = 0 at x = 0), so ``w = voltage / k0`` and ``w' = 0``.
    """
    v = np.asarray(voltage, dtype=float)
    out = np.zeros(design.p * len(design))
    for j, d in enumerate(design):
        out[design.p * j] = v[j] / d.k0
    return out


def export_controller_ports(builder, law, n: int) -> None:
    """Gives a law on ``[x; x_d; jerk]`` the compensator's named ports.

    ``law`` has one input of size 7n and one output (the voltages); the
    exported ports are measured_state, desired_state, desired_jerk -> voltage,
    so any controller built this way drops into ``build_closed_loop``.
    """
    mux = builder.AddNamedSystem("inputs", Multiplexer([3 * n, 3 * n, n]))
    builder.Connect(mux.get_output_port(), law.get_input_port())
    builder.ExportInput(mux.get_input_port(0), "measured_state")
    builder.ExportInput(mux.get_input_port(1), "desired_state")
    builder.ExportInput(mux.get_input_port(2), "desired_jerk")
    builder.ExportOutput(law.get_output_port(), "voltage")


class RobustFeedforwardCompensator(Diagram):
    """The paper's controller (Fig. 1) as one C++ LinearSystem.

    .. pydrake_system::

        name: RobustFeedforwardCompensator
        input_ports:
        - measured_state
        - desired_state
        - desired_jerk
        output_ports:
        - voltage

    - ``measured_state`` [rad, rad/s, rad/s^2]: ``[q; qdot; qddot]`` (3n).
    - ``desired_state``: ``[theta_d; theta_d'; theta_d'']`` (3n).
    - ``desired_jerk`` [rad/s^3]: ``theta_d'''`` (n).
    - ``voltage`` [V]: the armature voltages ``u`` (n).

    Args:
        design: the verified per-joint gains (drake_ff.design).
        feedback: False gives the feedforward-only controller (no mu loop).
    """

    def __init__(self, design: Design, *, feedback: bool = True):
        super().__init__()
        n = len(design)
        self.design, self.feedback = design, feedback
        b = DiagramBuilder()
        law = b.AddNamedSystem(
            "law", LinearSystem(*compensator_matrices(design, feedback=feedback))
        )
        export_controller_ports(b, law, n)
        b.BuildInto(self)
        self.set_name("compensator")
        self._law = law
        self.num_states = design.p * n

    def set_state(self, diagram_context, w) -> None:
        """Sets the compensator's integrator states in a (root) diagram context."""
        if self.num_states:
            ctx = self._law.GetMyMutableContextFromRoot(diagram_context)
            ctx.SetContinuousState(np.asarray(w, dtype=float))

    def set_initial_state(self, root_context, voltage) -> None:
        """The held start (drake_ff.systems.controller): output ``voltage`` [V].

        Each joint's output reads its first integrator state through ``k0``,
        so ``w = (voltage - D u) / k0`` and ``w' = 0`` (p = 2).
        """
        if self.feedback and self.num_states:
            n = len(self.design)
            hold_linear_law(
                self._law, root_context, voltage, rest=desired_motion_entries(n)
            )


@TemplateSystem.define("RobustFeedforwardCompensatorLeaf_")
def RobustFeedforwardCompensatorLeaf_(T):
    class Impl(LeafSystem_[T]):
        """The paper's controller (Fig. 1) as one pure-Python LeafSystem.

        The same ports, state layout and ``set_state`` helper as
        :class:`RobustFeedforwardCompensator`, with the law of the module
        docstring written out for all joints at once (numpy arrays over the
        joints) instead of folded into one matrix; p = 1, p = 2 and
        ``feedback=False`` as there. Written with ``TemplateSystem``, so it
        scalar-converts to AutoDiffXd (Drake's linearization) and symbolic
        Expression. The voltage depends directly on all three inputs (the
        state feedback ``-K x`` on the measured state, the feedforward on the
        desired ones) and on the state ``w``: that is its declared
        prerequisite set. A loop through it is still not algebraic, because
        the motors' torque depends on their state only.

        .. pydrake_system::

            name: RobustFeedforwardCompensatorLeaf
            input_ports:
            - measured_state
            - desired_state
            - desired_jerk
            output_ports:
            - voltage

        - ``measured_state`` [rad, rad/s, rad/s^2]: ``[q; qdot; qddot]`` (3n).
        - ``desired_state``: ``[theta_d; theta_d'; theta_d'']`` (3n).
        - ``desired_jerk`` [rad/s^3]: ``theta_d'''`` (n).
        - ``voltage`` [V]: the armature voltages ``u`` (n).

        Args:
            design: the verified per-joint gains (drake_ff.design).
            feedback: False gives the feedforward-only controller (no mu
                loop; the state then stays constant and is unused).
        """

        def _construct(self, design, feedback=True, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.design, self.feedback = design, feedback
            n, p = len(design), design.p
            self._n, self._p = n, p
            self.num_states = p * n
            # The per-joint gains as arrays over the joints (one row each).
            self._K = np.array([d.K for d in design])  # [V/rad, V s/rad, V s^2/rad]
            self._k0 = np.array([d.k0 for d in design])  # [V s^3/rad]
            self._mu_z = np.array([d.mu_z for d in design])
            self._mu_y = np.array([d.mu_y for d in design]).reshape(n, p)
            self._b_coeffs = np.array([d.b_coeffs for d in design]).reshape(n, p)
            self._alpha = np.array([d.inner_coeffs for d in design])  # al2, al1, al0
            self._b = np.array([d.model.b for d in design])  # [rad/(V s^3)]
            self._state = self.DeclareContinuousState(p * n)
            self._measured_state = self.DeclareVectorInputPort("measured_state", 3 * n)
            self._desired_state = self.DeclareVectorInputPort("desired_state", 3 * n)
            self._desired_jerk = self.DeclareVectorInputPort("desired_jerk", n)
            inputs = (self._measured_state, self._desired_state, self._desired_jerk)
            prerequisites = {self.input_port_ticket(u.get_index()) for u in inputs}
            self._voltage = self.DeclareVectorOutputPort(
                "voltage",
                n,
                self._calc_voltage,
                prerequisites_of_calc=prerequisites | {self.xc_ticket()},
            )
            self.set_name("compensator")

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.design, other.feedback, converter=converter)

        def set_state(self, diagram_context, w) -> None:
            """Sets the integrator states ``w`` in a (root) diagram context.

            The layout is the fast system's: ``[w_1..w_n]`` for p = 1 and
            ``[w_1, w_1', ..., w_n, w_n']`` for p = 2.
            """
            if self.num_states:
                ctx = self.GetMyMutableContextFromRoot(diagram_context)
                ctx.SetContinuousState(np.asarray(w, dtype=float))

        def set_initial_state(self, root_context, voltage) -> None:
            """The held start (drake_ff.systems.controller): output ``voltage``."""
            from drake_ff.systems.controller import rest_voltage

            if not (self.feedback and self.num_states):
                return
            ctx = self.GetMyMutableContextFromRoot(root_context)
            static = rest_voltage(
                self.design,
                self._measured_state.Eval(ctx),
                self._desired_state.Eval(ctx),
            )
            w = np.zeros(self.num_states)
            w[:: self._p] = (np.asarray(voltage, dtype=float) - static) / self._k0
            ctx.SetContinuousState(w)

        def _signals(self, context):
            """``(x, x_d, e = x - x_d)``, each 3 x n (quantity by joint)."""
            n = self._n
            x = self._measured_state.Eval(context).reshape(3, n)
            xd = self._desired_state.Eval(context).reshape(3, n)
            return x, xd, x - xd

        def _states(self, context):
            """The state as n x p: column 0 is w, column 1 (p = 2) is w'."""
            w = context.get_continuous_state_vector().CopyToVector()
            return w.reshape(self._n, self._p)

        def _calc_voltage(self, context, output):
            x, xd, e = self._signals(context)
            jerk = self._desired_jerk.Eval(context)
            K, k0, al = self._K, self._k0, self._alpha
            # Eq. (28): the inner loop's inverse applied to theta_d.
            v_d = (jerk + al[:, 0] * xd[2] + al[:, 1] * xd[1] + al[:, 2] * xd[0]) / (
                self._b * k0
            )
            u = k0 * v_d - (K[:, 0] * x[0] + K[:, 1] * x[1] + K[:, 2] * x[2])
            if self.feedback:
                mu_z = self._mu_z
                v_prime = self._states(context)[:, 0] - (
                    mu_z[:, 0] * e[0] + mu_z[:, 1] * e[1] + mu_z[:, 2] * e[2]
                )
                u = u + k0 * v_prime
            output.SetFromVector(u)

        def DoCalcTimeDerivatives(self, context, derivatives):
            p = self._p
            W = self._states(context)
            if not self.feedback:
                derivatives.get_mutable_vector().SetFromVector(0.0 * W.reshape(-1))
                return
            _, _, e = self._signals(context)
            # Companion form per joint: the states [w, w'] chain, and the last
            # one closes with sum_k b_k w^(p-k) - mu_y . [e_th, e_th'].
            last = 0.0 * W[:, 0]
            for k in range(1, p + 1):
                last = last + self._b_coeffs[:, k - 1] * W[:, p - k]
            for k in range(p):
                last = last - self._mu_y[:, k] * e[k]
            dW = np.concatenate([W[:, 1:], last.reshape(-1, 1)], axis=1)
            derivatives.get_mutable_vector().SetFromVector(dW.reshape(-1))

    return Impl


#: The float instantiation: ``RobustFeedforwardCompensatorLeaf(design)``.
RobustFeedforwardCompensatorLeaf = RobustFeedforwardCompensatorLeaf_[None]
