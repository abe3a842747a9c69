"""Sensing as the hardware gives it: a motor-shaft encoder and a state observer.

Per joint, at the sample instants ``t_k = k h`` (SI units, joint side):

- the encoder counts the motor shaft: the joint angle is known in steps of
  ``res = 2 pi / (counts |G|)`` [rad] (``counts`` = lines x 4 with
  quadrature, the motor file's ``encoder_counts``). Measurement noise (shaft
  vibration, edge jitter; seeded, Gaussian, one std per joint) is added to the
  true angle *before* the count, so every measured angle is an integer
  multiple of ``res``::

      q_meas_k = res * round((q(t_k) + n_k) / res)      (halves rounded up)

- velocity and acceleration are estimated from ``q_meas`` (and, for the
  motor-model observer below, the applied voltage); the kinematic one
  (``estimator="kinematic"``) is a Luenberger observer on a triple
  integrator (the jerk unknown) in the "current estimator" form, so the
  estimate at ``t_k`` already uses the sample of ``t_k`` (no extra sample of
  delay)::

      x_hat_k  = x_bar_k + L (q_meas_k - x_bar_k[0])      x = [q, q', q'']
      x_bar_{k+1} = Phi x_hat_k,   Phi = [[1, h, h^2/2], [0, 1, h], [0, 0, 1]]

  with ``L`` placing the prediction error's three poles at
  ``z = exp(-w_o h)`` (bandwidth ``w_o`` [rad/s]).

Why the kinematic observer: it needs no motor or arm model (a motor-model
observer must attribute the arm's inertia and load, up to 4x the rotor's on
joint 1, to a load state, with a lag), it is linear and time-invariant (one discrete
LinearSystem), and with the repeated pole its one parameter ``w_o`` trades
noise for lag. What the bandwidth costs: quantization noise passes to the
velocity with a gain of order ``w_o`` and to the acceleration with ``w_o^2``
(:func:`observer_noise_gains`), while the estimate lags a changing
acceleration by about ``3 / w_o`` seconds (the phase the loop loses near its
crossover). The compensator gets ``[q_meas; q'_hat; q''_hat]``; the angle is
the count itself (unbiased, integer steps), not the filtered estimate.

The motor-model observer (``estimator="model"``)
-----------------------------------------------
The kinematic observer differentiates counts: a fast observer passes one
count of angle noise to the voltage through the velocity and acceleration
estimates (gains of order ``w_o`` and ``w_o^2``) and so to the current, which
can exceed the motor's current limit on the realistic servo; a slow one lags
the trajectory's jerk and the discrete design's loop goes unstable. The
model observer predicts the motion from what drives it instead: per joint
the design's motor model (eq. 31 at the design inertia) plus a load state
``v_d`` [V] (the load torque's voltage equivalent, constant between
corrections), discretized with ZOH at the sample period, driven by the
voltage the motors get until the next sample (the compensator's
``next_voltage``: delayed and clipped as applied)::

    z = [q, q', q'', v_d],   z_hat_k = z_bar_k + L (q_meas_k - z_bar_k[0])
    z_bar_{k+1} = Phi z_hat_k + Gam (v_k - f_k)

``f_k`` is the compensator's friction feedforward inside ``v_k``: it is
there to cancel the plant's Coulomb friction, which the model does not
have, so the model sees the voltage without it (with it, each reversal of
a joint is a ``2 Tc`` step the load state must catch, which costs error and
current). Luenberger gains, not a steady-state Kalman filter: the load's
spectrum (gravity, the arm's inertia around the design's, friction residue,
a warm motor) is not known, so a Kalman filter's process covariance would be
one more guess; a pole set is one number whose cost is read directly (a
Kalman filter tuned over the load state's intensity did no better).
The poles: ``exp(-w_o h)``, except that a model mode already faster than
``w_o`` stays where it is (the wrist's electrical pole, -3000 1/s: moving it
would multiply the noise per count in the wrist's voltage many times
over).

What its bandwidth costs: noise rises with ``w_o`` (the current noise from
one count grows with the observer's bandwidth, less so with a slower
joint law), while a load change is tracked with a lag of order ``1 / w_o``:
the warm motor (R +30 % makes the model over-predict every acceleration),
the arm's inertia away from the design's and the start of the motion are
load changes, so the tracking error grows as ``w_o`` falls. Most of joint
1's peak current is the warm motor's shortfall against the model, not the
noise; the realistic servo's joint 1 law is slow enough to keep joint 1
within its current limit with this observer. Its bandwidth (600 rad/s) is
set by the certificate with the observer in the loop (every joint
box-stable; a slower observer leaves joint 1 outside its box;
drake_ff.studies.servo, "Joint 1's current"). The manual's servo page
(docs/servo.md) has the measured noise, errors and currents against the
bandwidth and the joint laws. The observer also needs the voltage, so a law
without a voltage output (none here) could not use it.

The plant's back-emf keeps using the true velocity (the sensing stage only
feeds the controller).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    LinearSystem,
    MatrixGain,
    Multiplexer,
    TrajectorySource,
    WrapToSystem,
)
from pydrake.trajectories import PiecewisePolynomial

from drake_ff.errors import ConfigError
from drake_ff.systems.block_names import FlatBlocks
from drake_ff.systems.discrete_law import _injection

#: Default observer bandwidth w_o [rad/s].
OBSERVER_BANDWIDTH = 1000.0
#: The estimators of theta' and theta'' (module docstring).
ESTIMATORS = ("kinematic", "model")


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


def model_observer_poles(model, period: float, bandwidth: float) -> np.ndarray:
    """The z-plane poles of the motor-model observer's prediction error.

    Four poles: each of the model's own modes faster than the bandwidth
    (``Re s < -w_o``: the wrist's electrical pole near -R/L = -3000 1/s) stays
    where it is, ``exp(s h)``; the others, and the load state's, go to
    ``exp(-w_o h)``. Slowing a fast mode would take an injection gain that
    amplifies the counts' noise by orders of magnitude (the manual's servo
    page, docs/servo.md, compares the two).
    """
    s_model = np.linalg.eigvals(model.A)
    z = [np.exp(s * period) for s in s_model if s.real < -bandwidth]
    z += [np.exp(-bandwidth * period)] * (4 - len(z))
    return np.asarray(z, dtype=complex)


def _place_output_injection(Phi, Co, z_poles) -> np.ndarray:
    """Column gain Lp with the eigenvalues of ``Phi - Lp Co`` at ``z_poles``."""
    from drake_ff.design import real_poly
    from drake_ff.systems.discrete_law import _ackermann

    n = Phi.shape[0]
    return _ackermann(Phi.T, Co.reshape(n, 1), real_poly(list(z_poles))).T


def _load_model(model, period: float):
    """The motor model with a load state, ZOH at ``period``: ``(Phi, Gam, Co)``.

    State ``[q, q', q'', v_d]`` (``v_d`` [V], the load's voltage equivalent,
    constant between corrections: it enters where the voltage does); ``Co``
    reads the angle.
    """
    from drake_ff.design import zoh_discretize

    ns = 4
    Ac = np.zeros((ns, ns))
    Ac[:3, :3] = model.A
    Ac[:3, 3:4] = model.B  # the disturbance enters where the voltage does
    Bc = np.zeros((ns, 1))
    Bc[:3] = model.B
    Phi, Gam = zoh_discretize(Ac, Bc, period)
    Co = np.zeros((1, ns))
    Co[0, 0] = 1.0
    return Phi, Gam, Co


def _current_form(Phi, Gam, Co, L) -> dict:
    """The current-form observer of gain ``L`` in the module's layout."""
    M = np.eye(Phi.shape[0]) - L @ Co  # z_hat = M z_bar + L q_meas
    return {
        "Phi": Phi,
        "Gam": Gam,
        "L": L,
        "A": Phi @ M,
        "B": np.hstack([Phi @ L, Gam]),
        "C": M[1:3],
        "D": np.hstack([L[1:3], np.zeros((2, 1))]),
    }


