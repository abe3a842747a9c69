"""C99 text of a :class:`~drake_ff.export.law.DiscreteLaw`.

The generated pair ``drake_ff_controller.h`` / ``.c`` needs only ``<math.h>``
(and only when the law calls ``tanh``), allocates nothing, and has no
modifiable global: every number is a ``const`` with external linkage
(declared in the header, so a user can read the gains) and the controller's
memory is the caller's ``drake_ff_state``.

Each operation of the law becomes straight-line C in the law's order: an
:class:`~drake_ff.export.law.Affine` row is written out as the sum of its
non-zero products, left to right, parenthesized per product term, so that a
conforming compiler (C99 6.5: ``a + b + c`` is ``(a + b) + c``; no
reassociation without -ffast-math) evaluates exactly what
:meth:`DiscreteLaw.step_once` does. The one thing C99 allows a compiler to
change is contracting ``a * b + c`` into a fused multiply-add, which rounds
once instead of twice. The standard's ``#pragma STDC FP_CONTRACT OFF`` is not
used because GCC ignores it with a warning (an error under -Werror); the
header asks for ``-ffp-contract=off`` instead, which is GCC's default in its
ISO modes (``-std=c99``) anyway; its GNU modes contract on targets with FMA
(ARMv8, x86 with -mfma), which would change the last bits.
"""

from __future__ import annotations

import textwrap

import numpy as np

from drake_ff.export.law import Affine, Assign, DiscreteLaw, Elementwise, Program

PREFIX = "DRAKE_FF_"
HEADER = "drake_ff_controller.h"
SOURCE = "drake_ff_controller.c"


def _num(x: float) -> str:
    """A C double literal that reads back to exactly ``x`` (shortest repr)."""
    text = repr(float(x))
    if "e" not in text and "." not in text:
        text += ".0"
    return text


def _comment(text: str, indent: str = "") -> list[str]:
    """A C block comment, each line of ``text`` a paragraph wrapped at 79."""
    lines = []
    for para in text.strip("\n").split("\n"):
        wrapped = textwrap.wrap(
            para, width=79 - len(indent) - 3, break_on_hyphens=False
        ) or [""]
        lines += [f"{indent} * {w}".rstrip() for w in wrapped]
    return [f"{indent}/*"] + lines + [f"{indent} */"]


class _Names:
    """How a vector entry is spelled in C inside one function."""

    def __init__(self, law: DiscreteLaw, program: Program):
        self.states = {v.name for v in law.states}
        self.local = {
            v.name for v in program.inputs + program.temporaries + program.outputs
        }
        self.consts = {c.name: c.array() for c in law.consts}
        self.sizes = {v.name: v.size for v in law.states}
        for v in program.inputs + program.temporaries + program.outputs:
            self.sizes[v.name] = v.size
        for name, value in self.consts.items():
            if value.ndim == 1:
                self.sizes.setdefault(name, value.size)
        self.used = set()

    def ref(self, name: str, i: int) -> str:
        self.used.add(name)
        if name in self.states:
            return f"s->{name}[{i}]"
        if name in self.local:
            return f"{name}[{i}]"
        return f"{PREFIX}{name.upper()}[{i}]"


def _affine_lines(op: Affine, names: _Names) -> list[str]:
    lines = []
    rows = names.consts[op.terms[0][0]].shape[0]
    for i in range(rows):
        sums = []
        for m, vecs in op.terms:
            entries = []
            for v in vecs:
                entries += [(v, k) for k in range(names.sizes[v])]
            row = names.consts[m][i]
            products = []
            for j, a in enumerate(row):
                if a == 0.0:
                    continue
                v, k = entries[j]
                x = names.ref(v, k)
                products.append(
                    x if a == 1.0 else f"{PREFIX}{m.upper()}[{i}][{j}] * {x}"
                )
            if products:
                s = " + ".join(products)
                sums.append(f"({s})" if len(products) > 1 and len(op.terms) > 1 else s)
        expr = " + ".join(sums) if sums else "0.0"
        lines.append(f"    {names.ref(op.out, i)} = {expr};")
    return lines


def _elementwise_lines(op: Elementwise, names: _Names) -> list[str]:
    lines = []
    for i in range(names.sizes[op.out]):
        a = names.ref(op.a, i)
        b = names.ref(op.b, i) if op.b else None
        out = names.ref(op.out, i)
        if op.op == "clip":
            # Drake's Saturation order: the lower limit first, then the upper.
            lines.append(
                f"    {out} = ({a} < -{b}) ? -{b} : (({a} > {b}) ? {b} : {a});"
            )
        elif op.op == "tanh":
            lines.append(f"    {out} = tanh({a} / {b});")
        elif op.op == "max0":
            lines.append(f"    {out} = ({a} < 0.0) ? 0.0 : {a};")
        elif op.op == "min0":
            lines.append(f"    {out} = (0.0 < {a}) ? 0.0 : {a};")
        elif op.op == "copy":
            lines.append(f"    {out} = {a};")
        else:
            sym = {"add": "+", "sub": "-", "mul": "*", "div": "/"}[op.op]
            lines.append(f"    {out} = {a} {sym} {b};")
    return lines


def _body(law: DiscreteLaw, program: Program) -> tuple[list[str], set]:
    names = _Names(law, program)
    lines = [f"    double {v.name}[{v.size}];" for v in program.temporaries]
    for op in program.ops:
        if isinstance(op, Affine):
            lines += _affine_lines(op, names)
        elif isinstance(op, Elementwise):
            lines += _elementwise_lines(op, names)
        elif isinstance(op, Assign):
            size = names.sizes[op.state]
            lines += [
                f"    {names.ref(op.state, i)} = {names.ref(op.value, i)};"
                for i in range(size)
            ]
    unused = [v.name for v in program.inputs if v.name not in names.used]
    lines = [f"    (void){name};" for name in unused] + lines
    return lines, names.used


