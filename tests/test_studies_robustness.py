"""Robustness knobs: each moves the result the expected way."""

import numpy as np
import pytest

from drake_ff.config import Deviations, load_config, replace
from drake_ff.config.legacy import new_key
from drake_ff.errors import ConfigError
from drake_ff.sim.closed_loop import (
    build_closed_loop,
    design_for,
    nominal_motors,
    simulate,
)
from drake_ff.studies.robustness import PAPER_BOUND, find_breakpoint, run_case
from drake_ff.systems import RobustFeedforwardCompensator
from drake_ff.systems.compensator_variant import CompensatorVariant


def with_robustness(cfg, **fields):
    """``cfg`` with deviations changed, named by their 0.1.0 robustness keys."""
    return replace(cfg, **{f"robustness.{k}": v for k, v in fields.items()})


@pytest.fixture(scope="module")
def cfg():
    return load_config()


@pytest.fixture(scope="module")
def nominal(cfg):
    return run_case(cfg)


@pytest.fixture(scope="module")
def cfg_010():
    """The 0.1.0 design (preset paper-rotor-only): slow outer poles, so that the
    sampler's and the estimator's lag show up in the error. With the robust
    default they do not raise it (500 Hz: 2.16e-5 rad vs 2.33e-5 continuous)."""
    return replace(load_config(), **{"controller.preset": "paper-rotor-only"})


@pytest.fixture(scope="module")
def nominal_010(cfg_010):
    return run_case(cfg_010)


def err(cfg, **fields):
    return run_case(with_robustness(cfg, **fields))


def test_defaults_leave_the_run_unchanged(cfg, nominal, default_run):
    assert Deviations().is_nominal(), "defaults must mean no deviation"
    loop = build_closed_loop(cfg)
    assert isinstance(loop.controller, RobustFeedforwardCompensator), loop.controller
    assert not loop.plant.HasBodyNamed("payload"), "no payload by default"
    assert loop.plant_motors == nominal_motors(cfg), "plant motors must be nominal"
    plain = default_run
    got = max(plain.summary()["max_abs_tracking_error"])
    assert got == pytest.approx(nominal.max_error, rel=1e-12), (got, nominal.max_error)


@pytest.mark.parametrize(
    "field, value",
    [
        ("resistance_scale", 0.0),
        ("payload_mass", -1.0),
        ("sample_rate", -5.0),
        ("acceleration_source", "kalman"),
        ("noise_rate", 0.0),
    ],
)
def test_bad_values_are_refused(cfg, field, value):
    with pytest.raises(ConfigError, match=new_key(f"robustness.{field}")):
        with_robustness(cfg, **{field: value})


@pytest.mark.parametrize(
    "fields",
    [
        {"payload_mass": 10.0},
        {"mass_scale": 2.0},
        {"resistance_scale": 1.5},
        {"rotor_inertia_scale": 1.5},
        {"coulomb_friction": True},
        {"sample_rate": 500.0, "_010": True},
        {"angle_noise_std": 1e-4},
        {
            "acceleration_source": "filtered_derivative",
            "estimator_bandwidth": 1000.0,
            "_010": True,
        },
    ],
    ids=lambda f: "-".join(f"{k}={v}" for k, v in f.items() if k != "_010"),
)
def test_each_knob_increases_the_error(cfg, nominal, cfg_010, nominal_010, fields):
    fields = dict(fields)
    if fields.pop("_010", False):
        cfg, nominal = cfg_010, nominal_010
    r = err(cfg, **fields)
    assert not r.diverged, f"{fields}: diverged"
    assert r.max_error > 1.2 * nominal.max_error, (
        f"{fields}: max error {r.max_error:.3g} not above "
        f"nominal {nominal.max_error:.3g}"
    )


def test_more_payload_more_error(cfg):
    e = [err(cfg, payload_mass=m).max_error for m in (0.0, 2.5, 10.0)]
    assert e[0] < e[1] < e[2], f"errors for 0, 2.5, 10 kg: {e}"
    # The 2.5 kg payload is within the paper's bound (measured ~1.7e-4).
    assert e[1] < PAPER_BOUND, e[1]


def test_slower_sampling_more_error(cfg_010, nominal_010):
    cfg, nominal = cfg_010, nominal_010
    e = [err(cfg, sample_rate=f).max_error for f in (20000.0, 1000.0, 500.0)]
    assert e[0] < e[1] < e[2], f"errors at 20 kHz, 1 kHz, 500 Hz: {e}"
    # At 20 kHz the sampled law is nearly the continuous one.
    assert abs(e[0] - nominal.max_error) < 0.1 * nominal.max_error, (
        e[0],
        nominal.max_error,
    )


def test_saturation_never_exceeds_the_limit_and_antiwindup_helps(cfg):
    limit = 0.5 * min(nominal_motors(cfg).column("voltage_limit"))
    saturated = with_robustness(cfg, voltage_saturation=True, voltage_limit_scale=0.5)
    for name in ("robust_feedforward", "computed_torque"):
        r = run_case(saturated, name)
        vmax = max(r.summary["max_abs_voltage"])
        assert vmax <= limit + 1e-9, f"{name}: |v| = {vmax} over {limit} V"
        assert vmax > 0.99 * limit, f"{name}: the limit should bind ({vmax} V)"
    with_aw = err(cfg, voltage_saturation=True, voltage_limit_scale=0.6)
    without = err(
        cfg,
        voltage_saturation=True,
        voltage_limit_scale=0.6,
        anti_windup_time_constant=1e3,
    )
    assert with_aw.max_error < 0.5 * without.max_error, (
        with_aw.max_error,
        without.max_error,
    )


def test_noise_is_seeded(cfg):
    # The claim is about the noise stream, not the run: 0.5 s of the paper
    # run (500 noisy samples) instead of 2 s.
    cfg = replace(cfg, **{"simulation.duration": 0.5})
    a = err(cfg, angle_noise_std=1e-4, noise_seed=3).max_error
    b = err(cfg, angle_noise_std=1e-4, noise_seed=3).max_error
    c = err(cfg, angle_noise_std=1e-4, noise_seed=4).max_error
    assert a == b, f"same seed, different results: {a} vs {b}"
    assert a != c, "different seeds should give different noise"


def test_split_compensator_equals_the_plain_one(cfg):
    design = design_for(cfg)
    c = replace(cfg, **{"simulation.log_period": 1e-3, "simulation.duration": 0.5})
    a = simulate(c, design=design)
    b = simulate(c, design=design, controller=CompensatorVariant(design))
    diff = float(np.max(np.abs(a.q - b.q)))
    assert diff < 1e-8, f"split form differs by {diff} rad"


def test_mismatch_reaches_the_plant_only(cfg):
    c = with_robustness(cfg, resistance_scale=1.3, payload_mass=2.5)
    loop = build_closed_loop(c)
    R_plant = loop.plant_motors.column("resistance")
    R_design = [d.motor.resistance for d in loop.design]
    np.testing.assert_allclose(np.array(R_plant), 1.3 * np.array(R_design), rtol=1e-12)
    assert loop.plant.HasBodyNamed("payload"), "payload body missing"


@pytest.mark.slow
def test_payload_breakpoint(cfg):
    r = find_breakpoint(cfg, "payload", bisections=3)
    assert r["last_passing"] is not None and r["last_passing"] >= 2.5, r
    assert r["first_failing"] is not None, "a large enough payload must break it"
