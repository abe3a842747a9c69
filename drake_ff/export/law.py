"""A discrete-time control law as data: named vectors, constants and two programs.

The exporter does not translate Drake systems into C by guessing; it writes
out a :class:`DiscreteLaw`, a small straight-line program that a binding
(:mod:`drake_ff.export.bindings`) builds from a Drake controller's own
matrices, with the operations in the order that controller evaluates them.
The same law is then

- run here in plain Python floats (:meth:`DiscreteLaw.step`), one operation
  at a time, as the reference the C code is checked against;
- emitted as C99 (:mod:`drake_ff.export.emit_c`), operation by operation,
  in the same order;
- written as JSON (:meth:`DiscreteLaw.to_json`) for other languages.

Exactness. IEEE 754 double arithmetic is deterministic when the same
operations are done in the same order (round to nearest, no fused
multiply-add, no reassociation). Every operation here fixes its order:

- :class:`Affine` ``out = M1 @ concat(v...) + M2 @ concat(w...) + ...``
  forms each product row by row, summing ``M[i, j] * v[j]`` over ``j`` left
  to right, then adds the products' results left to right. Terms with
  ``M[i, j] == 0`` are left out (adding an exact zero product changes no
  bit of a finite sum) and ``M[i, j] == 1`` is not multiplied (exact). This
  is the order of Eigen's column-major matrix-vector product, which Drake's
  LinearSystem, AffineSystem and MatrixGain use, and of ``f0 + A x + B u``
  in Drake's AffineSystem (the products formed separately, then added).
- elementwise operations (add, subtract, multiply, divide, clip, tanh) are
  single IEEE operations (``tanh`` is the C library's, as in numpy and
  Drake on the same machine).

State updates are explicit :class:`Assign` operations, so a program reads
the previous sample's state until it assigns the new one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from drake_ff.errors import ConfigError

#: Version of the controller.json layout written by :meth:`DiscreteLaw.to_json`.
SCHEMA_VERSION = 1


@dataclass
class Const:
    """A named constant: a scalar, a vector or a matrix.

    Args:
        name: C identifier (upper case by convention; prefixed when emitted).
        value: the numbers (float, 1-D or 2-D array).
        doc: what it is, with its unit.
        source: where it comes from (design, motor file, configuration).
    """

    name: str
    value: object
    doc: str
    source: str

    def array(self) -> np.ndarray:
        return np.asarray(self.value, dtype=float)


@dataclass
class Vector:
    """A named vector signal (input, state, temporary or output)."""

    name: str
    size: int
    doc: str


@dataclass
class Affine:
    """``out = sum_k M_k @ concat(inputs_k)``, each product row by row.

    Args:
        out: the vector written.
        terms: ``[(matrix_const_name, [vector names]), ...]``; each matrix
            has as many columns as its vectors together.
    """

    out: str
    terms: list


@dataclass
class Elementwise:
    """``out[i] = f(a[i], b[i])`` for one IEEE operation.

    ``op`` is one of ``add``, ``sub``, ``mul``, ``div`` (``a op b``),
    ``clip`` (``a`` limited to ``[-b, b]``: ``b`` a const of limits > 0),
    ``tanh`` (``tanh(a / b)``), ``max0`` (``max(a, 0)``), ``min0``
    (``min(a, 0)``) and ``copy`` (``a``). ``a`` and ``b`` name
    vectors or constants of the same size.
    """

    out: str
    op: str
    a: str
    b: str | None = None


@dataclass
class Assign:
    """``state = value`` (a state takes its new value)."""

    state: str
    value: str


OPS = ("add", "sub", "mul", "div", "clip", "tanh", "max0", "min0", "copy")


@dataclass
class Program:
    """Inputs, temporaries and outputs of one function, and its operations."""

    inputs: list[Vector]
    temporaries: list[Vector]
    outputs: list[Vector]
    ops: list


@dataclass
class DiscreteLaw:
    """A sampled controller: state, constants, ``init`` and ``step`` programs.

    ``init(q0, v_hold)`` sets every state for the held start: the arm at rest
    at the joint angles ``q0`` [rad] with the desired trajectory at rest at
    zero, the law outputting ``v_hold`` [V]. ``step(measured, desired)`` is
    one sample: it reads the measurement and the desired trajectory at
    sample ``k`` and returns the voltage to apply from ``k`` until ``k + 1``.

    Args:
        n: number of joints.
        sample_period: h [s].
        states: the state vectors (the C struct's members).
        consts: every number the programs use.
        init: the init program (inputs ``q0``, ``v_hold``).
        step: the step program (inputs ``measured``, ``desired``; output
            ``voltage``).
        description: what the law is, for the generated header.
        facts: parameters that are not used by the arithmetic but that a
            user needs (joint names, encoder resolution, limits), by name.
    """

    n: int
    sample_period: float
    states: list[Vector]
    consts: list[Const]
    init: Program
    step: Program
    description: str = ""
    facts: dict = field(default_factory=dict)

    def __post_init__(self):
        self.validate()

    # --- Look-ups ----------------------------------------------------------

    def const(self, name: str) -> Const:
        for c in self.consts:
            if c.name == name:
                return c
        raise KeyError(name)

    def _sizes(self, program: Program) -> dict:
        sizes = {v.name: v.size for v in self.states}
        for v in program.inputs + program.temporaries + program.outputs:
            sizes[v.name] = v.size
        return sizes

    def validate(self) -> None:
        """Checks every name, size and operation; raises ConfigError."""
        if not (self.sample_period > 0 and math.isfinite(self.sample_period)):
            raise ConfigError(
                f"sample_period = {self.sample_period!r}; allowed: a finite "
                "number > 0 [s] (a continuous-time law cannot be exported)"
            )
        names = [c.name for c in self.consts]
        if len(set(names)) != len(names):
            raise ConfigError(f"duplicate constant names in {names}")
        consts = {c.name: c.array() for c in self.consts}
        for c in self.consts:
            if not np.all(np.isfinite(consts[c.name])):
                raise ConfigError(f"constant {c.name} has non-finite entries")
        for program in (self.init, self.step):
            sizes = self._sizes(program)

            def size(name, sizes=sizes):
                if name in sizes:
                    return sizes[name]
                if name in consts and consts[name].ndim == 1:
                    return consts[name].size
                raise ConfigError(f"law: unknown vector {name!r}")

            for op in program.ops:
                if isinstance(op, Affine):
                    for m, vecs in op.terms:
                        M = consts[m]
                        width = sum(size(v) for v in vecs)
                        if M.ndim != 2 or M.shape != (size(op.out), width):
                            raise ConfigError(
                                f"law: {m} has shape {M.shape}; {op.out} = "
                                f"{m} @ {vecs} needs ({size(op.out)}, {width})"
                            )
                elif isinstance(op, Elementwise):
                    if op.op not in OPS:
                        raise ConfigError(f"law: op {op.op!r}; allowed: {OPS}")
                    for v in (op.a, op.b) if op.b else (op.a,):
                        if size(v) != size(op.out):
                            raise ConfigError(
                                f"law: {v} has size {size(v)}, {op.out} {size(op.out)}"
                            )
                elif isinstance(op, Assign):
                    if op.state not in {v.name for v in self.states}:
                        raise ConfigError(f"law: {op.state!r} is not a state")
                    if size(op.value) != size(op.state):
                        raise ConfigError(f"law: {op.value} does not fit {op.state}")
                else:
                    raise ConfigError(f"law: unknown operation {op!r}")

    # --- Reference evaluation (plain floats, the C code's order) -----------

    def new_state(self) -> dict:
        return {v.name: [0.0] * v.size for v in self.states}

    def _run(self, program: Program, state: dict, inputs: dict) -> dict:
        consts = {c.name: c.array() for c in self.consts}
        env = {k: list(v) for k, v in state.items()}
        for v in program.inputs:
            x = np.asarray(inputs[v.name], dtype=float).reshape(-1)
            if x.size != v.size:
                raise ConfigError(f"{v.name} has {x.size} entries; needs {v.size}")
            env[v.name] = [float(e) for e in x]

        def vec(name):
            if name in env:
                return env[name]
            return [float(e) for e in consts[name]]

        for op in program.ops:
            if isinstance(op, Affine):
                rows = consts[op.terms[0][0]].shape[0]
                out = [0.0] * rows
                for i in range(rows):
                    total = None
                    for m, vecs in op.terms:
                        row = consts[m][i]
                        x = [e for name in vecs for e in vec(name)]
                        acc = None
                        for j, a in enumerate(row):
                            if a == 0.0:
                                continue
                            t = x[j] if a == 1.0 else float(a) * x[j]
                            acc = t if acc is None else acc + t
                        if acc is None:
                            continue
                        total = acc if total is None else total + acc
                    out[i] = 0.0 if total is None else total
                env[op.out] = out
            elif isinstance(op, Elementwise):
                a = vec(op.a)
                b = vec(op.b) if op.b else None
                f = _ELEMENTWISE[op.op]
                env[op.out] = [f(a[i], b[i] if b else None) for i in range(len(a))]
            else:
                env[op.state] = list(vec(op.value))
        for v in self.states:
            state[v.name] = env[v.name]
        return {v.name: np.array(env[v.name]) for v in program.outputs}

    def initial_state(self, q0, v_hold) -> dict:
        """The state after ``init(q0, v_hold)``."""
        state = self.new_state()
        self._run(self.init, state, {"q0": q0, "v_hold": v_hold})
        return state

    def step_once(self, state: dict, measured, desired) -> np.ndarray:
        """One sample in place on ``state``; returns the voltage [V]."""
        out = self._run(self.step, state, {"measured": measured, "desired": desired})
        return out["voltage"]

    # --- Cost ----------------------------------------------------------------

    def flops(self) -> dict:
        """Floating-point operations of one ``step`` call, counted from the data.

        An Affine row costs one multiplication per entry other than 0 and 1,
        one addition per further term; an elementwise op one per entry
        (``clip`` counts its two comparisons, ``tanh`` one division plus one
        library call, listed apart).
        """
        consts = {c.name: c.array() for c in self.consts}
        mul = add = cmp = div = calls = 0
        for op in self.step.ops:
            if isinstance(op, Affine):
                rows = consts[op.terms[0][0]].shape[0]
                for i in range(rows):
                    nonempty = 0
                    for m, _ in op.terms:
                        row = consts[m][i]
                        nz = int(np.count_nonzero(row))
                        mul += int(np.count_nonzero((row != 0) & (row != 1)))
                        add += max(nz - 1, 0)
                        nonempty += nz > 0
                    add += max(nonempty - 1, 0)
            elif isinstance(op, Elementwise):
                size = self._sizes(self.step).get(op.out)
                if op.op in ("add", "sub"):
                    add += size
                elif op.op == "mul":
                    mul += size
                elif op.op == "div":
                    div += size
                elif op.op == "clip":
                    cmp += 2 * size
                elif op.op in ("max0", "min0"):
                    cmp += size
                elif op.op == "tanh":
                    div += size
                    calls += size
        return {
            "multiplications": mul,
            "additions": add,
            "divisions": div,
            "comparisons": cmp,
            "tanh_calls": calls,
            "total": mul + add + div + cmp + calls,
        }

    # --- JSON ----------------------------------------------------------------

    def to_json(self) -> dict:
        """The law as plain JSON data (``schema_version`` :data:`SCHEMA_VERSION`)."""

        def vecs(vs):
            return [{"name": v.name, "size": v.size, "doc": v.doc} for v in vs]

        def op_json(op):
            if isinstance(op, Affine):
                return {
                    "op": "affine",
                    "out": op.out,
                    "terms": [{"matrix": m, "vectors": list(v)} for m, v in op.terms],
                }
            if isinstance(op, Elementwise):
                d = {"op": op.op, "out": op.out, "a": op.a}
                if op.b:
                    d["b"] = op.b
                return d
            return {"op": "assign", "state": op.state, "value": op.value}

        def program(p):
            return {
                "inputs": vecs(p.inputs),
                "temporaries": vecs(p.temporaries),
                "outputs": vecs(p.outputs),
                "ops": [op_json(o) for o in p.ops],
            }

        return {
            "schema_version": SCHEMA_VERSION,
            "description": self.description,
            "joints": self.n,
            "sample_period_s": self.sample_period,
            "states": vecs(self.states),
            "constants": [
                {
                    "name": c.name,
                    "value": c.array().tolist(),
                    "doc": c.doc,
                    "source": c.source,
                }
                for c in self.consts
            ],
            "init": program(self.init),
            "step": program(self.step),
            "facts": self.facts,
            "flops_per_step": self.flops(),
        }


def _clip(a, b):
    # The order of Drake's Saturation: below the lower limit, above the upper.
    if a < -b:
        return -b
    if a > b:
        return b
    return a


_ELEMENTWISE = {
    "add": lambda a, b: a + b,
    "sub": lambda a, b: a - b,
    "mul": lambda a, b: a * b,
    "div": lambda a, b: a / b,
    "clip": _clip,
    "tanh": lambda a, b: math.tanh(a / b),
    # std::max(a, 0.0) and std::min(a, 0.0), as Drake's symbolic max and min.
    "max0": lambda a, b: 0.0 if a < 0.0 else a,
    "min0": lambda a, b: 0.0 if 0.0 < a else a,
    "copy": lambda a, b: a,
}


def from_json(data: dict) -> DiscreteLaw:
    """Reads :meth:`DiscreteLaw.to_json` back (checks the schema version)."""
    version = data.get("schema_version")
    if version != SCHEMA_VERSION:
        raise ConfigError(f"schema_version = {version!r}; allowed: {SCHEMA_VERSION}")

    def vecs(vs):
        return [Vector(v["name"], int(v["size"]), v["doc"]) for v in vs]

    def op(o):
        if o["op"] == "affine":
            return Affine(
                o["out"], [(t["matrix"], list(t["vectors"])) for t in o["terms"]]
            )
        if o["op"] == "assign":
            return Assign(o["state"], o["value"])
        return Elementwise(o["out"], o["op"], o["a"], o.get("b"))

    def program(p):
        return Program(
            vecs(p["inputs"]),
            vecs(p["temporaries"]),
            vecs(p["outputs"]),
            [op(o) for o in p["ops"]],
        )

    return DiscreteLaw(
        n=int(data["joints"]),
        sample_period=float(data["sample_period_s"]),
        states=vecs(data["states"]),
        consts=[
            Const(c["name"], np.array(c["value"], dtype=float), c["doc"], c["source"])
            for c in data["constants"]
        ],
        init=program(data["init"]),
        step=program(data["step"]),
        description=data.get("description", ""),
        facts=dict(data.get("facts", {})),
    )
