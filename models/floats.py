"""Python-float helpers for the callbacks Drake makes at every controller sample.

``maximum``/``minimum`` are the builtins ``max``/``min`` of two values, restated: the
builtins parse a general argument list (any iterable, ``key``, ``default``) and cost four
times a plain function on two floats.  The result is the builtins' own, object for object:
``max(a, b)`` keeps ``a`` unless ``b > a``, ``min(a, b)`` unless ``b < a``; so NaN, -0.0 and
ties come out as they did (tests/test_models/test_floats.py).
"""

from __future__ import annotations


def maximum(a, b):
    """``max(a, b)``: b if b > a, else a."""
    return b if b > a else a


def minimum(a, b):
    """``min(a, b)``: b if b < a, else a."""
    return b if b < a else a


def clip(x, lowest, highest):
    """``min(max(x, lowest), highest)``: x clipped to [lowest, highest], NaN kept."""
    return minimum(maximum(x, lowest), highest)
