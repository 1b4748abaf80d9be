"""Derived mass properties against independent constructions."""

from dataclasses import replace

import numpy as np
import pytest
from helpers.factories import preset, random_design
from pydrake.multibody.tree import SpatialInertia

from design import (
    Link,
    Material,
    TubeSection,
    balanced,
    balancing_counterweight_mass_kg,
    composite_third_link,
    link_mass_properties,
    total_moving_mass_kg,
    with_link_mass,
)
from design.mass_properties import counterweight_mass_properties
from design.validation import check_link


@pytest.mark.parametrize("slender", [False, True])
def test_tube_against_drake_cylinders(slender):
    """A tube is an outer solid cylinder minus an inner one (Drake's own formulas)."""
    section = TubeSection(outer_diameter_m=0.1, wall_thickness_m=0.008)
    material = Material(density_kg_per_m3=2700.0, youngs_modulus_Pa=7e10)
    length = 0.7
    link = Link(
        length_m=length,
        inertia_model="slender" if slender else "tube",
        section=section,
        material=material,
    )
    mp = link_mass_properties(link)
    ro, ri = 0.05, 0.042
    axis = np.array([1.0, 0.0, 0.0])
    outer = SpatialInertia.SolidCylinderWithDensityAboutEnd(2700.0, ro, length, axis)
    inner = SpatialInertia.SolidCylinderWithDensityAboutEnd(2700.0, ri, length, axis)
    mass = outer.get_mass() - inner.get_mass()
    rot = (
        outer.CalcRotationalInertia().CopyToFullMatrix3()
        - inner.CalcRotationalInertia().CopyToFullMatrix3()
    )
    assert mp.mass_kg == pytest.approx(mass, rel=1e-12)
    assert mp.centroid_m == pytest.approx(length / 2, rel=1e-15)
    if slender:
        assert mp.inertia_kg_m2 == pytest.approx(mass * length**2 / 3, rel=1e-12)
        assert mp.axial_inertia_kg_m2 == 0.0
    else:
        assert mp.inertia_kg_m2 == pytest.approx(rot[1, 1], rel=1e-12)
        assert mp.axial_inertia_kg_m2 == pytest.approx(rot[0, 0], rel=1e-12)


def test_counterweight_sphere_inertia_against_drake():
    design = preset("trallfa")
    cw = replace(design.counterweight, mass_kg=12.0)
    mp = counterweight_mass_properties(cw)
    sphere = SpatialInertia.SolidSphereWithMass(12.0, _radius(12.0, 7850.0))
    own = sphere.CalcRotationalInertia()[0, 0]
    assert mp.axial_inertia_kg_m2 == pytest.approx(own, rel=1e-12)
    assert mp.inertia_kg_m2 == pytest.approx(own + 12.0 * cw.distance_m**2, rel=1e-12)
    assert mp.centroid_m == -cw.distance_m


def _radius(mass, density):
    return (3 * mass / (4 * np.pi * density)) ** (1 / 3)


def test_composite_third_link_by_hand():
    design = preset("trallfa")
    design = replace(
        design, counterweight=replace(design.counterweight, mass_kg=10.0), payload_kg=4.0
    )
    link = link_mass_properties(design.link3)
    l3, d = design.gripper.tool_distance_m, design.counterweight.distance_m
    m = link.mass_kg + 10.0 + design.gripper.mass_kg + 4.0
    c = (link.mass_kg * link.centroid_m - 10.0 * d + (design.gripper.mass_kg + 4.0) * l3) / m
    composite = composite_third_link(design)
    assert composite.mass_kg == pytest.approx(m, rel=1e-15)
    assert composite.centroid_m == pytest.approx(c, rel=1e-13)
    k = 0.4 * 10.0 * _radius(10.0, 7850.0) ** 2
    i3 = link.inertia_kg_m2 + k + 10.0 * d**2 + (design.gripper.mass_kg + 4.0) * l3**2
    assert composite.inertia_kg_m2 == pytest.approx(i3, rel=1e-13)
    assert total_moving_mass_kg(design) == pytest.approx(
        m + link_mass_properties(design.link2).mass_kg
    )


@pytest.mark.parametrize("payload", [0.0, 2.5, 10.0])
def test_balancing_counterweight_zeroes_c3_for_its_payload_only(payload):
    design = preset("trallfa")
    b = balanced(design, payload_kg=payload)
    assert b.counterweight.mass_kg == balancing_counterweight_mass_kg(design, payload_kg=payload)
    assert abs(composite_third_link(b, payload_kg=payload).centroid_m) < 1e-15
    # A different payload unbalances it: c3 = dm l3 / m3.
    other = composite_third_link(b, payload_kg=payload + 1.0)
    assert other.centroid_m == pytest.approx(
        1.0 * b.gripper.tool_distance_m / other.mass_kg, rel=1e-12
    )


@pytest.mark.parametrize("which", ["explicit", "tube"])
def test_link_mass_scaling_is_a_density_change(which):
    rng = np.random.default_rng(3)
    link = (
        random_design(rng, slender=False).link3 if which == "explicit" else preset("trallfa").link3
    )
    before = link_mass_properties(link)
    scaled = with_link_mass(link, 2.7 * before.mass_kg)
    after = link_mass_properties(scaled)
    assert after.mass_kg == pytest.approx(2.7 * before.mass_kg, rel=1e-14)
    assert after.centroid_m == pytest.approx(before.centroid_m, rel=1e-15)
    assert after.inertia_kg_m2 == pytest.approx(2.7 * before.inertia_kg_m2, rel=1e-14)
    assert after.axial_inertia_kg_m2 == pytest.approx(2.7 * before.axial_inertia_kg_m2, rel=1e-14)
    assert check_link(scaled, source="x", path="link3") == []
