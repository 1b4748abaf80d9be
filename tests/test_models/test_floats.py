"""models/floats.py's maximum, minimum and clip are the builtins max and min of two values,
object for object, on the values where a restatement could slip: NaN, signed zeros, ties,
infinities."""

import itertools
import math

from models import floats

VALUES = [0.0, -0.0, 1.0, -1.0, 2.5, math.nan, math.inf, -math.inf, 5e-324, 0]


def test_maximum_and_minimum_return_the_builtins_object():
    for a, b in itertools.product(VALUES, repeat=2):
        assert floats.maximum(a, b) is max(a, b), (a, b)
        assert floats.minimum(a, b) is min(a, b), (a, b)


def test_clip_is_min_of_max():
    for x, lo, hi in itertools.product(VALUES, repeat=3):
        assert floats.clip(x, lo, hi) is min(max(x, lo), hi), (x, lo, hi)
