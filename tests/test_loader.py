"""Random and malformed configuration documents: only the project's errors come out.

Three generators feed the loader: arbitrary nested plain data (what any YAML
document can be), the default configuration with one leaf replaced by an
arbitrary value or one key renamed (near misses, the common user mistake),
and arbitrary text through the YAML parser. Whatever comes in, the loader must
either return a validated LoopSpec or raise a DrakeFFError subclass: never a
TypeError, KeyError, OverflowError or the like, which the command line would
show as a traceback.
"""

from __future__ import annotations

import copy
import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drake_ff.config import LoopSpec, config_from_data, config_to_data
from drake_ff.errors import DrakeFFError
from drake_ff.loader import parse_yaml

SETTINGS = settings(
    max_examples=200,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.dates(),
)
keys = st.one_of(
    st.sampled_from(
        [
            "scenario",
            "motor_file",
            "trajectory",
            "design",
            "simulation",
            "amplitude",
            "period",
            "p",
            "outer_poles",
            "inner_poles",
            "b",
            "duration",
            "integrator",
            "accuracy",
            "max_step",
            "log_period",
            "initial_condition",
            "robustness",
            "sweep",
            # The loop specification's sections and tagged kinds.
            "robot",
            "plant",
            "model_file",
            "controller",
            "deviations",
            "mismatch",
            "payload",
            "sampling",
            "kind",
            "PaperCosine",
            "Waypoints",
            "CsvFile",
            "MinimumJerk",
            "ComputedTorque",
            "times",
            "positions",
            "path",
            "start",
            "goal",
            "move_time",
        ]
    ),
    st.text(max_size=10),
    st.integers(),
    st.none(),
)
documents = st.recursive(
    scalars,
    lambda children: st.one_of(
        st.lists(children, max_size=7), st.dictionaries(keys, children, max_size=6)
    ),
    max_leaves=30,
)


def _load(data):
    """config_from_data; returns the LoopSpec or the DrakeFFError raised."""
    try:
        cfg = config_from_data(data)
    except DrakeFFError as e:
        message = str(e)
        assert message and "\n" not in message, f"message not one line: {message!r}"
        return e
    assert isinstance(cfg, LoopSpec), f"loader returned {type(cfg).__name__}"
    return cfg


def _leaf_paths(node, prefix=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaf_paths(v, (*prefix, k))
    elif isinstance(node, list) and node:
        for i, v in enumerate(node):
            yield from _leaf_paths(v, (*prefix, i))
    else:
        yield prefix


DEFAULT = config_to_data(LoopSpec())
LEAVES = [p for p in _leaf_paths(DEFAULT) if p]
SECTIONS = [p for p in _leaf_paths(DEFAULT)] + [(k,) for k in DEFAULT]


@SETTINGS
@given(documents)
def test_random_documents_give_a_config_or_a_project_error(data):
    result = _load(data)
    if isinstance(result, LoopSpec):
        assert result.simulation.duration > 0, "an accepted config has duration > 0"
        assert math.isfinite(result.simulation.accuracy), "accepted accuracy finite"


def _with_leaf(document, path, value):
    """A deep copy of ``document`` with the leaf at ``path`` set to ``value``."""
    data = copy.deepcopy(document)
    node = data
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return data


@SETTINGS
@given(st.sampled_from(LEAVES), documents)
def test_default_with_one_leaf_replaced(path, value):
    result = _load(_with_leaf(DEFAULT, path, value))
    if isinstance(result, LoopSpec):
        assert len(result.trajectory.amplitude) == 6, "accepted amplitude has 6 entries"
        assert all(t > 0 for t in result.trajectory.period), "accepted periods > 0"


@SETTINGS
@given(st.sampled_from(sorted(DEFAULT)), st.text(min_size=1, max_size=12))
def test_default_with_one_key_renamed(key, new_key):
    data = copy.deepcopy(DEFAULT)
    data[new_key] = data.pop(key)
    result = _load(data)
    if new_key != key and new_key not in DEFAULT:
        assert isinstance(result, DrakeFFError), f"unknown key {new_key!r} accepted"
        assert repr(new_key)[1:-1] in str(result) or new_key in str(result), (
            f"message does not name the unknown key {new_key!r}: {result}"
        )


yaml_texts = st.one_of(
    st.text(max_size=200),
    st.text(
        alphabet=st.sampled_from(list("{}[]:,-?&*!|>'\"%@` \n\tab0.e+")), max_size=80
    ),
    st.builds(
        lambda a, b: f"simulation:\n  {a}: {b}\n",
        st.sampled_from(["duration", "accuracy", "integrator", "durration"]),
        st.text(
            alphabet=st.sampled_from(list("0123456789.e+-naif[]{}: ")), max_size=12
        ),
    ),
)


@SETTINGS
@given(yaml_texts)
def test_yaml_text_path(text):
    try:
        data = parse_yaml(text, source="fuzz")
    except DrakeFFError as e:
        assert "fuzz" in str(e), f"YAML error does not name its source: {e}"
        return
    _load(data)


def _load_motors(data):
    from drake_ff.robots.motors import MotorSet, motors_from_data

    try:
        result = motors_from_data(data)
    except DrakeFFError as e:
        assert str(e) and "\n" not in str(e), f"message not one line: {e!r}"
        return e
    assert isinstance(result, MotorSet), f"loader returned {type(result).__name__}"
    assert len(result) == 6, f"accepted motor set has {len(result)} joints"
    return result


def _motor_default():
    import yaml

    from drake_ff.robots import model_file

    MOTOR_FILE = "motors.yaml"

    return yaml.safe_load(model_file(MOTOR_FILE).read_text())


MOTOR_DEFAULT = _motor_default()
MOTOR_LEAVES = [p for p in _leaf_paths(MOTOR_DEFAULT) if p]


@SETTINGS
@given(documents)
def test_random_motor_documents(data):
    _load_motors(data)


@SETTINGS
@given(st.sampled_from(MOTOR_LEAVES), documents)
def test_motor_file_with_one_leaf_replaced(path, value):
    result = _load_motors(_with_leaf(MOTOR_DEFAULT, path, value))
    if isinstance(result, DrakeFFError):
        assert str(path[-1]) in str(result) or "joint" in str(result), (
            f"message names neither the field {path[-1]!r} nor a joint: {result}"
        )


@SETTINGS
@given(st.dictionaries(keys, scalars, min_size=1, max_size=3))
def test_motor_file_with_extra_top_level_keys(extra):
    data = copy.deepcopy(MOTOR_DEFAULT)
    data.update(extra)
    result = _load_motors(data)
    if "joints" not in extra:
        assert isinstance(result, DrakeFFError), f"extra keys {extra} accepted"
        assert "unknown key" in str(result), f"message does not say why: {result}"
