"""Tests of drake_ff.design: pole placement verified by independent maths.

Every design is checked against the requested poles through the
characteristic polynomials of matrices built here (not by the module), by
eigenvalues where the poles are distinct, and against python-control's
``acker`` / ``place``.

The randomized property test: for random stable pole sets (real, complex
pairs, repeated) and p in {1, 2}, either the design's closed loops have
exactly the requested characteristic polynomials (by determinants at test
points) or a DesignError naming the joint is raised.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

from drake_ff import design as D
from drake_ff import design as dm
from drake_ff.errors import DesignError

N_SEEDS = 3
KINDS = ("real", "complex", "repeated", "mixed")
MAGNITUDES = (10.0, 500.0)  # [rad/s], the range random poles are drawn from
# Coefficient match of the characteristic polynomials (scaled_mismatch).
POLY_RTOL = 1e-9
# Eigenvalues of the closed-loop matrices against distinct requested poles: the
# poles are at least 15 % apart, so each one is well conditioned (measured
# worst 6e-13 over 960 random sets).
EIG_RTOL = 1e-9
# python-control cross-checks (measured worst: acker 1e-12, place 6e-9).
CROSS_RTOL = 1e-6


def _magnitude(rng) -> float:
    return float(np.exp(rng.uniform(*np.log(MAGNITUDES))))


def _complex_pole(rng) -> complex:
    # Angles up to 75 degrees from the negative real axis: damping >= 0.26.
    r, theta = _magnitude(rng), rng.uniform(0.1, 1.3)
    return complex(-r * np.cos(theta), r * np.sin(theta))


def random_poles(rng, count: int, kind: str) -> np.ndarray:
    """A random stable pole set with magnitudes in MAGNITUDES.

    ``real``/``complex`` sets are distinct (15 % apart); ``repeated`` is one
    real pole ``count`` times; ``mixed`` is a complex pair and a real pole of
    multiplicity ``count - 2``.
    """
    if kind == "repeated":
        return np.full(count, -_magnitude(rng), dtype=complex)
    if kind == "mixed":
        z = _complex_pole(rng)
        return np.array([z, np.conj(z)] + [-_magnitude(rng)] * (count - 2))
    while True:
        if kind == "real":
            p = np.array([-_magnitude(rng) for _ in range(count)], dtype=complex)
        else:
            pairs = [_complex_pole(rng) for _ in range(count // 2)]
            p = np.array(
                [z for c in pairs for z in (c, np.conj(c))]
                + [-_magnitude(rng)] * (count % 2)
            )
        gaps = np.abs(p[:, None] - p[None, :]) / np.abs(p)[:, None]
        np.fill_diagonal(gaps, np.inf)
        if gaps.min() > 0.15:
            return p


def case_rng(seed: int, joint: int, p: int, kind: str):
    return np.random.default_rng([seed, joint, p, KINDS.index(kind)])


def lambda_psi(d):
    """(Lambda, psi) written out from eqs. (12)-(22), independently of design.py.

    ``Z = [Y_1, ..., Y_p, z]`` with ``Y_1 = y'``, ``Y_k' = Y_(k+1)`` and
    ``Y_p' = b1 Y_p + ... + bp Y_1 + c z``, ``c = [1, 0, 0]`` (the angle
    error), ``z' = (A - B K) z + B k0 s``.
    """
    a1, a2, b = d.model.a1, d.model.a2, d.model.b
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, -a1, -a2]])
    B = np.array([[0.0], [0.0], [b]])
    p = d.p
    n = p + 3
    Lam = np.zeros((n, n))
    for k in range(p - 1):
        Lam[k, k + 1] = 1.0
    for j in range(1, p + 1):
        Lam[p - 1, p - j] += d.b_coeffs[j - 1]
    Lam[p - 1, p] = 1.0
    Lam[p:, p:] = A - B @ d.K.reshape(1, 3)
    psi = np.zeros((n, 1))
    psi[p:, 0] = B[:, 0] * d.k0
    return A, B, Lam, psi


def balanced_gain(method, A, B, poles) -> np.ndarray:
    """``method(A, B, poles)`` (acker/place) computed in balanced coordinates.

    The outer pair mixes an integral of radians with rad/s^2 and ``psi`` is of
    order 1e6, so python-control's rank test refuses the raw matrices. In the
    coordinates ``x_s = T x``, ``T = diag(w^-k)``, the gain is ``K_s = K T^-1``;
    mapping back with ``K = K_s T`` gives the same gain, so the check is exact.
    """
    n = A.shape[0]
    w = max(1.0, np.max(np.abs(np.linalg.eigvals(A))), np.max(np.abs(poles)))
    T = np.diag(w ** -np.arange(n, dtype=float))
    Tinv = np.diag(w ** np.arange(n, dtype=float))
    Bs = T @ B
    scale = np.max(np.abs(Bs))
    Ks = np.asarray(method(T @ A @ Tinv, Bs / scale, poles)) / scale
    return (Ks @ T).ravel()


def match_error(eigs, poles) -> float:
    """Largest relative distance after pairing eigenvalues with requested poles."""
    cost = np.abs(np.asarray(eigs)[:, None] - np.asarray(poles)[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(np.max(cost[rows, cols] / np.abs(np.asarray(poles)[cols])))


def rel_err(x, ref) -> float:
    x, ref = np.asarray(x, dtype=float), np.asarray(ref, dtype=float)
    return float(np.max(np.abs(x - ref) / np.abs(ref)))


# --- random pole sets ---------------------------------------------------------


@pytest.mark.parametrize("seed", range(N_SEEDS))
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("p", (1, 2))
@pytest.mark.parametrize("joint", range(6))
def test_random_pole_sets(motors, joint, p, kind, seed):
    rng = case_rng(seed, joint, p, kind)
    inner = random_poles(rng, 3, "real" if kind == "mixed" else kind)
    outer = random_poles(rng, p + 3, kind)
    d = D.design_joint(motors[joint], outer_poles=outer, inner_poles=inner, p=p)
    A, B, Lam, psi = lambda_psi(d)
    inner_cl = A - B @ d.K.reshape(1, 3)
    outer_cl = Lam - psi @ d.mu.reshape(1, -1)
    case = f"joint {joint + 1}, p={p}, {kind}, seed {seed}"

    err_in = D.scaled_mismatch(D.charpoly(inner_cl), D.real_poly(inner))
    err_out = D.scaled_mismatch(D.charpoly(outer_cl), D.real_poly(outer))
    assert err_in <= POLY_RTOL, f"{case}: inner charpoly mismatch {err_in:.3g}"
    assert err_out <= POLY_RTOL, f"{case}: outer charpoly mismatch {err_out:.3g}"

    if kind in ("real", "complex"):
        e_in = match_error(np.linalg.eigvals(inner_cl), inner)
        e_out = match_error(np.linalg.eigvals(outer_cl), outer)
        assert e_in <= EIG_RTOL, f"{case}: inner eigenvalues off by {e_in:.3g}"
        assert e_out <= EIG_RTOL, f"{case}: outer eigenvalues off by {e_out:.3g}"

    # python-control's Ackermann formula handles repeated poles too.
    K_ack = balanced_gain(control.acker, A, B, inner)
    mu_ack = balanced_gain(control.acker, Lam, psi, outer)
    assert rel_err(d.K, K_ack) <= CROSS_RTOL, f"{case}: K {d.K} vs acker {K_ack}"
    assert rel_err(d.mu, mu_ack) <= CROSS_RTOL, f"{case}: mu {d.mu} vs acker {mu_ack}"
    if kind in ("real", "complex"):
        K_pl = balanced_gain(control.place, A, B, inner)
        mu_pl = balanced_gain(control.place, Lam, psi, outer)
        assert rel_err(d.K, K_pl) <= CROSS_RTOL, f"{case}: K {d.K} vs place {K_pl}"
        assert rel_err(d.mu, mu_pl) <= CROSS_RTOL, f"{case}: mu vs place {mu_pl}"

    assert d.k0 == d.K[0], f"{case}: k0 = {d.k0} is not K1 = {d.K[0]}"
    # Unit DC gain from v to theta: G(0) = -c (A - B K)^-1 B k0.
    dc = float((-np.linalg.solve(inner_cl, B) * d.k0)[0, 0])
    assert abs(dc - 1.0) <= 1e-12, f"{case}: inner DC gain {dc!r}, expected 1"


@pytest.mark.parametrize("p", (1, 2))
@pytest.mark.parametrize("joint", range(6))
def test_disturbance_model_coefficients(motors, joint, p):
    """Nonzero b1..bp (eq. 14) still give exactly the requested poles."""
    rng = np.random.default_rng([7, joint, p])
    inner = random_poles(rng, 3, "real")
    outer = random_poles(rng, p + 3, "complex")
    b = rng.uniform(-50.0, 50.0, p) * np.array([1.0, 100.0])[:p]
    d = D.design_joint(
        motors[joint], outer_poles=outer, inner_poles=inner, p=p, b_coeffs=b
    )
    A, B, Lam, psi = lambda_psi(d)
    # The open-loop Lambda must carry beta(s) = s^p - b1 s^(p-1) - ... - bp.
    open_poly = D.charpoly(Lam)
    expected = np.polymul(np.concatenate([[1.0], -b]), D.charpoly(A - B @ d.K[None]))
    err_open = D.scaled_mismatch(open_poly, expected)
    assert err_open <= POLY_RTOL, f"joint {joint + 1}: Lambda charpoly off {err_open}"
    err = D.scaled_mismatch(D.charpoly(Lam - psi @ d.mu[None]), D.real_poly(outer))
    assert err <= POLY_RTOL, f"joint {joint + 1}, p={p}, b={b}: mismatch {err:.3g}"
    mu_ack = balanced_gain(control.acker, Lam, psi, outer)
    assert rel_err(d.mu, mu_ack) <= CROSS_RTOL, f"mu {d.mu} vs acker {mu_ack}"


# --- the property of the design -----------------------------------------------


@pytest.mark.parametrize("p", (1, 2))
@pytest.mark.parametrize("joint", range(6))
def test_total_gain_independent_of_inner_poles(motors, joint, p):
    rng = np.random.default_rng([11, joint, p])
    outer = random_poles(rng, p + 3, "complex")
    d1 = D.design_joint(
        motors[joint], outer_poles=outer, inner_poles=random_poles(rng, 3, "real"), p=p
    )
    d2 = D.design_joint(
        motors[joint],
        outer_poles=outer,
        inner_poles=random_poles(rng, 3, "complex"),
        p=p,
    )
    assert rel_err(d1.K, d2.K) > 1e-3, "the two inner pole sets should differ"
    e_state = rel_err(d1.total_state_gain, d2.total_state_gain)
    e_y = rel_err(d1.k0 * d1.mu_y, d2.k0 * d2.mu_y)
    assert e_state <= 1e-9, f"joint {joint + 1}: K + k0 mu_z differs by {e_state:.3g}"
    assert e_y <= 1e-9, f"joint {joint + 1}: k0 mu_y differs by {e_y:.3g}"
    # The total gain written out by hand: K + k0 mu_z is the whole controller's
    # gain on x - x_d; check it against its definition.
    total = d1.K + d1.k0 * d1.mu[p:]
    assert rel_err(d1.total_state_gain, total) <= 1e-15, "total_state_gain formula"


# --- Table 2's invariant ------------------------------------------------------


@pytest.mark.parametrize("kind", ("real", "complex", "repeated"))
@pytest.mark.parametrize("joint", range(6))
def test_table2_invariant(motors, joint, kind):
    """With k0 = K1 and p = 1: sum(-1/p_i) over the outer poles = (1 + mu2)/mu1.

    P(s) = s^4 + ... + (b K1 + g mu2) s + g mu1 with g = b k0 = b K1, so the
    coefficient of s is g (1 + mu2) and the constant g mu1; the sum of the
    reciprocal roots is minus their ratio. For real negative poles -1/p_i =
    1/|p_i| (the paper's form); complex pairs contribute |Re p|/|p|^2 each.
    """
    rng = np.random.default_rng([13, joint, KINDS.index(kind)])
    outer = random_poles(rng, 4, kind)
    d = D.design_joint(
        motors[joint], outer_poles=outer, inner_poles=random_poles(rng, 3, "real")
    )
    mu1, mu2 = d.mu[0], d.mu[1]
    lhs = float(np.real(np.sum(-1.0 / outer)))
    assert abs(lhs - (1 + mu2) / mu1) <= 1e-9 * lhs, (
        f"joint {joint + 1}: sum(-1/p) = {lhs!r} vs (1 + mu2)/mu1 = {(1 + mu2) / mu1!r}"
    )
    if kind != "complex":
        harmonic = float(np.sum(1.0 / np.abs(outer)))
        assert abs(harmonic - (1 + mu2) / mu1) <= 1e-9 * harmonic, "sum 1/|p|"
    # gains_from_table recovers the poles the gains imply: the requested ones.
    t = D.gains_from_table(motors[joint], d.K, d.mu)
    assert t.k0 == d.K[0], "gains_from_table must take k0 = K1"
    err = D.scaled_mismatch(D.real_poly(t.outer_poles), D.real_poly(outer))
    assert err <= 1e-9, f"joint {joint + 1}: gains_from_table poles off by {err:.3g}"
    tab = float(np.real(np.sum(-1.0 / t.outer_poles)))
    assert abs(tab - (1 + t.mu[1]) / t.mu[0]) <= 1e-8 * tab, "invariant on table gains"


def test_default_design_is_verified(default_design):
    """The default design: six joints, p = 1, outer poles left of the inner ones."""
    assert len(default_design) == 6, f"{len(default_design)} joints"
    for d in default_design:
        assert d.p == 1 and d.mu.shape == (4,), f"{d.name}: mu shape {d.mu.shape}"
        assert d.outer_mismatch <= POLY_RTOL, f"{d.name}: {d.outer_mismatch}"
        assert d.inner_mismatch <= POLY_RTOL, f"{d.name}: {d.inner_mismatch}"
        assert np.max(np.abs(d.inner_poles)) < np.min(np.abs(d.outer_poles)), (
            f"{d.name}: inner poles {d.inner_poles} not right of {d.outer_poles}"
        )
        assert D.is_stable(d.outer_poles) and D.is_stable(d.inner_poles), d.name


# --- bad inputs ---------------------------------------------------------------

GOOD_OUTER = [-100.0, -120.0, -150.0, -180.0]
GOOD_INNER = [-40.0, -50.0, -60.0]


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        (dict(outer_poles=[5.0, -120.0, -150.0, -180.0]), r"pole \[5\].*left half"),
        (dict(inner_poles=[-40.0, 3.0, -60.0]), r"inner_poles: pole \[3\]"),
        (
            dict(outer_poles=[-100.0, -120.0, 10j, -10j]),
            r"pole \[0\+10j\].*real part < 0",
        ),
        (
            dict(outer_poles=[-100.0 + 5j, -120.0, -150.0, -180.0]),
            r"-100\+5j.*no conjugate partner",
        ),
        (dict(outer_poles=[-100.0, -120.0, -150.0]), r"3 poles given.*exactly 4"),
        (dict(outer_poles=[-100.0, -120.0, -150.0], p=2), r"exactly 5"),
        (dict(inner_poles=[-40.0, -50.0]), r"inner_poles: 2 poles.*exactly 3"),
        (dict(outer_poles=[-100.0, np.nan, -150.0, -180.0]), r"not all finite"),
        (dict(p=3), r"p = 3; allowed: 1 or 2"),
        (dict(b_coeffs=[1.0, 2.0]), r"b_coeffs = \[1\.0, 2\.0\].*1 finite"),
        (dict(b_coeffs=[np.inf]), r"b_coeffs.*finite"),
        (dict(inner_poles=[0.0, -50.0, -60.0]), r"pole \[0\].*left half"),
    ],
)
def test_bad_inputs_raise_design_error(motors, kwargs, pattern):
    args = dict(outer_poles=GOOD_OUTER, inner_poles=GOOD_INNER, p=1) | kwargs
    with pytest.raises(DesignError, match=pattern) as info:
        D.design_joint(motors[1], **args)
    assert "joint 'joint2'" in str(info.value), f"no joint named: {info.value}"


def test_uncontrollable_pair_is_detected(motors):
    """An inner pole at 0 makes K1 = k0 = 0: psi = 0 and the pair is not
    controllable. check_poles refuses such a pole first; the PBH test behind
    the design's second guard must say so too."""
    model = D.MotorModel.from_parameters(motors[0])
    alpha = D.real_poly([0.0, -50.0, -60.0])
    K = np.array(
        [
            alpha[3] / model.b,
            (alpha[2] - model.a1) / model.b,
            (alpha[1] - model.a2) / model.b,
        ]
    )
    assert K[0] == 0.0, f"K1 = {K[0]} should be 0 for an inner pole at 0"
    Lam, psi = D.augmented_pair(model, K, K[0], np.zeros(1))
    assert not D.is_controllable(Lam, psi), "k0 = 0 must be uncontrollable"
    d = D.design_joint(motors[0], outer_poles=GOOD_OUTER, inner_poles=GOOD_INNER)
    Lam, psi = D.augmented_pair(model, d.K, d.k0, np.zeros(1))
    assert D.is_controllable(Lam, psi), "a regular design must be controllable"


def test_design_all_checks_joint_count(motors):
    with pytest.raises(DesignError, match=r"outer_poles: 2 joint entries.*exactly 6"):
        D.design_all(motors, outer_poles=[GOOD_OUTER, GOOD_OUTER])
    with pytest.raises(DesignError, match=r"joint 'joint1': outer_poles: 5 poles"):
        D.design_all(motors, p=1, outer_poles=[GOOD_OUTER + [-200.0]] * 6)


def _pole_set(draw, count: int) -> list[complex]:
    """``count`` stable poles: real, complex pairs and repeats, mixed."""
    poles: list[complex] = []
    mags = st.floats(min_value=5.0, max_value=2000.0)
    while len(poles) < count:
        kind = draw(st.sampled_from(["real", "pair", "repeat"]))
        if kind == "pair" and count - len(poles) >= 2:
            r = draw(mags)
            angle = draw(st.floats(min_value=0.05, max_value=1.4))
            z = complex(-r * np.cos(angle), r * np.sin(angle))
            poles += [z, z.conjugate()]
        elif kind == "repeat" and poles:
            poles.append(poles[-1] if poles[-1].imag == 0 else complex(-draw(mags)))
        else:
            poles.append(complex(-draw(mags)))
    return poles


@st.composite
def requests(draw):
    p = draw(st.sampled_from([1, 2]))
    return p, _pole_set(draw, p + 3), _pole_set(draw, 3), draw(st.integers(0, 5))


def _det_matches(M, poles, rtol: float) -> float:
    """Largest relative gap between det(sI - M) and prod(s - poles) on a circle."""
    w = float(np.exp(np.mean(np.log(np.abs(poles)))))
    n = M.shape[0]
    worst = 0.0
    for theta in np.linspace(0.3, 2.8, 5):
        s = 1.7 * w * np.exp(1j * theta)
        det = np.linalg.det(s * np.eye(n) - M)
        ref = np.prod(s - np.asarray(poles))
        worst = max(worst, abs(det - ref) / abs(ref))
    return worst


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(requests())
def test_random_stable_designs_have_the_requested_polynomials(motors, request):
    p, outer, inner, joint = request
    motor = motors[joint]
    try:
        d = dm.design_joint(motor, outer_poles=outer, inner_poles=inner, p=p)
    except DesignError as e:
        # Refusing is allowed (badly conditioned sets); a wrong design is not.
        assert "joint" in str(e), f"refusal does not name the joint: {e}"
        return
    inner_cl = d.model.A - d.model.B @ d.K.reshape(1, 3)
    gap_inner = _det_matches(inner_cl, inner, 1e-6)
    gap_outer = _det_matches(dm.outer_closed_loop(d), outer, 1e-6)
    assert gap_inner < 1e-6, f"inner polynomial off by {gap_inner:.2e}: {inner}"
    assert gap_outer < 1e-6, f"outer polynomial off by {gap_outer:.2e}: {outer}, p={p}"
    assert d.k0 == pytest.approx(d.K[0]), "k0 must equal K1 (unit DC gain)"
