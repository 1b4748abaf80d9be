"""What an arm is: frozen SI-unit designs, derived mass properties and validated loading.

This package never imports pydrake.
"""

from design.arm import (
    ArmDesign,
    Counterweight,
    Drive,
    Drives,
    Gripper,
    Link,
    Material,
    TubeSection,
    Waist,
)
from design.loader import design_from_mapping, load_design
from design.mass_properties import (
    MassProperties,
    PaperParameters,
    balanced,
    balanced_payload_kg,
    balancing_counterweight_mass_kg,
    composite_third_link,
    link_mass_properties,
    paper_parameters,
    total_moving_mass_kg,
    with_link_mass,
)
from design.schema import ConfigError, Problem

__all__ = [
    "ArmDesign",
    "ConfigError",
    "Counterweight",
    "Drive",
    "Drives",
    "Gripper",
    "Link",
    "MassProperties",
    "Material",
    "PaperParameters",
    "Problem",
    "TubeSection",
    "Waist",
    "balanced",
    "balanced_payload_kg",
    "balancing_counterweight_mass_kg",
    "composite_third_link",
    "design_from_mapping",
    "link_mass_properties",
    "load_design",
    "paper_parameters",
    "total_moving_mass_kg",
    "with_link_mass",
]
