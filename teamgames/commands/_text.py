"""How the commands print numbers and long text: certified intervals, exact values, 100 columns.

Every text output of the CLI fits :data:`WIDTH` columns.  Numbers follow three rules:

* a certified interval ``[lower, upper]`` is printed rounded *outward* (the lower end down, the
  upper end up), so that the printed interval still contains the certified one;
* a value is printed no more precisely than its interval allows: with at most as many significant
  digits as separate the interval's ends, and as ``0`` when the interval holds zero and is wider
  than the value is far from it (a value "within rounding of zero");
* an exact rational is printed as a decimal followed by :data:`EXACT_MARK`, with the rational
  itself beside it when it is short; the JSON output keeps every rational.

>>> interval_text(0.5325443786982, 0.5325443787150)
'[0.5325443786, 0.5325443788]'
>>> interval_text(-1.243005699e-12, 1.687538998e-14)
'[-1.25e-12, 1.69e-14]'
>>> value_text(-1.7763568394e-14, -5.15e-14, 1.60e-14)
'0'
>>> value_text(0.123456789, 0.1234, 0.1236)
'0.1235'
>>> from fractions import Fraction
>>> exact_text(Fraction(90, 121))
'0.7438016529 (exact: 90/121)'
>>> exact_text(Fraction(24900724175084644750107355607, 3814790512329672926032822272))
'6.527415882 (exact)'
>>> fit("a" * 30, 12)
'aaaa...aaaaa'
"""

from __future__ import annotations

import math
import textwrap
from decimal import ROUND_CEILING, ROUND_FLOOR, Context, Decimal
from fractions import Fraction

__all__ = ["WIDTH", "PER_STATE_LIMIT", "DIGITS", "EXACT_MARK", "interval_text", "value_text", "exact_text", "fit",
           "wrap"]

#: The widest line any command prints.
WIDTH = 100

#: Games of at most this many states get their per-state tables in the text output unless asked
#: otherwise (a constant here, not in the solve text, so that ``--help`` imports nothing heavy).
PER_STATE_LIMIT = 20
#: Significant digits of the values the text output prints.
DIGITS = 10
#: What follows the decimal of a proven rational.
EXACT_MARK = "(exact)"
#: Longest rational (``p/q``) printed beside its decimal.
SHORT_RATIONAL = 15


def _rounded(x: float, digits: int, rounding: str) -> str:
    if not math.isfinite(x):
        return "inf" if x > 0 else "-inf" if x < 0 else "nan"
    if x == 0:
        return "0"
    d = Context(prec=digits, rounding=rounding).create_decimal(Decimal(x))
    # the rounded decimal has at most `digits` digits, so the float nearest to it prints as it
    return format(float(d), f".{digits}g")


def _digits(top: float, width: float, digits: int, *, least: int = 1) -> int:
    """Significant digits of a number of size ``top`` down to the decimal place of ``width``."""
    if not (math.isfinite(width) and math.isfinite(top) and width > 0 and top > 0):
        return digits
    return max(least, min(digits, math.floor(math.log10(top)) - math.floor(math.log10(width)) + 1))


def interval_text(lo: float, hi: float, *, digits: int = DIGITS) -> str:
    """``[lo, hi]`` rounded outward, to two digits below the place of its width (at most ``digits``)."""
    n = min(digits, _digits(max(abs(lo), abs(hi)), hi - lo, digits) + 2)
    return f"[{_rounded(lo, n, ROUND_FLOOR)}, {_rounded(hi, n, ROUND_CEILING)}]"


def value_text(value: float, lo: float, hi: float, *, digits: int = DIGITS) -> str:
    """``value`` with no more significant digits than the interval ``[lo, hi]`` supports.

    The digits kept are those down to the decimal place of the interval's width (at least one, at
    most ``digits``); a value whose interval holds zero and is wider than ``|value|`` prints ``0``.
    """
    if not all(map(math.isfinite, (value, lo, hi))) or hi <= lo or value == 0:
        return _rounded(value, digits, "ROUND_HALF_EVEN")
    if lo <= 0 <= hi and abs(value) <= hi - lo:
        return "0"
    keep = _digits(max(abs(value), abs(lo), abs(hi)), hi - lo, digits)
    return _rounded(value, keep, "ROUND_HALF_EVEN")


def exact_text(q: Fraction, *, digits: int = DIGITS) -> str:
    """A proven rational as a decimal marked exact, with ``p/q`` beside it when that is short."""
    dec = format(float(Context(prec=digits).divide(Decimal(q.numerator), Decimal(q.denominator))),
                 f".{digits}g")
    from ..numerics import fraction_str

    ratio = str(fraction_str(q))  # str(q) refuses integers past Python's digit limit
    if ratio == dec:
        return f"{dec} {EXACT_MARK}"
    if len(ratio) <= SHORT_RATIONAL:
        return f"{dec} (exact: {ratio})"
    return f"{dec} {EXACT_MARK}"


def fit(text: str, width: int) -> str:
    """``text`` cut to ``width`` columns, its middle replaced by ``...`` (both ends stay readable)."""
    if len(text) <= width:
        return text
    if width <= 3:
        return text[:width]
    head = (width - 3) // 2
    tail = width - 3 - head
    return text[:head] + "..." + text[len(text) - tail:]


def wrap(text: str, *, width: int = WIDTH, indent: str = "") -> list[str]:
    """``text`` wrapped to ``width`` columns (continuation lines indented two more spaces)."""
    return textwrap.wrap(text, width, initial_indent=indent, subsequent_indent=indent + "  ",
                         break_on_hyphens=False) or [indent]