def model_observer_matrices(model, period: float, bandwidth: float) -> dict:
    """One joint's motor-model observer (module docstring), numpy arrays.

    Args:
        model: the joint's :class:`~drake_ff.design.MotorModel` (eq. 31, at
            the design inertia): ``q''' = -a1 q' - a2 q'' + b v``.
        period: sample period h [s].
        bandwidth: w_o [rad/s]: the prediction error's poles at
            ``exp(-w_o h)``, but for the model's faster modes
            (:func:`model_observer_poles`).

    Returns:
        ``{"Phi" (4 x 4), "Gam" (4 x 1), "L" (4 x 1), "A", "B" (4 x 2, on
        [q_meas, v_applied]), "C" (2 x 4), "D" (2 x 2)}``: the state is the
        prediction ``z_bar = [q, q', q'', v_d]`` (``v_d`` [V] the load's
        voltage equivalent); ``C, D`` give ``[q'_hat, q''_hat]``.
    """

    if not (period > 0 and bandwidth > 0):
        raise ConfigError(
            f"observer period = {period!r}, bandwidth = {bandwidth!r}; "
            "allowed: numbers > 0 [s], [rad/s]"
        )
    Phi, Gam, Co = _load_model(model, period)
    Lp = _place_output_injection(
        Phi, Co, model_observer_poles(model, period, bandwidth)
    )
    return _current_form(Phi, Gam, Co, np.linalg.solve(Phi, Lp))


