"""The analysis registry: one module per study, typed parameters checked before any work."""

import dataclasses

import pytest
import yaml
from conftest import run_cli

from design import ConfigError
from design.analysis import load_analysis
from design.loader import ROOT
from design.schema import load_mapping
from optimisation.analyses import analysis_names, load_parameters, run_analysis

STUDIES = sorted((ROOT / "studies" / "paper").glob("*.yaml"))


def test_every_analysis_study_has_its_module_and_every_module_its_study():
    assert [p.stem for p in STUDIES] == analysis_names()
    for path in STUDIES:
        assert load_analysis(path).spec.analysis == path.stem


@pytest.mark.parametrize("path", STUDIES, ids=lambda p: p.stem)
def test_shipped_parameters_load_as_their_dataclass(path):
    a = load_analysis(path)
    full, quick = load_parameters(a), load_parameters(a, quick=True)
    assert dataclasses.is_dataclass(full) and type(full) is type(quick)
    cls = type(full)
    for key, value in a.spec.quick.items():  # the quick values replace the full ones
        alone = load_mapping(cls, {key: value}, source="quick")
        assert getattr(quick, key) == getattr(alone, key), key


@pytest.mark.parametrize("path", STUDIES, ids=lambda p: p.stem)
def test_a_mistyped_parameter_exits_2_naming_the_file_and_key(path, tmp_path):
    data = yaml.safe_load(path.read_text())
    data["parameters"]["not_a_parameter"] = 1
    data["cases"] = [
        {
            k: (str(ROOT / "studies" / "paper" / v) if v.endswith(".yaml") else v)
            for k, v in c.items()
        }
        for c in data["cases"]
    ]
    bad = tmp_path / path.name
    bad.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    result = run_cli("run", bad, "--out", out, "--quick")
    assert result.code == 2, result.err
    assert f"{bad}: parameters.not_a_parameter: unknown key" in result.err
    assert "Traceback" not in result.err and not out.exists()  # refused before any work


def test_a_parameter_of_the_wrong_type_and_a_bad_quick_key_are_refused(tmp_path):
    a = load_analysis(ROOT / "studies" / "paper" / "counterweight_balancing.yaml")
    spec = dataclasses.replace(
        a.spec, parameters={**a.spec.parameters, "grid": "many"}, quick={"masss": 3}
    )
    with pytest.raises(ConfigError) as err:
        run_analysis(dataclasses.replace(a, spec=spec, source="s.yaml"))  # not quick: both checked
    text = str(err.value)
    assert "s.yaml: parameters.grid: must be an integer" in text
    assert "s.yaml: quick.masss: unknown key" in text


def test_an_unknown_analysis_names_the_known_ones():
    a = load_analysis(ROOT / "studies" / "paper" / "counterweight_balancing.yaml")
    a = dataclasses.replace(a, spec=dataclasses.replace(a.spec, analysis="astrology"))
    with pytest.raises(ConfigError, match=r"unknown analysis 'astrology'.*heavy_third_link"):
        run_analysis(a)
