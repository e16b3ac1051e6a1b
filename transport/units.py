"""Quantities with units at the edge: a number in SI units or a string ``"value unit"``.

Used by the run configuration (:mod:`transport.runconfig`): ``quantity("fluid.viscosity", "5 cP",
"viscosity")`` is 0.005 [Pa s]; a unit of the wrong kind or a value out of range raises
``ValueError`` naming the key, the value and the allowed units or range.
"""

from __future__ import annotations

import math
import re

from .injection import PPG, US_GALLON

__all__ = ["UNITS", "SI", "quantity", "in_range"]

_BBL = 42 * US_GALLON  # m³, the oil barrel (42 US gallons, exact)
UNITS = {
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "µm": 1e-6},
    "area": {"m2": 1.0, "m^2": 1.0, "cm2": 1e-4, "mm2": 1e-6},
    "volume": {"m3": 1.0, "m^3": 1.0, "L": 1e-3, "gal": US_GALLON, "bbl": _BBL},
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "min": 60.0},
    "velocity": {"m/s": 1.0, "cm/s": 1e-2, "mm/s": 1e-3},
    "rate": {"m3/s": 1.0, "m^3/s": 1.0, "L/s": 1e-3, "L/min": 1e-3 / 60, "bbl/min": _BBL / 60},
    "density": {"kg/m3": 1.0, "kg/m^3": 1.0, "g/cm3": 1e3, "g/cm^3": 1e3},
    "viscosity": {"Pa s": 1.0, "Pa.s": 1.0, "mPa s": 1e-3, "mPa.s": 1e-3, "cP": 1e-3},
    "pressure": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9},
    # pounds of proppant added per US gallon of clean fluid ("ppa"), or kg per m³ of clean fluid
    "loading": {"lb/gal": PPG, "ppa": PPG, "kg/m3": 1.0, "kg/m^3": 1.0},
}
SI = {"length": "m", "area": "m²", "volume": "m³", "time": "s", "velocity": "m/s", "rate": "m³/s",
      "density": "kg/m³", "viscosity": "Pa s", "pressure": "Pa", "loading": "kg/m³"}
_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def in_range(key, value, lo, hi, lo_open, hi_open, unit, shown=None):
    """``value`` if it is finite and within ``lo``/``hi`` (open or closed ends; None: unbounded), else a
    ValueError ``"<key> = <shown or value> must lie in (lo, hi] <unit>"``."""
    if not math.isfinite(value):
        raise ValueError(f"{key} = {shown if shown is not None else value!r} must be a finite number")
    bad_lo = lo is not None and (value <= lo if lo_open else value < lo)
    bad_hi = hi is not None and (value >= hi if hi_open else value > hi)
    if bad_lo or bad_hi:
        left = "(" if lo_open or lo is None else "["
        right = ")" if hi_open or hi is None else "]"
        rng = f"{left}{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}{right}"
        raise ValueError(f"{key} = {shown if shown is not None else value!r} must lie in {rng}"
                         f"{' ' + unit if unit else ''}")
    return value


def quantity(key, value, dimension, lo=None, hi=None, lo_open=True, hi_open=False, unit_required=False):
    """The SI value of ``value`` (a number in SI units, or ``"value unit"`` with a unit of ``UNITS[dimension]``).

    ``unit_required``: a bare number is an error (the loading: lb/gal or kg/m³ must be said). The range
    ``lo``/``hi`` is in SI units (by default ``(lo, hi]``). Errors name ``key``, the value as written and
    the units allowed, and say which kind of unit a wrong one is.
    """
    units = UNITS[dimension]
    allowed = ", ".join(units)
    if isinstance(value, bool):
        raise ValueError(f"{key} = {value!r} must be a number [{SI[dimension]}] or a string 'value unit' "
                         f"with unit among {allowed}")
    if isinstance(value, (int, float)):
        if unit_required:
            raise ValueError(f"{key} = {value!r} needs its unit, e.g. '{value} {next(iter(units))}'; "
                             f"units: {allowed}")
        si = float(value)
    elif isinstance(value, str):
        m = _NUMBER.match(value)
        if not m:
            raise ValueError(f"{key} = {value!r} is not 'value unit' (e.g. '1.5 {next(iter(units))}')")
        number, unit = float(m.group(1)), m.group(2)
        if unit == "":
            if unit_required:
                raise ValueError(f"{key} = {value!r} needs its unit; units: {allowed}")
            si = number
        elif unit not in units:
            kind = next((d for d, u in UNITS.items() if unit in u), None)
            what = f" (a {kind} unit)" if kind else ""
            raise ValueError(f"{key} = {value!r} has unit {unit!r}{what}; a {dimension} takes {allowed}")
        else:
            si = number * units[unit]
    else:
        raise ValueError(f"{key} = {value!r} must be a number [{SI[dimension]}] or a string 'value unit'")
    return in_range(key, si, lo, hi, lo_open, hi_open, SI[dimension],
                  shown=value if isinstance(value, str) else None)