def kalman_observer_matrices(
    model,
    period: float,
    *,
    input_noise: float,
    load_noise: float,
    measurement_noise: float,
) -> dict:
    """The motor-model observer with steady-state Kalman gains (same layout).

    The model and the state ``[q, q', q'', v_d]`` of
    :func:`model_observer_matrices`; the current-form gain is the
    steady-state Kalman filter's for white noise of variance
    ``input_noise`` [V^2] on the voltage (through the ZOH input column),
    ``load_noise`` [V^2] per sample on the load state's random walk and
    ``measurement_noise`` [rad^2] on the counted angle. A large
    ``input_noise`` is loop-transfer recovery at the plant input: the loop
    through the observer approaches the exact-state loop, at the price of
    more current noise per count (README "Real servo" and the manual's servo
    page have the measured trade-off).
    """
    import scipy.linalg as sla

    if not (period > 0 and input_noise >= 0 and load_noise > 0):
        raise ConfigError(
            f"Kalman observer period = {period!r}, input_noise = {input_noise!r}, "
            f"load_noise = {load_noise!r}; allowed: period > 0 [s], noises >= 0 "
            "and > 0 [V^2]"
        )
    if not measurement_noise > 0:
        raise ConfigError(
            f"Kalman observer measurement_noise = {measurement_noise!r}; "
            "allowed: > 0 [rad^2]"
        )
    Phi, Gam, Co = _load_model(model, period)
    ns = Phi.shape[0]
    G = np.zeros((ns, 2))
    G[:3, 0] = Gam[:3, 0]
    G[3, 1] = 1.0
    W = G @ np.diag([input_noise, load_noise]) @ G.T
    P = sla.solve_discrete_are(Phi.T, Co.T, W, np.array([[measurement_noise]]))
    L = P @ Co.T / float((Co @ P @ Co.T)[0, 0] + measurement_noise)  # current form
    return _current_form(Phi, Gam, Co, L)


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


def _add_counter(blocks, b: DiagramBuilder, resolution: np.ndarray, n: int, noise):
    """Adds the count ``res round((q + noise) / res)``; returns its output port.

    From C++ blocks: ``x = [q + noise; q'; q'']`` (an Adder of the true state
    and the noise source's ``[noise; 0; 0]``), ``WrapToSystem`` of the
    angles into ``[-res/2, res/2)`` (the rates pass unwrapped), and ``x -
    wrap(x)`` on the angles, which is the nearest multiple of ``res``
    (halves rounded up).
    """
    eye, zero = np.eye(n), np.zeros((n, n))
    add = blocks.add(b, "shaft_angle", Adder(2, 3 * n))
    blocks.take("true_state", add.get_input_port(0))
    b.Connect(noise, add.get_input_port(1))
    wrap = blocks.add(b, "count_remainder", WrapToSystem(3 * n))
    for j in range(n):
        wrap.set_interval(j, -0.5 * float(resolution[j]), 0.5 * float(resolution[j]))
    b.Connect(add.get_output_port(), wrap.get_input_port())
    both = blocks.add(b, "count_inputs", Multiplexer([3 * n, 3 * n]))
    b.Connect(add.get_output_port(), both.get_input_port(0))
    b.Connect(wrap.get_output_port(), both.get_input_port(1))
    count = blocks.add(
        b, "encoder_counts", MatrixGain(np.hstack([eye, zero, zero, -eye, zero, zero]))
    )
    b.Connect(both.get_output_port(), count.get_input_port())
    return count.get_output_port()


