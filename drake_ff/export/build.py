"""Compiling the generated C: the system compiler, strict flags, a ctypes handle.

The exported files are compiled with the system's C compiler (``$CC``, else
``cc``) under :data:`STRICT_FLAGS`, which make every warning an error, as a
shared library (for ctypes: the software-in-the-loop system) or together
with the test-vector driver ``check_vectors.c`` (the open-loop proof).
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from drake_ff.errors import DrakeFFError
from drake_ff.export.emit_c import SOURCE

#: The standard and warnings the generated C must pass without a message.
STRICT_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
#: Optimisation that keeps IEEE semantics: no fused multiply-add, no
#: reassociation (never -ffast-math), so the bits equal the reference's.
EXACT_FLAGS = ["-O2", "-ffp-contract=off"]
DRIVER = "check_vectors.c"


class CompilerError(DrakeFFError):
    """No C compiler, or the generated code did not compile cleanly."""


def find_compiler() -> str | None:
    """Path of the C compiler (``$CC`` or ``cc``), or None when there is none."""
    cc = os.environ.get("CC") or "cc"
    return shutil.which(cc)


def compile_c(sources, output: Path, *, shared: bool, extra=()) -> Path:
    """Compiles C sources with :data:`STRICT_FLAGS`; raises CompilerError.

    Args:
        sources: the .c files.
        output: the executable or shared library to write.
        shared: True for a shared library (``-shared -fPIC``).
        extra: more flags (e.g. ``-lm``) placed after the sources.
    """
    cc = find_compiler()
    if cc is None:
        raise CompilerError("no C compiler: set CC or install cc (e.g. gcc)")
    cmd = [cc, *STRICT_FLAGS, *EXACT_FLAGS]
    if shared:
        cmd += ["-shared", "-fPIC"]
    cmd += ["-o", str(output), *map(str, sources), "-lm", *extra]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0 or proc.stderr.strip():
        raise CompilerError(
            f"{' '.join(cmd)} failed (exit {proc.returncode}): "
            + " | ".join(proc.stderr.strip().splitlines()[:5])
        )
    return output


class CController:
    """The compiled controller behind ctypes: ``init`` and ``step`` on numpy.

    The state struct is mirrored member by member (all ``double`` arrays, so
    there is no padding) and seen from numpy as one flat vector, which is
    what the Drake system keeps as its discrete state.

    Args:
        library: path of the shared library built from ``drake_ff_controller.c``.
        law: the :class:`~drake_ff.export.law.DiscreteLaw` it was generated from.
    """

    def __init__(self, library: Path, law):
        self.law = law
        self.path = Path(library)
        self._lib = ctypes.CDLL(str(library))
        fields = [(v.name, ctypes.c_double * v.size) for v in law.states]
        self.State = type("drake_ff_state", (ctypes.Structure,), {"_fields_": fields})
        self.state_size = sum(v.size for v in law.states)
        if ctypes.sizeof(self.State) != 8 * self.state_size:
            raise CompilerError("drake_ff_state has padding: not a flat vector")
        dp = ctypes.POINTER(ctypes.c_double)
        self._init = self._lib.drake_ff_init
        self._init.argtypes = [ctypes.POINTER(self.State)] + [dp] * (
            len(law.init.inputs) + len(law.init.outputs)
        )
        self._init.restype = None
        self._step = self._lib.drake_ff_step
        self._step.argtypes = [ctypes.POINTER(self.State)] + [dp] * (
            len(law.step.inputs) + len(law.step.outputs)
        )
        self._step.restype = None
        self._state = self.State()
        self._flat = np.frombuffer(self._state, dtype=np.float64)
        self.n_measured = law.step.inputs[0].size
        self.n_desired = law.step.inputs[1].size
        self._voltage = np.zeros(law.n)

    @staticmethod
    def _ptr(a: np.ndarray):
        return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

    def init(self, q0, v_hold) -> np.ndarray:
        """Runs ``drake_ff_init``; returns a copy of the flat state."""
        q0 = np.ascontiguousarray(q0, dtype=np.float64)
        v_hold = np.ascontiguousarray(v_hold, dtype=np.float64)
        self._init(ctypes.byref(self._state), self._ptr(q0), self._ptr(v_hold))
        return self._flat.copy()

    def step(self, flat_state, measured, desired) -> tuple[np.ndarray, np.ndarray]:
        """One ``drake_ff_step`` from a flat state; returns (new state, voltage)."""
        self._flat[:] = flat_state
        measured = np.ascontiguousarray(measured, dtype=np.float64)
        desired = np.ascontiguousarray(desired, dtype=np.float64)
        self._step(
            ctypes.byref(self._state),
            self._ptr(measured),
            self._ptr(desired),
            self._ptr(self._voltage),
        )
        return self._flat.copy(), self._voltage.copy()


def build_library(folder: Path, law, build_dir: Path | None = None) -> CController:
    """Compiles an exported folder's controller as a shared library, loads it."""
    folder = Path(folder)
    build_dir = Path(build_dir or folder)
    # A fresh name per build: the dynamic loader returns an already loaded
    # library for a path it has seen, even when the file has changed.
    fd, name = tempfile.mkstemp(
        prefix="libdrake_ff_controller_", suffix=".so", dir=build_dir
    )
    os.close(fd)
    lib = Path(name)
    compile_c([folder / SOURCE], lib, shared=True)
    return CController(lib, law)


def build_driver(folder: Path, build_dir: Path) -> Path:
    """Compiles ``check_vectors.c`` with the controller into an executable."""
    folder = Path(folder)
    exe = Path(build_dir) / "check_vectors"
    compile_c([folder / DRIVER, folder / SOURCE], exe, shared=False)
    return exe
