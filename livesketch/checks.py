"""Argument checks of the public API, so a call refuses a bad value as the CLI does: in one line.

A value of the wrong type, NaN or infinite, zero or negative where a positive one is needed, past
the bounds of :mod:`livesketch.limits`, or a huge integer raises the caller's
:class:`~livesketch.errors.LiveSketchError` subclass before any work starts, never a TypeError,
OverflowError or MemoryError from deep inside. Torch- and numpy-free, like the errors and limits,
so the settings that the CLI builds at start-up can use it.
"""

from __future__ import annotations

import math
import numbers
import os
from pathlib import Path

from livesketch.errors import LiveSketchError

#: longest text of a refused value quoted in a message
_SHOWN = 40


def shown(value: object) -> str:
    """A refused value as short one-line text: numbers and short strings as written, anything else
    by its type (a huge integer has no affordable repr, an object's repr may be anything)."""
    if value is None or isinstance(value, (bool, float)):
        return repr(value)
    if isinstance(value, numbers.Integral):
        number = int(value)
        return str(number) if abs(number) < 10**18 else f"a {number.bit_length()}-bit integer"
    if isinstance(value, str):
        text = repr(value)
        return text if len(text) <= _SHOWN else text[: _SHOWN - 3] + "..."
    return f"a {type(value).__name__}"


def is_whole(value: object) -> bool:
    """An int (numpy's too) but not a bool: ``True`` is no step count."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def is_real(value: object) -> bool:
    """A real number (ints and numpy's floats too) but not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _float(value: numbers.Real) -> float:
    """``value`` as a float; an integer too large for one is infinite (math.isfinite would raise)."""
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def whole(value: object, name: str, lo: int, hi: int | None = None, *, error: type[LiveSketchError]) -> int:
    """``value`` as an int within ``lo .. hi`` (no upper bound when ``hi`` is None)."""
    if not is_whole(value):
        raise error(f"{name} must be a whole number, not {shown(value)}")
    if value < lo:
        raise error(f"{name} must be at least {lo}, not {shown(value)}")
    if hi is not None and value > hi:
        raise error(f"{name} must be at most {hi}, not {shown(value)}; pass a smaller value")
    return int(value)


def number(
    value: object,
    name: str,
    lo: float,
    hi: float,
    *,
    error: type[LiveSketchError],
    above: bool = False,
    kind: str = "a number",
) -> float:
    """``value`` as a finite float within ``lo .. hi``; with ``above``, ``lo`` itself is refused."""
    f = _float(value) if is_real(value) else math.nan
    if not math.isfinite(f) or f < lo or f > hi or (above and f == lo):
        span = f"above {lo:g} and at most {hi:g}" if above else f"from {lo:g} to {hi:g}"
        raise error(f"{name} must be {kind} {span}, not {shown(value)}")
    return f


def positive(value: object, name: str, *, error: type[LiveSketchError]) -> float:
    """``value`` as a float when it is a finite number above 0 (no upper bound)."""
    f = _float(value) if is_real(value) else math.nan
    if not (math.isfinite(f) and f > 0):
        raise error(f"{name} must be a positive number, not {shown(value)}")
    return f


def flag(value: object, name: str, *, error: type[LiveSketchError]) -> bool:
    """``value`` when it is True or False (a string such as ``"no"`` would count as True)."""
    if not isinstance(value, bool):
        raise error(f"{name} must be True or False, not {shown(value)}")
    return value


def choice(value: object, name: str, options: tuple[str, ...], *, error: type[LiveSketchError]) -> str:
    """``value`` when it is one of the ``options`` strings."""
    if not isinstance(value, str) or value not in options:
        raise error(f"{name} must be one of {', '.join(options)}, not {shown(value)}")
    return value


def text(value: object, name: str, *, error: type[LiveSketchError]) -> str:
    """``value`` when it is a string with more than blanks in it."""
    if not isinstance(value, str) or not value.strip():
        raise error(f"{name} must be a non-empty string, not {shown(value)}")
    return value


def path(value: object, name: str, *, error: type[LiveSketchError]) -> Path:
    """``value`` as a Path when it names one: a non-empty str or os.PathLike of text without a NUL
    (``Path("")`` would quietly mean the current folder; bytes and numbers are no path)."""
    raw = os.fspath(value) if isinstance(value, os.PathLike) else value
    if not isinstance(raw, str) or not raw or "\x00" in raw:
        raise error(f"{name} must be a file or folder path, not {shown(value)}")
    return Path(raw)


def optional_path(value: object, name: str, *, error: type[LiveSketchError]) -> Path | None:
    """None, or ``value`` as for :func:`path`."""
    return None if value is None else path(value, name, error=error)


def function_or_none(value: object, name: str, *, error: type[LiveSketchError]) -> None:
    """None or something callable."""
    if value is not None and not callable(value):
        raise error(f"{name} must be a function or None, not {shown(value)}")