class EncoderSensingBlocks(FlatBlocks):
    """The blocks of an :class:`EncoderSensing` in a caller's builder.

    :func:`add_encoder_sensing` makes it from an EncoderSensing's parts (the
    sampled servo adds its sensing flat). Inputs ``true_state`` (and
    ``applied_voltage``, ``friction_voltage``), output ``measured_state``,
    the ``observer`` block by name; the EncoderSensing attributes callers
    read (``observer_law``, ``states_per_joint``, ``num_joints``,
    ``resolution``, ``period``, ``bandwidth``, ``estimator``, ``observer``,
    ``observer_per_joint``) and :meth:`set_state`.
    """

    def __init__(self, parts: dict):
        super().__init__("encoder_sensing")
        for key in _PUBLIC_PARTS:
            setattr(self, key, parts[key])
        self._obs = None

    def set_state(self, diagram_context, q0, voltage=None) -> None:
        """Starts the observer at rest at ``q0`` [rad] (its prediction z_bar).

        For the model estimator, ``voltage`` [V] (per joint, default 0) is the
        voltage applied at the start: at rest the load's voltage equivalent
        is then ``v_d = -voltage`` (what holds the arm, from the model's
        balance ``b (v + v_d) = 0``).
        """
        q0 = np.asarray(q0, dtype=float).reshape(-1)
        ns = self.states_per_joint
        x = np.zeros(ns * self.num_joints)
        x[0::ns] = q0
        if ns >= 4 and voltage is not None:
            x[3::ns] = -np.asarray(voltage, dtype=float).reshape(-1)
        self._obs.GetMyMutableContextFromRoot(diagram_context).SetDiscreteState(x)


#: The attributes an EncoderSensing and its flat blocks share.
_PUBLIC_PARTS = (
    "resolution",
    "period",
    "bandwidth",
    "estimator",
    "observer",
    "observer_per_joint",
    "observer_law",
    "states_per_joint",
    "num_joints",
)


def add_encoder_sensing(
    b: DiagramBuilder, parts: dict, *, direct: bool = False
) -> EncoderSensingBlocks:
    """Adds an EncoderSensing's blocks (its ``parts``) to ``b``; returns them.

    The observer's LinearSystem gives ``measured_state = [q_meas; q'_hat;
    q''_hat]`` itself (its output matrices carry the count through, ``C =
    [0; C_o]``, ``D = [I; D_o]``), so no Multiplexer joins the count and the
    estimates. The motor-model observer does so only with ``direct``: its
    input then includes the voltage, and the LinearSystem's feedthrough is
    port-wide, which closes an algebraic loop unless the voltage it reads
    is held (a one-sample delay: the sampled servo passes ``direct`` for d =
    1); without ``direct`` it outputs its state and a MatrixGain on ``[z_bar;
    q_meas]`` forms ``measured_state``. Same numbers either way: every
    output row adds the same products in the same order.
    """
    blocks = EncoderSensingBlocks(parts)
    n, period = parts["num_joints"], parts["period"]
    A, B, C, D = (parts["observer_law"][k] for k in "ABCD")
    ns, ni = parts["states_per_joint"], parts["inputs_per_joint"]
    noise = blocks.add(
        b,
        "angle_noise",
        TrajectorySource(
            PiecewisePolynomial.ZeroOrderHold(parts["noise_breaks"], parts["noise"])
        ),
    )
    counts = _add_counter(blocks, b, parts["resolution"], n, noise.get_output_port())
    nz = ns * n
    pass_count = np.hstack([np.eye(n), np.zeros((n, (ni - 1) * n))])

    def observer_inputs():
        # [q_meas; applied voltage (; its friction feedforward)]
        inputs = blocks.add(b, "observer_inputs", Multiplexer([n] * ni))
        b.Connect(counts, inputs.get_input_port(0))
        blocks.take("applied_voltage", inputs.get_input_port(1))
        if ni == 3:
            blocks.take("friction_voltage", inputs.get_input_port(2))
        return inputs.get_output_port()

    if ni == 1 or direct:
        obs_in = counts if ni == 1 else observer_inputs()
        obs = blocks.add(
            b,
            "observer",
            LinearSystem(
                A,
                B,
                np.vstack([np.zeros((n, nz)), C]),
                np.vstack([pass_count, D]),
                period,
            ),
        )
        b.Connect(obs_in, obs.get_input_port())
        measured = obs.get_output_port()
    else:
        # The state alone out of the LinearSystem (no feedthrough of the
        # voltage, which may depend on this sample's estimate for d = 0),
        # the measured state from a MatrixGain on [z_bar; q_meas].
        obs = blocks.add(
            b,
            "observer",
            LinearSystem(A, B, np.eye(nz), np.zeros((nz, ni * n)), period),
        )
        b.Connect(observer_inputs(), obs.get_input_port())
        est_in = blocks.add(b, "estimate_inputs", Multiplexer([nz, n]))
        b.Connect(obs.get_output_port(), est_in.get_input_port(0))
        b.Connect(counts, est_in.get_input_port(1))
        gain = np.vstack(
            [
                np.hstack([np.zeros((n, nz)), np.eye(n)]),
                np.hstack([C, D[:, :n]]),
            ]
        )
        est = blocks.add(b, "estimates", MatrixGain(gain))
        b.Connect(est_in.get_output_port(), est.get_input_port())
        measured = est.get_output_port()
    blocks.give("measured_state", measured)
    blocks._obs = obs
    return blocks


