"""Physical checks on a design: what a typed load cannot catch.

Each check returns Problems naming the key path; ``check_design`` gathers them
all.  Inertia identities are checked with a relative tolerance of 1e-12 so
that exactly-slender links (J = 0, I = m L^2 / 3) pass.

Every number is first held within a generous bound for its unit (``LIMITS``),
so that no derived quantity can overflow; ``check_derived`` then checks that
every derived mass property is indeed finite and of a body no larger than
``MAX_LENGTH_M``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from typing import Any

from design.arm import ArmDesign, Drive, Link
from design.mass_properties import (
    MassProperties,
    composite_third_link,
    derived_bodies,
    link_mass_properties,
)
from design.schema import Problem, shown

_TOL = 1e-12

#: The largest length and mass of anything in a design: 1000 km and 1e9 kg (a large ship), far
#: beyond any arm, yet small enough that m L^2 (<= 1e21 kg m^2), a tube's r^4 and sums of them
#: stay many orders of magnitude below float overflow (1.8e308).
MAX_LENGTH_M = 1e6
MAX_MASS_KG = 1e9

#: The bound on |value| of each design number, by the unit its field name ends with (the
#: longest matching suffix wins, so ``_N_m`` before ``_m``), and the unit to print.
LIMITS: dict[str, tuple[float, str]] = {
    "_m": (MAX_LENGTH_M, "m"),
    "_kg": (MAX_MASS_KG, "kg"),
    "_kg_m2": (MAX_MASS_KG * MAX_LENGTH_M**2, "kg m^2"),  # the largest mass at the largest length
    "_kg_per_m3": (1e6, "kg/m^3"),  # 44 times osmium, the densest element
    "_Pa": (1e13, "Pa"),  # 10 times diamond's Young's modulus
    "_m_per_s2": (1e4, "m/s^2"),  # 1000 g
    "_rad": (1e6, "rad"),  # joint ranges of many thousand turns
    "_rad_per_s": (1e6, "rad/s"),
    "_rad_per_s2": (1e9, "rad/s^2"),
    "_N_m": (1e12, "N m"),
    "_N_m_s_per_rad": (1e12, "N m s/rad"),
    "_N_m_per_rad": (1e15, "N m/rad"),  # a solid steel shaft 1 m thick and 1 m long: 8e9
    "gear_ratio": (1e6, ""),  # multi-stage gearboxes reach 1e4
    "_fraction": (1.0, ""),  # a share of a limit (planning_speed_fraction)
}


#: A check as data: (holds, key below the checked path, the reason when it does not hold).
Rule = tuple[bool, str, str]


def _positive_rule(key: str, value: float | None) -> Rule:
    """value > 0, as a Rule; a missing value (None) holds."""
    return (value is None or value > 0.0, key, f"must be positive (got {value!r})")


def _non_negative_rule(key: str, value: float | None) -> Rule:
    """value >= 0 (NaN is left to check_ranges), as a Rule; a missing value (None) holds."""
    return (value is None or not value < 0.0, key, f"must not be negative (got {value!r})")


def _positive(out: list, source: str, path: str, value: float | None) -> None:
    holds, _, reason = _positive_rule(path, value)
    if not holds:
        out.append(Problem(source, path, reason))


def _non_negative(out: list, source: str, path: str, value: float | None) -> None:
    holds, _, reason = _non_negative_rule(path, value)
    if not holds:
        out.append(Problem(source, path, reason))


_EXPLICIT_KEYS = ("mass_kg", "centroid_m", "inertia_kg_m2")


def _shape_rules(link: Link) -> tuple[Rule, ...]:
    """The length, and the tube section and material where the link has them."""
    rules = [_positive_rule("length_m", link.length_m)]
    if (s := link.section) is not None:
        rules += [
            _positive_rule("section.outer_diameter_m", s.outer_diameter_m),
            _positive_rule("section.wall_thickness_m", s.wall_thickness_m),
            (
                not s.wall_thickness_m > s.outer_diameter_m / 2.0,
                "section.wall_thickness_m",
                f"wall {s.wall_thickness_m} m is thicker than the tube's outer radius "
                f"{s.outer_diameter_m / 2.0} m",
            ),
        ]
    if (m := link.material) is not None:
        rules += [
            _positive_rule("material.density_kg_per_m3", m.density_kg_per_m3),
            _positive_rule("material.youngs_modulus_Pa", m.youngs_modulus_Pa),
        ]
    return tuple(rules)


def _explicit_fields_given(link: Link) -> tuple[Rule, ...]:
    """inertia_model explicit: mass, centroid and inertia are given."""
    return tuple(
        (getattr(link, key) is not None, key, "missing required field for inertia_model explicit")
        for key in _EXPLICIT_KEYS
    )


def _explicit_values(link: Link) -> tuple[Rule, ...]:
    """inertia_model explicit: a positive mass, a non-negative axial inertia, the centroid
    on the link."""
    return (
        _positive_rule("mass_kg", link.mass_kg),
        _non_negative_rule("axial_inertia_kg_m2", link.axial_inertia_kg_m2),
        (
            0.0 <= link.centroid_m <= link.length_m,
            "centroid_m",
            f"centroid {link.centroid_m} m lies outside the link (0 to {link.length_m} m)",
        ),
    )


def _derived_fields(link: Link) -> tuple[Rule, ...]:
    """A tube model: section and material given, nothing given that they derive."""
    model = link.inertia_model
    return (
        *(
            (
                getattr(link, key) is None,
                key,
                f"is derived from section and material for inertia_model {model}; remove it "
                "or use inertia_model: explicit",
            )
            for key in _EXPLICIT_KEYS
        ),
        *(
            (
                getattr(link, key) is not None,
                key,
                f"missing required field for inertia_model {model}",
            )
            for key in ("section", "material")
        ),
        (
            link.axial_inertia_kg_m2 == 0.0,
            "axial_inertia_kg_m2",
            "is derived from the tube section",
        ),
    )


def _inertia_about_joint(link: Link) -> tuple[Rule, ...]:
    """I >= m c^2: the parallel-axis theorem with a non-negative central inertia."""
    mp = link_mass_properties(link)
    mc2 = mp.mass_kg * mp.centroid_m**2
    return (
        (
            not mp.inertia_kg_m2 < mc2 * (1.0 - _TOL),
            "inertia_kg_m2",
            f"moment of inertia {mp.inertia_kg_m2:.6g} kg m^2 about the joint is below "
            f"m c^2 = {mc2:.6g} kg m^2 (no mass distribution has it)",
        ),
    )


def _triangle_inequality(link: Link) -> tuple[Rule, ...]:
    """J <= 2 (I - m c^2): the axial moment at most the sum of the two central transverse
    ones."""
    mp = link_mass_properties(link)
    bound = 2.0 * mp.central_inertia_kg_m2
    return (
        (
            not mp.axial_inertia_kg_m2 > bound * (1.0 + _TOL) + 1e-15,
            "axial_inertia_kg_m2",
            f"violates the triangle inequality: axial inertia {mp.axial_inertia_kg_m2:.6g} "
            f"exceeds the sum of the two central transverse inertias "
            f"2 (I - m c^2) = {bound:.6g} kg m^2",
        ),
    )


#: check_link's stages after the shape rules, by whether the link's inertia is explicit; a
#: stage runs only when every one before it held (a later one computes with their values).
_LINK_STAGES: dict[bool, tuple[Callable[[Link], tuple[Rule, ...]], ...]] = {
    True: (_explicit_fields_given, _explicit_values, _inertia_about_joint, _triangle_inequality),
    False: (_derived_fields, _inertia_about_joint, _triangle_inequality),
}


def check_link(link: Link, *, source: str, path: str) -> list[Problem]:
    """Mass, centroid inside the link, I >= m c^2, triangle inequality, section sanity."""

    def failed(rules: tuple[Rule, ...]) -> list[Problem]:
        return [Problem(source, f"{path}.{key}", why) for holds, key, why in rules if not holds]

    out = failed(_shape_rules(link))
    for stage in _LINK_STAGES[link.inertia_model == "explicit"]:
        out += failed(stage(link))
        if out:
            return out
    return out


def check_drive(drive: Drive, *, source: str, path: str) -> list[Problem]:
    """Limits positive (and the stiffness, when given), gearing and friction sensible
    (Coulomb friction non-negative, its smoothing speed positive), the no-load speed above
    the speed limit, the planning speed fraction in (0, 1], joint range ordered."""
    out: list[Problem] = []
    _positive(out, source, f"{path}.torque_limit_N_m", drive.torque_limit_N_m)
    _positive(out, source, f"{path}.speed_limit_rad_per_s", drive.speed_limit_rad_per_s)
    _positive(
        out, source, f"{path}.acceleration_limit_rad_per_s2", drive.acceleration_limit_rad_per_s2
    )
    _positive(out, source, f"{path}.gear_ratio", drive.gear_ratio)
    _positive(out, source, f"{path}.stiffness_N_m_per_rad", drive.stiffness_N_m_per_rad)
    _non_negative(out, source, f"{path}.rotor_inertia_kg_m2", drive.rotor_inertia_kg_m2)
    _non_negative(
        out, source, f"{path}.viscous_friction_N_m_s_per_rad", drive.viscous_friction_N_m_s_per_rad
    )
    _non_negative(out, source, f"{path}.coulomb_friction_N_m", drive.coulomb_friction_N_m)
    _positive(
        out,
        source,
        f"{path}.coulomb_smoothing_speed_rad_per_s",
        drive.coulomb_smoothing_speed_rad_per_s,
    )
    w0 = drive.no_load_speed_rad_per_s
    if w0 is not None and not w0 > drive.speed_limit_rad_per_s:
        out.append(
            Problem(
                source,
                f"{path}.no_load_speed_rad_per_s",
                f"must exceed speed_limit_rad_per_s ({drive.speed_limit_rad_per_s}), the "
                f"envelope's corner speed (got {w0!r})",
            )
        )
    if not 0.0 < drive.planning_speed_fraction <= 1.0:
        out.append(
            Problem(
                source,
                f"{path}.planning_speed_fraction",
                f"must be in (0, 1] (got {drive.planning_speed_fraction!r})",
            )
        )
    if not drive.position_min_rad < drive.position_max_rad:
        out.append(
            Problem(
                source,
                f"{path}.position_max_rad",
                f"must exceed position_min_rad ({drive.position_min_rad})",
            )
        )
    return out


@functools.cache
def _field_names(cls: type) -> tuple[str, ...]:
    """The names of a dataclass's fields, in order (kept per class)."""
    return tuple(f.name for f in dataclasses.fields(cls))


