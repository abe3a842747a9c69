"""Where the shipped data files are.

``models/`` sits at the top of the source tree and is installed inside the
wheel as the package ``drake_ff.models`` (see pyproject.toml), so both a
source checkout and a plain ``pip install .`` find it.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def models_dir() -> Path:
    """The folder holding the PUMA560 model and the motor file.

    A source tree's own ``models/`` wins (so a checkout on ``PYTHONPATH`` reads
    its data files, not those of another, editable install); an installed
    wheel's ``drake_ff.models`` otherwise.
    """
    tree = Path(__file__).resolve().parents[3] / "models"
    if (tree / "puma560.urdf").exists():
        return tree
    try:
        path = Path(str(resources.files("drake_ff.models")))
        if (path / "puma560.urdf").exists():
            return path
    except ModuleNotFoundError:
        pass
    return Path(__file__).resolve().parents[3] / "models"


def model_file(name: str) -> Path:
    """A file in :func:`models_dir`."""
    return models_dir() / name


PUMA560_URDF = "puma560.urdf"
MOTOR_FILE = "puma560_motors.yaml"
