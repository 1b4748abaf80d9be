"""Every way a design file can be wrong is rejected with file, key path and reason."""

import copy

import pytest
import yaml
from helpers.factories import PUMA560, TRALLFA

from design import ConfigError, load_design
from design.schema import parse_yaml


def _base() -> dict:
    return yaml.safe_load(TRALLFA.read_text())


def _explicit_base() -> dict:
    """trallfa with explicit link-3 mass properties (so inertia checks apply)."""
    data = _base()
    data["link3"] = {
        "length_m": 0.8,
        "mass_kg": 7.0,
        "centroid_m": 0.4,
        "inertia_kg_m2": 1.6,
        "axial_inertia_kg_m2": 0.01,
    }
    return data


def _write(tmp_path, data, name="design.yaml"):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def _problems(tmp_path, data):
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError) as info:
        load_design(path)
    for problem in info.value.problems:
        assert problem.source == str(path)
    return {p.path: p.reason for p in info.value.problems}


def _set(data, dotted, value):
    keys = dotted.split(".")
    node = data
    for key in keys[:-1]:
        node = node[key]
    node[keys[-1]] = value
    return data


def _delete(data, dotted):
    keys = dotted.split(".")
    node = data
    for key in keys[:-1]:
        node = node[key]
    del node[keys[-1]]
    return data


def test_presets_load():
    assert load_design(TRALLFA).name == "trallfa"
    assert load_design(PUMA560).name == "puma560"


def test_scientific_notation_without_sign_is_a_number():
    assert parse_yaml("e: 2.0e11", source="x")["e"] == 2.0e11


def test_invalid_yaml(tmp_path):
    problems = _problems(tmp_path, "waist: [1, 2\nlink2: {")
    assert "invalid YAML" in problems[""]
    assert "line" in problems[""]


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="cannot read file"):
        load_design(tmp_path / "nope.yaml")


def test_top_level_not_a_mapping(tmp_path):
    assert "mapping" in _problems(tmp_path, "- 1\n- 2\n")[""]


@pytest.mark.parametrize(
    ("path", "value", "reason"),
    [
        ("link2.colour", "red", "unknown key"),
        ("waist.mass_kg", "heavy", "must be a number"),
        ("waist.mass_kg", True, "must be a number"),
        ("waist.mass_kg", float("nan"), "finite"),
        ("waist.inertia_kg_m2", float("inf"), "finite"),
        ("elbow_actuation", "chain", "must be one of"),
        ("link2", 3, "mapping"),
        ("link2.section.outer_diameter_m", None, "must be a number"),
    ],
)
def test_type_errors(tmp_path, path, value, reason):
    problems = _problems(tmp_path, _set(_base(), path, value))
    assert reason in problems[path]


@pytest.mark.parametrize(
    "path", ["waist.inertia_kg_m2", "gripper", "drives.elbow.torque_limit_N_m", "link2.length_m"]
)
def test_missing_field(tmp_path, path):
    problems = _problems(tmp_path, _delete(_base(), path))
    assert problems[path] == "missing required field"


@pytest.mark.parametrize(
    ("path", "value", "reason"),
    [
        ("waist.mass_kg", 0.0, "must be positive"),
        ("waist.mass_kg", -3.0, "must be positive"),
        ("link3.mass_kg", -1.0, "must be positive"),
        ("link3.mass_kg", 0.0, "must be positive"),
        ("counterweight.mass_kg", -1.0, "must not be negative"),
        ("payload_kg", -0.5, "must not be negative"),
        ("gripper.tool_distance_m", 0.0, "must be positive"),
        ("drives.shoulder.torque_limit_N_m", 0.0, "must be positive"),
        ("drives.shoulder.gear_ratio", -2.0, "must be positive"),
        ("drives.elbow.position_max_rad", -3.0, "must exceed position_min_rad"),
        ("drives.waist.coulomb_friction_N_m", -1.0, "must not be negative"),
        ("drives.waist.coulomb_friction_N_m", float("inf"), "must be a finite number"),
        ("drives.waist.coulomb_smoothing_speed_rad_per_s", 0.0, "must be positive"),
        ("drives.elbow.no_load_speed_rad_per_s", 1.0, "must exceed speed_limit_rad_per_s"),
        ("drives.shoulder.planning_speed_fraction", 0.0, "must be in (0, 1]"),
        ("drives.shoulder.planning_speed_fraction", 1.2, "magnitude at most 1"),
        ("drives.shoulder.planning_speed_fraction", -0.5, "must be in (0, 1]"),
        ("link3.centroid_m", 0.95, "outside the link"),
        ("link3.centroid_m", -0.1, "outside the link"),
        ("link3.inertia_kg_m2", 1.0, "below m c^2"),
        ("link3.axial_inertia_kg_m2", 1.0, "triangle inequality"),
    ],
)
def test_physically_impossible(tmp_path, path, value, reason):
    problems = _problems(tmp_path, _set(_explicit_base(), path, value))
    assert reason in problems[path], problems