@functools.cache
def limit_for(field_name: str) -> tuple[float, str] | None:
    """The bound and unit of a design number, from its field name's unit suffix (kept
    per name: a search checks every case's design)."""
    matches = [suffix for suffix in LIMITS if field_name.endswith(suffix)]
    return LIMITS[max(matches, key=len)] if matches else None


#: Parts of designs (frozen dataclasses, by id) found within range, each kept alive with its
#: id so the id is never another object's; at most ``_PASSED_KEPT``.
_PASSED: dict[int, Any] = {}
_PASSED_KEPT = 4096


def _in_range(part: Any) -> bool:
    """Whether this very (frozen) part was found within range before."""
    return _PASSED.get(id(part)) is part


def _passed(part: Any) -> None:
    """Keep a part found within range if it cannot change: frozen, and so its parts (each
    then kept already)."""
    if not type(part).__dataclass_params__.frozen:
        return
    for name in _field_names(type(part)):
        value = getattr(part, name)
        if dataclasses.is_dataclass(value) and not _in_range(value):
            return
    if len(_PASSED) >= _PASSED_KEPT:
        _PASSED.clear()
    _PASSED[id(part)] = part


def check_ranges(obj: Any, *, source: str, path: str = "") -> list[Problem]:
    """Every float of a design (dataclasses, walked) within its unit's bound, and not NaN.

    Designs built in code (a search's cases) reach here without the typed load, so NaN and
    infinities are refused here too.
    """
    out: list[Problem] = []
    for name in _field_names(type(obj)):
        value = getattr(obj, name)
        if dataclasses.is_dataclass(value):
            if _in_range(value):
                continue  # this very part passed before (a search's designs share parts)
            where = f"{path}.{name}" if path else name
            found = check_ranges(value, source=source, path=where)
            if not found:
                _passed(value)
            out += found
            continue
        if not isinstance(value, float):
            continue
        where = f"{path}.{name}" if path else name
        bound = limit_for(name)
        if bound is not None and not abs(value) <= bound[0]:
            limit, unit = bound
            out.append(
                Problem(
                    source,
                    where,
                    f"is out of range: must be a finite number of magnitude at most "
                    f"{limit:g}{' ' + unit if unit else ''} (got {shown(value)})",
                )
            )
    return out


