"""Errors that point at a place in a file.

Every user-facing error in h2r_bt is a :class:`LocatedError` (or a list of them in
:class:`LocatedErrors`): the CLI prints ``FILE:LINE:COL: message`` lines on stderr and exits 2,
never a traceback. Lines and columns are 1-based, as editors show them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable


@dataclass(frozen=True)
class Location:
    file: str
    line: int = 1
    col: int = 1

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}"


class H2RError(Exception):
    """Base class for errors meant for the user (printed in one line, exit code 2)."""

    exit_code = 2


class LocatedError(H2RError):
    """One error at one place: ``str(err)`` is ``FILE:LINE:COL: message``."""

    def __init__(self, location: Location, message: str):
        super().__init__(f"{location}: {message}")
        self.location = location
        self.message = message


class LocatedErrors(H2RError):
    """Several located errors found in one pass (validation reports them all)."""

    def __init__(self, errors: Iterable[LocatedError]):
        self.errors = sorted(
            errors, key=lambda e: (e.location.file, e.location.line, e.location.col)
        )
        super().__init__("\n".join(str(e) for e in self.errors))


def raise_if_any(errors: list[LocatedError]) -> None:
    """Raise the collected errors together, if there are any."""
    if len(errors) == 1:
        raise errors[0]
    if errors:
        raise LocatedErrors(errors)