class EncoderSensing(Diagram):
    """Encoders, noise and the observer: true state in, measured state out.

    .. pydrake_system::

        name: EncoderSensing
        input_ports:
        - true_state
        - applied_voltage (model estimator only)
        - friction_voltage (model estimator with friction_input only)
        output_ports:
        - measured_state

    - ``true_state`` [rad, rad/s, rad/s^2]: the plant's ``[q; q'; q'']`` (3n);
      only ``q`` is used.
    - ``applied_voltage`` [V] (n), ``estimator="model"`` only: read at
      ``t_k``, the voltage the motors get on ``[t_k, t_{k+1})`` (the held,
      clipped, delayed one; :class:`~drake_ff.systems.sampled_servo.SampledServo`
      connects it).
    - ``friction_voltage`` [V] (n), with ``friction_input``: the friction
      feedforward inside ``applied_voltage``, which the model does not see.
    - ``measured_state``: ``[q_meas; q'_hat; q''_hat]`` (3n), meaningful at the
      sample instants (a sampled controller reads it there).

    The blocks are :func:`add_encoder_sensing`'s (the sampled servo adds the
    same blocks flat into its own builder, from this object's parts).

    Args:
        resolution: joint-angle step per joint [rad] (:func:`encoder_resolutions`).
        period: sample period h [s].
        bandwidth: observer bandwidth w_o [rad/s].
        noise_std: per joint std of the angle noise [rad] (0 = none).
        seed: noise generator seed (numpy default_rng).
        duration: how long noise samples are needed for [s].
        estimator: "kinematic" (triple integrator) or "model" (the motor
            model with the applied voltage and a load state).
        models: per joint :class:`~drake_ff.design.MotorModel` (the design's,
            ``[jd.model for jd in design]``), needed by "model".
        friction_input: "model" only: a ``friction_voltage`` input to take
            out of the applied voltage (the compensator's friction
            feedforward).
    """

    def __init__(self, resolution, period: float, **options):
        super().__init__()
        # The keyword arguments and their defaults are encoder_parts' (one
        # place), documented above.
        parts = encoder_parts(resolution, period, **options)
        #: What :func:`add_encoder_sensing` builds the blocks from.
        self.parts = parts
        for key in _PUBLIC_PARTS:
            setattr(self, key, parts[key])
        b = DiagramBuilder()
        blocks = add_encoder_sensing(b, parts)
        blocks.export_all(b)
        b.BuildInto(self)
        self.set_name("encoder_sensing")
        self._blocks = blocks
        self._obs = blocks._obs

    def set_state(self, diagram_context, q0, voltage=None) -> None:
        """Starts the observer at rest at ``q0`` [rad]
        (:meth:`EncoderSensingBlocks.set_state`)."""
        self._blocks.set_state(diagram_context, q0, voltage)


