"""The project's own error types.

Every error a user can cause (a bad file, a bad option, an unstable design) is
raised as a subclass of :class:`DrakeFFError`, so that the command line can
print it as one line and exit non-zero, and so that library users can catch
the project's errors apart from programming errors.
"""


class DrakeFFError(Exception):
    """Base class of every error drake_ff raises on purpose."""


class ConfigError(DrakeFFError, ValueError):
    """A configuration, motor or design file (or an API argument) is invalid.

    The message names the field, the value and what is allowed.
    """


class DesignError(DrakeFFError, ValueError):
    """A controller design cannot be made or fails its verification."""


class SimulationError(DrakeFFError, RuntimeError):
    """A simulation was stopped because it left its sane envelope."""
