"""What a controller measures: sensor noise, an acceleration estimate, sampling.

- :func:`add_sensing`: seeded Gaussian noise on the measured angles (and
  velocities), drawn at ``noise_rate`` and held; and theta'' either measured
  or estimated by a second-order Butterworth differentiator of the measured
  velocity, ``a_hat = w_f^2 s / (s^2 + sqrt(2) w_f s + w_f^2) qdot_meas``:
  the standard practice when only encoder/tachometer signals exist (it needs
  no model, so it does not hide the arm's load from the compensator, which an
  observer built on the motor model alone would).
- :class:`SensedController`: any controller behind that stage, with an
  optional voltage clip and sample-and-hold.

Every block is a C++ Drake system (LinearSystem, MatrixGain, Saturation,
ZeroOrderHold, TrajectorySource), so a run costs no Python callback per step.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    LinearSystem,
    MatrixGain,
    Multiplexer,
    PassThrough,
    TrajectorySource,
    ZeroOrderHold,
)
from pydrake.trajectories import PiecewisePolynomial

from drake_ff.systems.controller import add_voltage_clip, hold_sample


def differentiator_matrices(n: int, bandwidth: float):
    """(A, B, C) of n second-order Butterworth differentiators.

    Per joint, state ``[z1, z2]`` with ``z1 -> qdot`` and ``z2 = d z1/dt``;
    ``z2 / qdot = w^2 s / (s^2 + sqrt(2) w s + w^2)``.
    """
    w = bandwidth
    A = np.zeros((2 * n, 2 * n))
    B = np.zeros((2 * n, n))
    C = np.zeros((n, 2 * n))
    for j in range(n):
        A[2 * j, 2 * j + 1] = 1.0
        A[2 * j + 1, 2 * j] = -(w**2)
        A[2 * j + 1, 2 * j + 1] = -np.sqrt(2.0) * w
        B[2 * j + 1, j] = w**2
        C[j, 2 * j + 1] = 1.0
    return A, B, C


def add_sensing(b: DiagramBuilder, n: int, r, duration: float):
    """Adds noise and the acceleration source; returns (input, output) ports.

    Args:
        b: the builder of the controller diagram.
        n: joints.
        r: a ``drake_ff.config.Sensing`` (noise and acceleration source).
        duration: how long noise samples are needed for [s].

    The input takes the true ``[q; qdot; qddot]`` (3n), the output is what the
    controller sees.
    """
    period = 1.0 / r.noise_rate
    count = int(np.ceil(duration / period)) + 3
    rng = np.random.default_rng(r.noise_seed)
    std = np.concatenate(
        [np.full(n, r.angle_noise_std), np.full(n, r.velocity_noise_std)]
    )
    samples = rng.standard_normal((2 * n, count)) * std[:, None]
    # Breaks half a period before each sample time, so that the ZeroOrderHold
    # below samples each value unambiguously, away from a break.
    breaks = (np.arange(count) - 0.5) * period
    source = b.AddNamedSystem(
        "noise_samples",
        TrajectorySource(PiecewisePolynomial.ZeroOrderHold(breaks, samples)),
    )
    hold = b.AddNamedSystem("noise", ZeroOrderHold(period, 2 * n))
    b.Connect(source.get_output_port(), hold.get_input_port())
    split = b.AddNamedSystem("true_state", PassThrough(3 * n))
    mux = b.AddNamedSystem("sensor_inputs", Multiplexer([3 * n, 2 * n]))
    b.Connect(split.get_output_port(), mux.get_input_port(0))
    b.Connect(hold.get_output_port(), mux.get_input_port(1))
    eye, zero = np.eye(n), np.zeros((n, n))
    # [q + n_q; qdot + n_qd] from [q; qdot; qddot; n_q; n_qd].
    measured = np.block([[eye, zero, zero, eye, zero], [zero, eye, zero, zero, eye]])
    if r.acceleration_source == "filtered_derivative":
        A, B, C = differentiator_matrices(n, r.estimator_bandwidth)
        est = b.AddNamedSystem(
            "acceleration_estimator",
            LinearSystem(A, B @ measured[n:], C, np.zeros((n, 5 * n))),
        )
        b.Connect(mux.get_output_port(), est.get_input_port())
        out_mux = b.AddNamedSystem("sensed", Multiplexer([5 * n, n]))
        b.Connect(mux.get_output_port(), out_mux.get_input_port(0))
        b.Connect(est.get_output_port(), out_mux.get_input_port(1))
        gain = np.hstack(
            [
                np.vstack([measured, np.zeros((n, 5 * n))]),
                np.vstack([np.zeros((2 * n, n)), eye]),
            ]
        )
        combine = b.AddNamedSystem("measured_state_out", MatrixGain(gain))
        b.Connect(out_mux.get_output_port(), combine.get_input_port())
    else:
        gain = np.vstack([measured, np.hstack([zero, zero, eye, zero, zero])])
        combine = b.AddNamedSystem("measured_state_out", MatrixGain(gain))
        b.Connect(mux.get_output_port(), combine.get_input_port())
    return split.get_input_port(), combine.get_output_port()


class SensedController(Diagram):
    """Any controller behind the sensing stage (noise, acceleration estimate).

    Same ports as the wrapped controller; a ``current`` input is forwarded.
    An optional symmetric voltage saturation (a plain clip: the baselines
    have no integrator state of the paper's kind to protect) and optional
    sampling: every input sampled and the voltage held (ZeroOrderHold) at
    ``sample_period``, the wrapped law running continuously on held inputs.
    """

    def __init__(
        self,
        inner,
        n: int,
        *,
        sensing=None,
        voltage_limit=None,
        duration=2.0,
        sample_period: float = 0.0,
    ):
        super().__init__()
        b = DiagramBuilder()
        b.AddSystem(inner)
        self._holds = []

        def sampled(port, name):
            """``port`` (an input of ``inner``) behind a sample-and-hold."""
            if sample_period <= 0:
                return port
            hold = b.AddNamedSystem(
                f"sample_{name}", ZeroOrderHold(sample_period, port.size())
            )
            b.Connect(hold.get_output_port(), port)
            self._holds.append(hold)
            return hold.get_input_port()

        measured = sampled(inner.GetInputPort("measured_state"), "measured_state")
        if sensing is not None:
            sense_in, sense_out = add_sensing(b, n, sensing, duration)
            b.ExportInput(sense_in, "measured_state")
            b.Connect(sense_out, measured)
        else:
            b.ExportInput(measured, "measured_state")
        for name in ("desired_state", "desired_jerk", "current"):
            if inner.HasInputPort(name):
                b.ExportInput(sampled(inner.GetInputPort(name), name), name)
        u = inner.GetOutputPort("voltage")
        self._voltage_hold = None
        if sample_period > 0:
            self._voltage_hold = b.AddNamedSystem(
                "voltage_hold", ZeroOrderHold(sample_period, n)
            )
            b.Connect(u, self._voltage_hold.get_input_port())
            u = self._voltage_hold.get_output_port()
        if voltage_limit is not None:
            u = add_voltage_clip(b, u, voltage_limit)
        b.ExportOutput(u, "voltage")
        b.BuildInto(self)
        self.set_name(f"sensed_{inner.get_name()}")
        self.inner = inner

    def set_initial_state(self, root_context, voltage) -> None:
        """The held start: samples taken now, the wrapped law's state set."""
        for hold in self._holds:
            hold_sample(hold, root_context)
        self.inner.set_initial_state(root_context, voltage)
        if self._voltage_hold is not None:
            hold_sample(self._voltage_hold, root_context, voltage)