def encoder_parts(
    resolution,
    period: float,
    *,
    bandwidth: float = OBSERVER_BANDWIDTH,
    noise_std=0.0,
    seed: int = 0,
    duration: float = 2.0,
    estimator: str = "kinematic",
    models=None,
    friction_input: bool = False,
) -> dict:
    """The numbers of an :class:`EncoderSensing` (its arguments), checked.

    Returns a dict with the attributes of :data:`_PUBLIC_PARTS` and
    ``inputs_per_joint``, the noise samples ``noise`` (3n x K, the angle rows
    first, the rates' rows zero) and their ``noise_breaks`` [s].

    Raises:
        ConfigError: a resolution or noise std out of range, an unknown
            estimator, or "model" without one motor model per joint.
    """
    res = np.asarray(resolution, dtype=float).reshape(-1)
    n = res.size
    if not np.all(res > 0):
        raise ConfigError(f"encoder resolution = {res.tolist()}; allowed: > 0")
    std = np.broadcast_to(np.asarray(noise_std, dtype=float), (n,))
    if not np.all(std >= 0):
        raise ConfigError(f"angle noise std = {std.tolist()}; allowed: >= 0 [rad]")
    if estimator not in ESTIMATORS:
        raise ConfigError(
            f"estimator = {estimator!r}; allowed: {', '.join(ESTIMATORS)}"
        )
    if estimator == "model" and (models is None or len(models) != n):
        raise ConfigError(
            f"estimator = 'model' needs one motor model per joint ({n}); "
            f"got {None if models is None else len(models)}"
        )
    if estimator == "model":
        per_joint = [model_observer_matrices(m, period, bandwidth) for m in models]
    else:
        per_joint = [observer_matrices(period, bandwidth)] * n
    first, unchanged = per_joint[0], per_joint
    if friction_input and estimator == "model":
        # [q_meas, v, f]: the voltage less its friction feedforward part.
        per_joint = [
            o
            | {
                "B": np.hstack([o["B"], -o["B"][:, 1:2]]),
                "D": np.hstack([o["D"], np.zeros((2, 1))]),
            }
            for o in per_joint
        ]
    ns = per_joint[0]["A"].shape[0]  # states per joint: 3 or 4
    ni = per_joint[0]["B"].shape[1]  # inputs per joint: q (, v (, f))
    # Joint-major state; inputs stacked by quantity [q_meas (n); v (n)];
    # output [q'_hat (n); q''_hat (n)] stacked by quantity.
    A = np.zeros((ns * n, ns * n))
    B = np.zeros((ns * n, ni * n))
    C = np.zeros((2 * n, ns * n))
    D = np.zeros((2 * n, ni * n))
    for j, o in enumerate(per_joint):
        s = slice(ns * j, ns * j + ns)
        A[s, s] = o["A"]
        for c in range(ni):
            B[s, c * n + j] = o["B"][:, c]
            for r in range(2):
                D[r * n + j, c * n + j] = o["D"][r, c]
        for r in range(2):
            C[r * n + j, s] = o["C"][r]
    count = int(np.ceil(duration / period)) + 3
    rng = np.random.default_rng(seed)
    samples = rng.standard_normal((n, count)) * std[:, None]
    return {
        "resolution": res,
        "period": float(period),
        "bandwidth": bandwidth,
        "estimator": estimator,
        "observer": first,
        "observer_per_joint": unchanged,
        # The whole observer, numpy: z_bar' = A z_bar + B [q_meas; v],
        # [q'_hat; q''_hat] = C z_bar + D [q_meas; v].
        "observer_law": {"A": A, "B": B, "C": C, "D": D},
        "states_per_joint": ns,
        "inputs_per_joint": ni,
        "num_joints": n,
        # The angle rows, then zeros for the rates (the Adder's other input).
        "noise": np.vstack([samples, np.zeros((2 * n, count))]),
        # Constant pieces centred on the sample instants: the value read at
        # t_k is sample k, away from any break.
        "noise_breaks": (np.arange(count) - 0.5) * period,
    }
