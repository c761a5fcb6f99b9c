"""Typed reads of robot.yaml values with located errors (``FILE:LINE:COL: message``).

``number(cfg, "servo.gain", min=0)`` returns a float or raises a LocatedError pointing at the
value in the YAML file (a string where a number belongs, a negative gain, ...); a missing key is
the config module's one-line H2RError.
"""

from __future__ import annotations

import math
from typing import Any, Optional

from h2r_bt.config import get
from h2r_bt.errors import LocatedError, Location


def where(cfg: dict, dotted: str) -> Location:
    keys = dotted.split(".")
    node: Any = cfg
    for key in keys[:-1]:
        node = node[key]
    loc = getattr(node, "child_location", None)
    return loc(keys[-1]) if loc else Location("robot.yaml")


def number(cfg: dict, dotted: str, min: Optional[float] = None, max: Optional[float] = None,
           strict_min: bool = False) -> float:
    """The float at ``dotted``, checked against [min, max] (``strict_min``: > min)."""
    raw = get(cfg, dotted)
    if isinstance(raw, bool) or not isinstance(raw, (int, float)) or not math.isfinite(raw):
        raise LocatedError(where(cfg, dotted), f"{dotted}: expected a number, got {raw!r}")
    v = float(raw)
    if min is not None and (v <= min if strict_min else v < min):
        raise LocatedError(where(cfg, dotted), f"{dotted}: must be {'>' if strict_min else '>='} {min}, got {v}")
    if max is not None and v > max:
        raise LocatedError(where(cfg, dotted), f"{dotted}: must be <= {max}, got {v}")
    return v


def positive(cfg: dict, dotted: str, max: Optional[float] = None) -> float:
    return number(cfg, dotted, min=0.0, max=max, strict_min=True)


def numbers(cfg: dict, dotted: str, n: Optional[int] = None) -> list[float]:
    """A list of finite numbers at ``dotted`` (``n`` of them, when given)."""
    raw = get(cfg, dotted)
    ok = isinstance(raw, list) and (n is None or len(raw) == n) and all(
        isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in raw)
    if not ok:
        raise LocatedError(where(cfg, dotted), f"{dotted}: expected {n or 'a list of'} numbers")
    return [float(x) for x in raw]


def choice(cfg: dict, dotted: str, options: tuple[str, ...]) -> str:
    raw = get(cfg, dotted)
    if raw not in options:
        raise LocatedError(where(cfg, dotted), f"{dotted}: unknown '{raw}' (known: {', '.join(options)})")
    return str(raw)
