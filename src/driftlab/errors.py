"""Exceptions that the CLI turns into a one-line message and an exit code."""


class DriftlabInputError(ValueError):
    """Bad user input (config, arguments, files). The CLI exits with code 2."""


class ConfigError(DriftlabInputError):
    """A config value is unknown, of the wrong type, or non-physical."""


class MissingExtraError(DriftlabInputError, ImportError):
    """An optional dependency of driftlab (an extra: gym, fmu, dask, ...) is not installed. Exit 2, one line."""


def file_problem(path) -> str | None:
    """Why ``path`` cannot be read as a file, in the words of a message (``"is a folder, not a file"``,
    ``"not found"``), or None when it is a file."""
    from pathlib import Path

    p = Path(path)
    if p.is_dir():
        return "is a folder, not a file"
    if not p.is_file():
        return "not found" if not p.exists() else "is not a regular file"
    return None


class MeasurementError(DriftlabInputError):
    """A state handed to a controller that it cannot act on: a non-finite field, or a speed at or below
    ``limits.v_min`` (:func:`driftlab.signals.check_measurement`). ``field`` names the state field; the closed loop
    ends a run there (``diverged``, or ``stalled`` for v) instead of raising."""

    def __init__(self, message: str, field: str):
        super().__init__(message)
        self.field = field


class DriftlabUnitWarning(UserWarning):
    """A value that looks like it was given in another unit (degrees for radians, km/h for m/s): not refused."""
