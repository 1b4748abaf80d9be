"""Units and number formatting for tables, legends and sentences.

armopt's names carry their SI unit as a suffix (``peak_total_power_W``); ``unit_of``
reads it back for display, and ``fmt`` prints a number to a few significant digits.
"""

from __future__ import annotations

import math

#: Unit suffixes of metric and variable names, longest first, and how to print them.
_UNITS = (
    ("_N_m_s_per_rad", "N m s/rad"),
    ("_N_m_per_rad", "N m/rad"),
    ("_rad_per_s2", "rad/s²"),
    ("_rad_per_s", "rad/s"),
    ("_kg_per_m3", "kg/m³"),
    ("_kg_m2", "kg m²"),
    ("_N_m", "N m"),
    ("_mm", "mm"),
    ("_Pa", "Pa"),
    ("_kg", "kg"),
    ("_Hz", "Hz"),
    ("_rad", "rad"),
    ("_deg", "deg"),
    ("_W", "W"),
    ("_J", "J"),
    ("_N", "N"),
    ("_s", "s"),
    ("_m", "m"),
)


def unit_of(name: str) -> str:
    """The unit a metric or column name ends in ('' when dimensionless)."""
    for suffix, unit in _UNITS:
        if name.endswith(suffix):
            return unit
    return ""


def fmt(value: float, sig: int = 3) -> str:
    """``value`` to ``sig`` significant digits, scientific when very large or small."""
    if value is None or not math.isfinite(value):
        return "—"
    a = abs(value)
    if a == 0:
        return "0"
    if a >= 1e5 or a < 1e-3:
        return f"{value:.{sig - 1}e}"
    decimals = max(0, sig - 1 - math.floor(math.log10(a)))
    text = f"{value:.{decimals}f}"
    return "0" if float(text) == 0 else text


def with_unit(value: float, name: str) -> str:
    unit = unit_of(name)
    return f"{fmt(value)} {unit}" if unit else fmt(value)
