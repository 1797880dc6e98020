"""Directed decimal rounding of a certified bound (the rule of :mod:`synth.report.digits`, at the base layer).

A lower bound (a tolerable interval's right end, a delay margin, a maximal
delay) is rounded *down*, an upper bound (an interval's left end, a norm)
*up*, so a printed bound is never more than the certificate proves.  The
objectives' outcome lines (:mod:`synth.objectives`) print their bounds with
:func:`bound_text`, the same rule the report's rows use, so a number is not
printed with two different last digits on one page.

Examples
--------
>>> bound_text(1.782659, "down"), bound_text(-1.782659, "up"), bound_text(0.5, "down")
('1.78265', '-1.78265', '0.5')
>>> bound_text(float("inf"), "down"), bound_text(1.0000000000000016, "down")
('inf', '1')
"""

from __future__ import annotations

import math
from decimal import ROUND_CEILING, ROUND_FLOOR, ROUND_HALF_EVEN, Decimal

from .errors import InvalidValueError

__all__ = ["DIGITS", "SNAP_RTOL", "directed", "exponent_for", "bound_text"]

#: significant digits printed for a number (synth.report.fmt.num's default)
DIGITS = 6
#: a bound within this relative distance of a multiple of its quantum is that multiple (floating-point noise)
SNAP_RTOL = 1e-12

_ROUNDING = {"down": ROUND_FLOOR, "up": ROUND_CEILING}


def _dec(x: float) -> Decimal:
    return Decimal(repr(float(x)))


def directed(x: float, quantum: float, direction: str, snap: float = SNAP_RTOL) -> float:
    """``x`` rounded ``"down"`` (floor) or ``"up"`` (ceiling) to a multiple of ``quantum`` (a power of ten).

    Exact decimal arithmetic (no ``0.49960000000000004``); a value within
    ``snap * |x|`` of a multiple of ``quantum`` goes to that multiple.
    Infinite values are returned unchanged.

    Raises
    ------
    InvalidValueError
        ``direction`` is not ``"down"``/``"up"``, or ``quantum`` is not a positive power of ten.
    """
    if direction not in _ROUNDING:
        raise InvalidValueError(f"direction must be 'down' or 'up', got {direction!r}")
    if not (isinstance(quantum, (int, float)) and quantum > 0 and math.isfinite(quantum)):
        raise InvalidValueError(f"quantum must be a positive power of ten, got {quantum!r}")
    k = round(math.log10(quantum))
    if not math.isclose(quantum, 10.0 ** k, rel_tol=1e-12):
        raise InvalidValueError(f"quantum must be a power of ten, got {quantum!r}")
    x = float(x)
    if not math.isfinite(x):
        return x
    d, q = _dec(x), Decimal(1).scaleb(k)
    near = (d / q).to_integral_value(ROUND_HALF_EVEN) * q
    if abs(d - near) <= Decimal(repr(snap)) * abs(d):
        return float(near)
    return float((d / q).to_integral_value(_ROUNDING[direction]) * q)


def exponent_for(x: float, width: float | None, digits: int = DIGITS) -> int:
    """The exponent ``k`` of the quantum ``10**k``: the coarser of ``digits`` significant digits of ``x``
    and the smallest power of ten ``>= width`` (no bracket: ``width`` None or 0)."""
    k = (_dec(x).adjusted() if x != 0 else 0) - (digits - 1)
    if width is not None and width > 0 and math.isfinite(width):
        kw = math.ceil(math.log10(width))
        if 10.0 ** (kw - 1) >= width:  # log10 rounding
            kw -= 1
        elif 10.0 ** kw < width:
            kw += 1
        k = max(k, kw)
    return k


def bound_text(x: float, direction: str, digits: int = DIGITS) -> str:
    """``x`` rounded ``direction`` (``"down"``/``"up"``) at ``digits`` significant digits, as text (``%g``)."""
    x = float(x)
    if not math.isfinite(x) or x == 0.0:
        return f"{x:g}"
    return f"{directed(x, 10.0 ** exponent_for(x, None, digits), direction):.{digits}g}"
