"""User-facing errors: each carries one line that names the problem and how to fix it.

The CLI prints ``str(error)`` and exits with code 2; Python users catch the class they care about.
"""


class WarpcellError(Exception):
    """Base class: a one-line, user-facing message; never a bare traceback."""


class ParameterError(WarpcellError, ValueError):
    """An impossible parameter or scene (negative R, a lattice too small for the patch, ...)."""


class SceneError(WarpcellError, ValueError):
    """A scene file that cannot be read or validated (unknown key, wrong type, bad value)."""


class StoreError(WarpcellError):
    """A trajectory or checkpoint store that is missing, corrupt, foreign or of a newer format."""


class StabilityError(WarpcellError, RuntimeError):
    """The integration blew up (non-finite values, phi out of range, a cell dissolved or exploded)."""

    def __init__(self, message: str, *, cell: int | None = None, step: int | None = None):
        super().__init__(message)
        self.cell = cell
        self.step = step
