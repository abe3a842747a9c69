"""The one controller contract (drake_ff.systems.controller), for every kind.

Every controller system the factories build, for every controller spec and
controller-side deviation, has the same ports (sizes in joints n) and a
``set_initial_state``; the held start it gives is balanced: with the plant
at rest and a desired motion at rest, its voltage is the holding voltage.
"""

from __future__ import annotations

import numpy as np
import pytest

from drake_ff.config import config_from_data
from drake_ff.loader import parse_yaml
from drake_ff.sim.closed_loop import build_closed_loop, make_simulator

N = 6  # the shipped motor file's joints (tests may name it)

#: Controller specs and deviations, as a user writes them.
CASES = {
    "robust_feedforward": "controller: !RobustFeedforward {}\n",
    "robust_feedforward_p2": "controller: !RobustFeedforward {p: 2}\n",
    "feedforward_only": "controller: !FeedforwardOnly {}\n",
    "computed_torque": "controller: !ComputedTorque {}\n",
    "pd": "controller: !PD {}\n",
    "saturated": "deviations: {saturation: {enabled: true, limit_scale: 0.9}}\n",
    "sampled": "deviations: {sampling: {rate: 2000.0}}\n",
    "sensed": "deviations: {sensing: {acceleration_source: filtered_derivative}}\n",
    "computed_torque_sensed_saturated": (
        "controller: !ComputedTorque {}\n"
        "deviations: {saturation: {enabled: true},\n"
        "             sensing: {angle_noise_std: 1.0e-6}}\n"
    ),
    "pd_sampled": "controller: !PD {}\ndeviations: {sampling: {rate: 2000.0}}\n",
}
#: Kinds without an integrator on the error: they cannot hold gravity. (The
#: sampled PD can: until its first sample it outputs the held voltage.)
NO_INTEGRAL = {"feedforward_only", "pd"}
#: Start at rest away from 0, the move beginning later (no feedforward at t = 0).
START = (
    "trajectory: !MinimumJerk\n"
    "  {start: [0.2, -0.3, 0.1, 0.1, 0.2, 0.0], start_time: 0.3}\n"
)


@pytest.fixture(scope="module", params=list(CASES))
def loop(request):
    cfg = config_from_data(parse_yaml(START + CASES[request.param]))
    return request.param, build_closed_loop(cfg, with_load_torque=False)


def test_ports_and_initial_state_helper(loop):
    name, lp = loop
    c = lp.controller
    sizes = {"measured_state": 3 * N, "desired_state": 3 * N, "desired_jerk": N}
    for port, size in sizes.items():
        assert c.HasInputPort(port), f"{name}: no input {port}"
        assert c.GetInputPort(port).size() == size, (name, port)
    assert c.GetOutputPort("voltage").size() == N, name
    assert callable(getattr(c, "set_initial_state", None)), f"{name}: no helper"


def test_held_start_is_balanced(loop, motors):
    name, lp = loop
    sim = make_simulator(lp)
    ctx = sim.get_context()
    v = lp.controller.GetOutputPort("voltage").Eval(
        lp.controller.GetMyContextFromRoot(ctx)
    )
    i = lp.motors.GetOutputPort("current").Eval(lp.motors.GetMyContextFromRoot(ctx))
    R = np.array(motors.column("resistance"))
    if name in NO_INTEGRAL:
        # Nothing to set that could hold gravity on joint 2 (2.5 V needed).
        assert abs(v[1] - R[1] * i[1]) > 0.1, (name, v, R * i)
    else:
        np.testing.assert_allclose(v, R * i, atol=1e-9, err_msg=name)
