"""Writing results: atomically, with metadata that traces them to their source.

Every file drake_ff writes goes through :func:`atomic_write_bytes` (or the
helpers built on it): the data go to a temporary file in the same folder,
which is then renamed into place, so an interrupted run never leaves a
truncated file that looks complete.
"""

from __future__ import annotations

import io
import json
import os
import platform
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from drake_ff.errors import ConfigError


def ensure_dir(path) -> Path:
    """Creates an output folder (and parents) as needed."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError(
            f"output path '{path}' exists and is not a folder; allowed: a new or "
            "existing folder"
        )
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"output folder '{path}' cannot be created: {e}") from None
    if not path.is_dir():
        raise ConfigError(f"output path '{path}' exists and is not a folder")
    return path


def atomic_write_bytes(path, data: bytes) -> Path:
    """Writes ``data`` to ``path`` via a temporary file and a rename."""
    path = Path(path)
    ensure_dir(path.parent)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        # mkstemp creates the file 0600; results are for others (a browser) too.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def atomic_write_text(path, text: str) -> Path:
    return atomic_write_bytes(path, text.encode())


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, complex):
        return [obj.real, obj.imag]
    if isinstance(obj, Path):
        return str(obj)
    return obj


def to_json_text(obj) -> str:
    return json.dumps(_jsonable(obj), indent=2) + "\n"


def atomic_write_json(path, obj) -> Path:
    return atomic_write_text(path, to_json_text(obj))


def atomic_write_npz(path, arrays: dict) -> Path:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return atomic_write_bytes(path, buf.getvalue())


def atomic_savefig(fig, path, **kwargs) -> Path:
    """Saves a matplotlib figure atomically (format from the suffix)."""
    path = Path(path)
    buf = io.BytesIO()
    fig.savefig(buf, format=path.suffix.lstrip(".") or "png", **kwargs)
    return atomic_write_bytes(path, buf.getvalue())


def git_revision() -> str | None:
    """The source tree's git revision, when drake_ff runs from a checkout."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def package_versions() -> dict:
    """Versions of drake_ff and the stack it runs on."""
    from importlib import metadata

    out = {"python": platform.python_version()}
    for name in ("drake_ff", "drake", "numpy", "control", "scipy", "matplotlib"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def run_metadata(config=None, **extra) -> dict:
    """Metadata for a results file: configuration, versions, git revision."""
    from drake_ff.loader import to_dict

    meta = {
        "package_versions": package_versions(),
        "git_revision": git_revision(),
        "machine": platform.machine(),
    }
    if config is not None:
        meta["config"] = to_dict(config)
    meta.update(extra)
    return meta