def _uses_tanh(law: DiscreteLaw) -> bool:
    return any(
        isinstance(op, Elementwise) and op.op == "tanh"
        for op in law.init.ops + law.step.ops
    )


def _const_definition(c) -> list[str]:
    value = c.array()
    name = PREFIX + c.name.upper()
    lines = _comment(f"{c.doc}\nSource: {c.source}")
    if value.ndim == 0:
        lines.append(f"const double {name} = {_num(value)};")
    elif value.ndim == 1:
        lines.append(
            f"const double {name}[{value.size}] = {{"
            + ", ".join(_num(x) for x in value)
            + "};"
        )
    else:
        lines.append(f"const double {name}[{value.shape[0]}][{value.shape[1]}] = {{")
        for r, row in enumerate(value):
            sep = "," if r < value.shape[0] - 1 else ""
            lines.append("    {" + ", ".join(_num(x) for x in row) + "}" + sep)
        lines.append("};")
    return lines


def _const_declaration(c) -> str:
    value = c.array()
    name = PREFIX + c.name.upper()
    dims = "".join(f"[{d}]" for d in value.shape)
    return f"extern const double {name}{dims};  /* {c.doc.splitlines()[0]} */"


def _signature(law: DiscreteLaw, which: str) -> str:
    program = law.init if which == "init" else law.step
    args = ["drake_ff_state *s"]
    args += [f"const double {v.name}[{v.size}]" for v in program.inputs]
    args += [f"double {v.name}[{v.size}]" for v in program.outputs]
    return f"void drake_ff_{which}({', '.join(args)})"


def emit(law: DiscreteLaw, preamble: str) -> dict[str, str]:
    """The header and source text: ``{file name: text}``.

    Args:
        law: the law to write out.
        preamble: the header's opening comment (joint order, sign
            convention, units, exactness, overrides), one paragraph a line.
    """
    n = law.n
    h = []
    h += _comment(preamble)
    h += ["#ifndef DRAKE_FF_CONTROLLER_H", "#define DRAKE_FF_CONTROLLER_H", ""]
    h += [
        f"#define DRAKE_FF_N_JOINTS {n}",
        f"#define DRAKE_FF_N_MEASURED {law.step.inputs[0].size}",
        f"#define DRAKE_FF_N_DESIRED {law.step.inputs[1].size}",
        f"#define DRAKE_FF_FLOPS_PER_STEP {law.flops()['total']}",
        "/* drake_ff_state is this many doubles, no padding (a flat vector). */",
        f"#define DRAKE_FF_STATE_SIZE {sum(v.size for v in law.states)}",
        "",
        "/* The controller's whole memory; the caller owns it (no allocation). */",
        "typedef struct {",
    ]
    for v in law.states:
        h.append(f"    double {v.name}[{v.size}];  /* {v.doc} */")
    h += ["} drake_ff_state;", ""]
    h += [_const_declaration(c) for c in law.consts]
    h.append("")
    for which, program in (("init", law.init), ("step", law.step)):
        doc = [f"drake_ff_{which}:"]
        for v in program.inputs + program.outputs:
            doc.append(f"  {v.name}[{v.size}]: {v.doc}")
        h += _comment("\n".join(doc))
        h.append(_signature(law, which) + ";")
        h.append("")
    counts = _counts_function(law)
    if counts:
        h += _comment(
            "drake_ff_angle_from_counts: joint angle [rad] from encoder counts "
            "in the joint's positive direction (motor_direction * the motor "
            "shaft's counts, zero at the reference pose): resolution * count, "
            "the encoder of the simulation."
        )
        h += [counts[0] + ";", ""]
    h += ["#endif /* DRAKE_FF_CONTROLLER_H */", ""]

    c = _comment(
        f"{SOURCE}: generated by drake-ff export, see {HEADER}.\n"
        "Do not edit: re-export instead (the test vectors prove this file)."
    )
    c.append("")
    if _uses_tanh(law):
        c.append("#include <math.h>")
    c += [f'#include "{HEADER}"', ""]
    for const in law.consts:
        c += _const_definition(const)
        c.append("")
    for which, program in (("init", law.init), ("step", law.step)):
        body, _ = _body(law, program)
        c.append(_signature(law, which))
        c.append("{")
        c += body
        c.append("}")
        c.append("")
    if counts:
        c += counts + [""]
    return {HEADER: "\n".join(h), SOURCE: "\n".join(c)}


def _counts_function(law: DiscreteLaw) -> list[str]:
    """``drake_ff_angle_from_counts`` when the law reads an encoder angle."""
    if not any(c.name == "encoder_resolution" for c in law.consts):
        return []
    n = law.n
    res = f"{PREFIX}ENCODER_RESOLUTION"
    return [
        f"void drake_ff_angle_from_counts(const long counts[{n}], double angle[{n}])",
        "{",
        *[f"    angle[{j}] = {res}[{j}] * (double)counts[{j}];" for j in range(n)],
        "}",
    ]


def matrix_nonzeros(law: DiscreteLaw) -> dict:
    """Non-zero entries of every matrix constant (for the export summary)."""
    return {
        c.name: int(np.count_nonzero(c.array()))
        for c in law.consts
        if c.array().ndim == 2
    }
