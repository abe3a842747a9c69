"""Shared test setup: a headless plot backend, seeds and cached fixtures."""

from __future__ import annotations

import matplotlib

# Tests must never open a window, and the backend has to be chosen before any
# module imports pyplot.
matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from drake_ff.design import design_all  # noqa: E402
from drake_ff.robots.motors import load_motors  # noqa: E402

#: Seed of numpy's global generator for every test (tests that need their own
#: streams build ``np.random.default_rng`` from a fixed seed instead).
SEED = 560


@pytest.fixture(autouse=True)
def _seed_numpy():
    np.random.seed(SEED)


@pytest.fixture(scope="session")
def motors():
    """The shipped motor set (models/puma560_motors.yaml)."""
    return load_motors()


@pytest.fixture(scope="session")
def default_design(motors):
    """The default p = 1 design of the shipped motors (read-only: do not mutate)."""
    return design_all(motors)


def make_toolbox_puma560():
    """Corke's toolbox Puma560, made comparable with models/puma560.urdf.

    Rotor inertia Jm = 0 and no friction (the URDF is the bare arm), plus the
    two documented changes of the URDF: link 1 m = 1 kg, I = (0.18, 0.35,
    0.18) kg m^2 and link 3 Izz = 0.020 kg m^2 (see the comments in
    models/puma560.urdf).
    """
    rtb = pytest.importorskip("roboticstoolbox")
    r = rtb.models.DH.Puma560().nofriction(coulomb=True, viscous=True)
    for link in r.links:
        link.Jm = 0.0
    r.links[0].m = 1.0
    r.links[0].I = np.diag([0.18, 0.35, 0.18])
    r.links[2].I = np.diag([0.066, 0.086, 0.020])
    return r


@pytest.fixture(scope="session")
def puma_toolbox():
    """The toolbox Puma560 of :func:`make_toolbox_puma560` (skips without it)."""
    return make_toolbox_puma560()