def _gyration_radius_m(mp: MassProperties) -> float:
    """sqrt(max(I, J) / m): the size a body of this mass needs to have this inertia."""
    return math.sqrt(max(mp.inertia_kg_m2, mp.axial_inertia_kg_m2, 0.0) / mp.mass_kg)


def _derived_problem(mp: MassProperties | None, what: str, *, link: bool) -> str | None:
    """Why a body's derived mass properties are out of range, or None."""
    if mp is None or not mp.is_finite():
        return f"is out of range: the mass properties of {what} overflow (are not finite)"
    if link and not mp.mass_kg <= MAX_MASS_KG:
        return (
            f"is out of range: {what} has a derived mass of {mp.mass_kg:.3g} kg, above the "
            f"{MAX_MASS_KG:g} kg any part may have"
        )
    # The plant divides I by m (Drake's unit inertia): a mass tiny for its inertia overflows
    # there, and describes a body larger than any length a design may have.
    if mp.mass_kg > 0.0 and not _gyration_radius_m(mp) <= MAX_LENGTH_M:
        return (
            f"is out of range: {what} has a radius of gyration sqrt(I / m) of "
            f"{_gyration_radius_m(mp):.3g} m, above {MAX_LENGTH_M:g} m (its mass is too small "
            "for its inertia)"
        )
    return None


