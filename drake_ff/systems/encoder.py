"""Sensing as the hardware gives it: a motor-shaft encoder and a state observer.

Per joint, at the sample instants ``t_k = k h`` (SI units, joint side):

- the encoder counts the motor shaft: the joint angle is known in steps of
  ``res = 2 pi / (counts |G|)`` [rad] (``counts`` = lines x 4 with
  quadrature, the motor file's ``encoder_counts``). Measurement noise (shaft
  vibration, edge jitter; seeded, Gaussian, one std per joint) is added to the
  true angle *before* the count, so every measured angle is an integer
  multiple of ``res``::

      q_meas_k = res * round((q(t_k) + n_k) / res)      (halves rounded up)

- velocity and acceleration are estimated from ``q_meas`` alone by a
  kinematic Luenberger observer (a triple integrator, the jerk unknown) in
  the "current estimator" form, so the estimate at ``t_k`` already uses the
  sample of ``t_k`` (no extra sample of delay)::

      x_hat_k  = x_bar_k + L (q_meas_k - x_bar_k[0])      x = [q, q', q'']
      x_bar_{k+1} = Phi x_hat_k,   Phi = [[1, h, h^2/2], [0, 1, h], [0, 0, 1]]

  with ``L`` placing the prediction error's three poles at
  ``z = exp(-w_o h)`` (bandwidth ``w_o`` [rad/s]).

Why this observer: it needs no motor or arm model (a motor-model observer
would attribute the arm's inertia and load, up to 4x the rotor's on joint 1,
to a wrong acceleration), it is linear and time-invariant (one discrete
LinearSystem), and with the repeated pole its one parameter ``w_o`` trades
noise for lag. What the bandwidth costs: quantization noise passes to the
velocity with a gain of order ``w_o`` and to the acceleration with ``w_o^2``
(:func:`observer_noise_gains`), while the estimate lags a changing
acceleration by about ``3 / w_o`` seconds (the phase the loop loses near its
crossover). The compensator gets ``[q_meas; q'_hat; q''_hat]``; the angle is
the count itself (unbiased, integer steps), not the filtered estimate.

The plant's back-emf keeps using the true velocity (the sensing stage only
feeds the controller).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    LinearSystem,
    MatrixGain,
    Multiplexer,
    TrajectorySource,
    WrapToSystem,
)
from pydrake.trajectories import PiecewisePolynomial

from drake_ff.errors import ConfigError
from drake_ff.systems.discrete_compensator import _injection

#: Default observer bandwidth w_o [rad/s].
OBSERVER_BANDWIDTH = 1000.0


def encoder_resolutions(motors, counts=None) -> np.ndarray:
    """Joint-angle steps 2 pi / (counts |G|) [rad] per joint.

    Args:
        motors: the motor set (its ``encoder_counts`` and ``gear_ratio``).
        counts: counts per motor revolution overriding the file's (one number
            for all joints), or None.
    """
    G = np.array(motors.column("gear_ratio"), dtype=float)
    c = np.array(motors.column("encoder_counts"), dtype=float)
    if counts is not None:
        if not counts > 0:
            raise ConfigError(
                f"encoder counts = {counts!r}; allowed: a number > 0 (lines x 4)"
            )
        c = np.full_like(G, float(counts))
    return 2.0 * np.pi / (c * G)


def observer_matrices(period: float, bandwidth: float) -> dict:
    """One joint's observer: ``{"Phi", "L", "A", "B", "C", "D"}``.

    ``A, B`` update the prediction ``x_bar`` from ``q_meas``; ``C, D`` give
    ``[q'_hat, q''_hat]`` (the LinearSystem form).
    """
    if not (period > 0 and bandwidth > 0):
        raise ConfigError(
            f"observer period = {period!r}, bandwidth = {bandwidth!r}; "
            "allowed: numbers > 0 [s], [rad/s]"
        )
    h = period
    Phi = np.array([[1.0, h, 0.5 * h * h], [0.0, 1.0, h], [0.0, 0.0, 1.0]])
    Co = np.array([[1.0, 0.0, 0.0]])
    Lp = _injection(Phi, Co, float(np.exp(-bandwidth * h)))  # predictor gain
    L = np.linalg.solve(Phi, Lp)
    M = np.eye(3) - L @ Co  # x_hat = M x_bar + L q_meas
    return {
        "Phi": Phi,
        "L": L,
        "A": Phi @ M,
        "B": Phi @ L,
        "C": M[1:],
        "D": L[1:],
    }


def observer_noise_gains(period: float, bandwidth: float, steps: int = 4000):
    """l1 norms of the observer's error responses (worst-case gains).

    With the true motion ``x_{k+1} = Phi x_k + r_k`` (the residual ``r_k`` is
    what the jerk does over one sample, ``|r_k| <= J [h^3/6, h^2/2, h]`` for a
    jerk bounded by ``J``) and ``q_meas = q + m``, the prediction error obeys
    ``e_{k+1} = A e_k + B m_k - r_k`` and the estimate error is
    ``C e_k + D m_k``. So ``|q'_hat - q'| <= max|m| meas_to_velocity +
    J jerk_to_velocity``, and likewise for the acceleration.

    Returns:
        ``{"meas_to_velocity" [1/s], "meas_to_acceleration" [1/s^2],
        "jerk_to_velocity" [s^2], "jerk_to_acceleration" [s]}`` (the jerk
        gains multiply ``J`` [rad/s^3]).
    """
    o = observer_matrices(period, bandwidth)
    h = period
    A, B, C, D = o["A"], o["B"], o["C"], o["D"]
    W = np.array([h**3 / 6.0, h**2 / 2.0, h])
    meas = np.abs(D[:, 0]).copy()  # the direct term at k = 0
    jerk = np.zeros(2)
    e_m = B[:, 0].copy()  # state response to a unit measurement error
    E_r = -np.eye(3)  # state responses to unit residuals, per component
    for _ in range(steps):
        meas += np.abs(C @ e_m)
        jerk += np.abs(C @ E_r) @ W
        e_m = A @ e_m
        E_r = A @ E_r
    return {
        "meas_to_velocity": float(meas[0]),
        "meas_to_acceleration": float(meas[1]),
        "jerk_to_velocity": float(jerk[0]),
        "jerk_to_acceleration": float(jerk[1]),
    }


def _add_counter(b: DiagramBuilder, resolution: np.ndarray, n: int, inputs):
    """Adds the count ``res round((q + noise) / res)``; returns its output port.

    From C++ blocks: ``x = q + noise`` (a MatrixGain on ``[q; q'; q''; noise]``),
    ``WrapToSystem`` into ``[-res/2, res/2)``, and ``x - wrap(x)``, which is
    the nearest multiple of ``res`` (halves rounded up).
    """
    eye, zero = np.eye(n), np.zeros((n, n))
    add = b.AddNamedSystem("shaft_angle", MatrixGain(np.hstack([eye, zero, zero, eye])))
    b.Connect(inputs, add.get_input_port())
    wrap = b.AddNamedSystem("count_remainder", WrapToSystem(n))
    for j in range(n):
        wrap.set_interval(j, -0.5 * float(resolution[j]), 0.5 * float(resolution[j]))
    b.Connect(add.get_output_port(), wrap.get_input_port())
    both = b.AddNamedSystem("count_inputs", Multiplexer([n, n]))
    b.Connect(add.get_output_port(), both.get_input_port(0))
    b.Connect(wrap.get_output_port(), both.get_input_port(1))
    count = b.AddNamedSystem("encoder_counts", MatrixGain(np.hstack([eye, -eye])))
    b.Connect(both.get_output_port(), count.get_input_port())
    return count.get_output_port()


class EncoderSensing(Diagram):
    """Encoders, noise and the observer: true state in, measured state out.

    .. pydrake_system::

        name: EncoderSensing
        input_ports:
        - true_state
        output_ports:
        - measured_state

    - ``true_state`` [rad, rad/s, rad/s^2]: the plant's ``[q; q'; q'']`` (3n);
      only ``q`` is used.
    - ``measured_state``: ``[q_meas; q'_hat; q''_hat]`` (3n), meaningful at the
      sample instants (a sampled controller reads it there).

    Args:
        resolution: joint-angle step per joint [rad] (:func:`encoder_resolutions`).
        period: sample period h [s].
        bandwidth: observer bandwidth w_o [rad/s].
        noise_std: per joint std of the angle noise [rad] (0 = none).
        seed: noise generator seed (numpy default_rng).
        duration: how long noise samples are needed for [s].
    """

    def __init__(
        self,
        resolution,
        period: float,
        *,
        bandwidth: float = OBSERVER_BANDWIDTH,
        noise_std=0.0,
        seed: int = 0,
        duration: float = 2.0,
    ):
        super().__init__()
        res = np.asarray(resolution, dtype=float).reshape(-1)
        n = res.size
        if not np.all(res > 0):
            raise ConfigError(f"encoder resolution = {res.tolist()}; allowed: > 0")
        std = np.broadcast_to(np.asarray(noise_std, dtype=float), (n,))
        if not np.all(std >= 0):
            raise ConfigError(f"angle noise std = {std.tolist()}; allowed: >= 0 [rad]")
        self.resolution, self.period, self.bandwidth = res, float(period), bandwidth
        o = observer_matrices(period, bandwidth)
        A = np.kron(np.eye(n), o["A"])
        B = np.kron(np.eye(n), o["B"])
        # Output [q'_hat (n); q''_hat (n)] stacked by quantity.
        C = np.zeros((2 * n, 3 * n))
        D = np.zeros((2 * n, n))
        for j in range(n):
            for r in range(2):
                C[r * n + j, 3 * j : 3 * j + 3] = o["C"][r]
                D[r * n + j, j] = o["D"][r, 0]
        self.observer = o
        b = DiagramBuilder()
        count = int(np.ceil(duration / period)) + 3
        rng = np.random.default_rng(seed)
        samples = rng.standard_normal((n, count)) * std[:, None]
        # Constant pieces centred on the sample instants: the value read at
        # t_k is sample k, away from any break.
        breaks = (np.arange(count) - 0.5) * period
        noise = b.AddNamedSystem(
            "angle_noise",
            TrajectorySource(PiecewisePolynomial.ZeroOrderHold(breaks, samples)),
        )
        mux = b.AddNamedSystem("encoder_inputs", Multiplexer([3 * n, n]))
        b.Connect(noise.get_output_port(), mux.get_input_port(1))
        b.ExportInput(mux.get_input_port(0), "true_state")
        counts = _add_counter(b, res, n, mux.get_output_port())
        obs = b.AddNamedSystem("observer", LinearSystem(A, B, C, D, period))
        b.Connect(counts, obs.get_input_port())
        out = b.AddNamedSystem("measured", Multiplexer([n, 2 * n]))
        b.Connect(counts, out.get_input_port(0))
        b.Connect(obs.get_output_port(), out.get_input_port(1))
        b.ExportOutput(out.get_output_port(), "measured_state")
        b.BuildInto(self)
        self.set_name("encoder_sensing")
        self._obs = obs
        self.num_joints = n

    def set_state(self, diagram_context, q0) -> None:
        """Starts the observer at rest at ``q0`` [rad] (its prediction x_bar)."""
        q0 = np.asarray(q0, dtype=float).reshape(-1)
        x = np.zeros(3 * self.num_joints)
        x[0::3] = q0
        self._obs.GetMyMutableContextFromRoot(diagram_context).SetDiscreteState(x)
