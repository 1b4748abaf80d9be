"""Metrics of the design itself, with no run: masses and the third link's balance."""

from __future__ import annotations

from design.mass_properties import composite_third_link, total_moving_mass_kg
from optimisation.evaluation import Evaluation
from optimisation.metrics.registry import design_metric


@design_metric("total_moving_mass_kg", unit="kg")
def moving_mass(ev: Evaluation) -> float:
    """Links 2 and 3, counterweight and gripper, without payload (kg)."""
    return total_moving_mass_kg(ev.design, payload_kg=0.0)


@design_metric("link3_centroid_offset_m", unit="m")
def link3_centroid_offset(ev: Evaluation) -> float:
    """The composite third link's c3 without payload (m; 0: balanced, eqs. 13-15)."""
    return composite_third_link(ev.design, payload_kg=0.0).centroid_m