def _computed(compute: Callable[[], MassProperties]) -> MassProperties | None:
    """``compute()``, or None where its arithmetic overflows."""
    try:
        return compute()
    except (OverflowError, ZeroDivisionError, ValueError):
        return None


def check_derived(design: ArmDesign, *, source: str, path: str = "") -> list[Problem]:
    """Every derived mass property finite (nothing overflowed), a link's derived mass at most
    ``MAX_MASS_KG`` and every radius of gyration at most ``MAX_LENGTH_M``.  Never raises: an
    overflow is a Problem at the key of the body it comes from."""

    def at(key: str) -> str:
        return f"{path}.{key}" if path else key

    out: list[Problem] = []
    for key, what, compute in derived_bodies(design):
        reason = _derived_problem(_computed(compute), what, link=key in ("link2", "link3"))
        if reason is not None:
            out.append(Problem(source, at(key), reason))
    if out:
        return out  # the composite sums these bodies: it would only repeat why
    what = "the composite third link (link 3, counterweight, gripper and payload)"
    reason = _derived_problem(_computed(lambda: composite_third_link(design)), what, link=False)
    return [] if reason is None else [Problem(source, at("link3"), reason)]


def check_design(design: ArmDesign, *, source: str, path: str = "") -> list[Problem]:
    """Every physical check on a design; an empty list means valid.

    Out-of-range numbers are reported alone: the checks after them would compute with
    them (and overflow, or mean nothing); the derived properties are checked last.
    """

    def at(key: str) -> str:
        return f"{path}.{key}" if path else key

    out = check_ranges(design, source=source, path=path)
    if out:
        return out
    _non_negative(out, source, at("gravity_m_per_s2"), design.gravity_m_per_s2)
    _non_negative(out, source, at("waist.shoulder_offset_m"), design.waist.shoulder_offset_m)
    _positive(out, source, at("waist.mass_kg"), design.waist.mass_kg)
    _positive(out, source, at("waist.inertia_kg_m2"), design.waist.inertia_kg_m2)
    out += check_link(design.link2, source=source, path=at("link2"))
    out += check_link(design.link3, source=source, path=at("link3"))
    cw = design.counterweight
    _non_negative(out, source, at("counterweight.mass_kg"), cw.mass_kg)
    _non_negative(out, source, at("counterweight.distance_m"), cw.distance_m)
    _positive(out, source, at("counterweight.density_kg_per_m3"), cw.density_kg_per_m3)
    _non_negative(out, source, at("gripper.mass_kg"), design.gripper.mass_kg)
    _positive(out, source, at("gripper.tool_distance_m"), design.gripper.tool_distance_m)
    _non_negative(out, source, at("payload_kg"), design.payload_kg)
    for name, drive in zip(("waist", "shoulder", "elbow"), design.drives.as_tuple()):
        out += check_drive(drive, source=source, path=at(f"drives.{name}"))
    if design.elbow_actuation == "parallelogram" and design.drives.elbow.rotor_inertia_kg_m2 > 0:
        # A parallelogram elbow motor's reflected inertia sits on phi = theta2 + theta3 and so
        # couples theta2 and theta3 in the mass matrix; a Drake tree carries reflected inertia on
        # its own joint's diagonal only.  Refuse rather than simulate the wrong arm.
        out.append(
            Problem(
                source,
                at("drives.elbow.rotor_inertia_kg_m2"),
                "must be 0 with elbow_actuation parallelogram: its reflected inertia acts on "
                "phi = theta2 + theta3 and so couples theta2 and theta3, which a "
                "Drake tree's per-joint reflected inertia cannot carry",
            )
        )
    # The derived properties are computed only from a design that passed the checks above
    # (an explicit link without its mass has none to derive).
    return out or check_derived(design, source=source, path=path)