def test_inertia_just_at_m_c_squared_is_accepted(tmp_path):
    data = _explicit_base()
    data["link3"]["inertia_kg_m2"] = 7.0 * 0.4**2
    data["link3"]["axial_inertia_kg_m2"] = 0.0
    assert load_design(_write(tmp_path, data)).link3.inertia_kg_m2 == pytest.approx(1.12)


def test_tube_wall_thicker_than_radius(tmp_path):
    problems = _problems(tmp_path, _set(_base(), "link2.section.wall_thickness_m", 0.07))
    assert "thicker" in problems["link2.section.wall_thickness_m"]


def test_derived_link_refuses_explicit_mass(tmp_path):
    problems = _problems(tmp_path, _set(_base(), "link2.mass_kg", 3.0))
    assert "derived from section" in problems["link2.mass_kg"]


def test_explicit_link_needs_its_mass_properties(tmp_path):
    data = _explicit_base()
    del data["link3"]["inertia_kg_m2"]
    assert "inertia_model explicit" in _problems(tmp_path, data)["link3.inertia_kg_m2"]


def test_parallelogram_elbow_rotor_is_refused(tmp_path):
    data = _set(_base(), "elbow_actuation", "parallelogram")
    data["drives"]["elbow"]["rotor_inertia_kg_m2"] = 1e-4
    assert "phi" in _problems(tmp_path, data)["drives.elbow.rotor_inertia_kg_m2"]


def test_every_problem_is_reported_at_once(tmp_path):
    data = copy.deepcopy(_base())
    data["waist"]["mass_kg"] = "x"
    data["link2"]["bogus"] = 1
    del data["gripper"]["mass_kg"]
    problems = _problems(tmp_path, data)
    assert {"waist.mass_kg", "link2.bogus", "gripper.mass_kg"} <= set(problems)


def test_error_message_names_file_key_and_reason(tmp_path):
    path = _write(tmp_path, _set(_base(), "waist.mass_kg", -1.0))
    with pytest.raises(ConfigError) as info:
        load_design(path)
    assert str(info.value) == f"{path}: waist.mass_kg: must be positive (got -1.0)"


def test_a_drive_kind_is_hydraulic_or_electric(tmp_path):
    """Drive.kind names the supply that sizes the drive: a third word is refused, naming the
    key; the presets state theirs (trallfa hydraulic, the PUMA 560 electric)."""
    problems = _problems(tmp_path, _set(_base(), "drives.waist.kind", "pneumatic"))
    assert "hydraulic" in problems["drives.waist.kind"], problems
    from design.loader import ROOT

    kinds = {
        name: {
            d.kind
            for d in load_design(ROOT / "studies" / "designs" / f"{name}.yaml").drives.as_tuple()
        }
        for name in ("trallfa", "puma560")
    }
    assert kinds == {"trallfa": {"hydraulic"}, "puma560": {"electric"}}


# Parsing and building a file once (design/schema.py _parsed, design/study.py _built) ---------


def test_a_text_parsed_again_is_not_composed_again_and_each_caller_gets_a_copy(monkeypatch):
    """The second parse of one text reuses the first (a study's design and task files are
    read for every study naming them), and what a caller changes in its data is its own."""
    import uuid

    from design import schema

    composed = []
    original = schema._Yaml12Loader.get_single_node

    def counted(loader):
        composed.append(1)
        return original(loader)

    monkeypatch.setattr(schema._Yaml12Loader, "get_single_node", counted)
    text = f"# {uuid.uuid4()}\na: [1, 2.0e3]\nb: {{c: x}}\n"  # a text no other test parsed
    first = parse_yaml(text, source="t.yaml")
    first["a"].append(3)
    first["b"]["c"] = "changed"
    assert parse_yaml(text, source="t.yaml") == {"a": [1, 2000.0], "b": {"c": "x"}}
    assert len(composed) == 1


def test_a_text_refused_once_is_refused_again():
    """Only a parse that succeeded is kept: a bad text gives the same refusal every time."""
    text = "a: 1\na: 2\n"
    messages = []
    for _ in range(2):
        with pytest.raises(ConfigError) as exc:
            parse_yaml(text, source="dup.yaml")
        messages.append(str(exc.value))
    assert messages[0] == messages[1]
    assert "duplicate key 'a' at line 2 (first at line 1)" in messages[0]


def test_a_named_file_is_built_once_until_its_text_changes(tmp_path):
    """A study's design file is built once per text: the same design object while the file
    is unchanged; its new text as soon as it changes, and its problems when it breaks."""
    from design.loader import design_from_mapping
    from design.study import load_named_file

    path = tmp_path / "arm.yaml"
    path.write_text(TRALLFA.read_text())

    def load():
        return load_named_file(
            str(path), tmp_path / "study.yaml", "designs", design_from_mapping,
            source="study.yaml", key="base_design",
        )  # fmt: skip

    first = load()
    assert load() is first
    data = _base()
    data["payload_kg"] = 3.0
    path.write_text(yaml.safe_dump(data))
    changed = load()
    assert changed.payload_kg == 3.0 and first.payload_kg == 0.0
    data["payload_kg"] = -1.0
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as exc:
        load()
    assert str(exc.value).startswith(f"study.yaml: base_design: {path}: payload_kg: ")
