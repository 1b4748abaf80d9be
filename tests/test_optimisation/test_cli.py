"""The armopt CLI: output, JSON keys, exit codes, no tracebacks, nothing written on error."""

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml
from conftest import run_cli
from helpers.factories import PUMA560, TRALLFA

from design import load_design, paper_parameters
from models import paper
from optimisation.cli import main

KEYS = {"mass_matrix", "bias", "static_torque", "torque", "motor_torque", "tool_position_m"}


def _run(*args):
    """`armopt ARGS` in this process: (exit code, stdout, stderr)."""
    result = run_cli(*args)
    return result.code, result.out, result.err


def test_the_console_entry_point_runs_in_a_fresh_process():
    """The one subprocess test: `python -m optimisation.cli` is the installed command.  It
    starts without pydrake (Python's -X importtime lists every module imported): every
    command builds the whole parser first, and a design's check, or a bad file's refusal,
    needs no Drake."""
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "optimisation.cli", "validate", str(TRALLFA)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0 and proc.stdout.startswith("OK"), proc.stderr
    imported = [line.rsplit("|", 1)[-1].strip() for line in proc.stderr.splitlines()]
    assert "optimisation.cli.main" in imported
    assert not [m for m in imported if m.startswith("pydrake")]


def test_the_evaluate_choices_are_the_models_registries():
    """--controller, --schedule and --profile offer the names models/ runs (read from the
    design layer's settings, so that the parser needs no pydrake)."""
    from models.controllers import CONTROLLERS
    from models.trajectory import PROFILES, SCHEDULES
    from optimisation.cli.main import build_parser

    commands = next(a for a in build_parser()._actions if a.dest == "command")
    evaluate = {a.dest: a.choices for a in commands.choices["evaluate"]._actions}
    assert evaluate["controller"] == sorted(CONTROLLERS)
    assert evaluate["schedule"] == SCHEDULES
    assert evaluate["profile"] == (*PROFILES, "step")


def test_dynamics_json_drake_and_paper_agree(capsys):
    args = [
        "dynamics",
        str(TRALLFA),
        "--q",
        "-0.2,0.3,0.5",
        "--v",
        "0.5,0.2,-0.3",
        "--vdot",
        "0.1,0.4,-0.2",
        "--json",
    ]
    assert main([*args, "--payload", "4"]) == 0
    drake = json.loads(capsys.readouterr().out)
    assert main([*args, "--payload", "4", "--engine", "paper"]) == 0
    closed = json.loads(capsys.readouterr().out)
    assert set(drake) == set(closed) == KEYS
    # trallfa has joint friction, which the paper's model lacks: compare without it.
    design = load_design(TRALLFA)
    friction = np.array([d.viscous_friction_N_m_s_per_rad for d in design.drives.as_tuple()]) * [
        0.5,
        0.2,
        -0.3,
    ]
    np.testing.assert_allclose(drake["mass_matrix"], closed["mass_matrix"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(drake["bias"], closed["bias"], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(
        drake["static_torque"], closed["static_torque"], rtol=1e-12, atol=1e-10
    )
    np.testing.assert_allclose(np.array(drake["torque"]) - friction, closed["torque"], rtol=1e-10)
    np.testing.assert_allclose(drake["tool_position_m"], closed["tool_position_m"], atol=1e-14)
    # And the static torque is the paper's T2s at this pose, by hand.
    p = paper_parameters(design, payload_kg=4.0)
    t2, phi = 0.3, 0.8
    t2s = p.m3 * p.g * (p.l2 * np.cos(t2) + p.c3 * np.sin(phi)) + p.m2 * p.g * p.c2 * np.cos(t2)
    assert drake["static_torque"][1] == pytest.approx(t2s, rel=1e-12)
    assert drake["static_torque"][2] == pytest.approx(p.m3 * p.c3 * p.g * np.sin(phi), rel=1e-12)
    assert paper.static_torque(p, np.array([0, t2, 0.5]))[1] == pytest.approx(t2s, rel=1e-14)


def test_dynamics_table_output(capsys):
    assert main(["dynamics", str(PUMA560), "--q", "0,0.2,1.0"]) == 0
    out = capsys.readouterr().out
    for label in ("mass matrix", "bias", "static torque", "inverse-dynamics", "tool position"):
        assert label in out


def test_parallelogram_motor_torque(tmp_path, capsys):
    data = yaml.safe_load(TRALLFA.read_text())
    data["elbow_actuation"] = "parallelogram"
    path = tmp_path / "para.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["dynamics", str(path), "--q", "0,0.3,0.5", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    tau, u = np.array(report["torque"]), np.array(report["motor_torque"])
    # The elbow motor carries theta3's torque; the shoulder motor the rest of theta2's.
    np.testing.assert_allclose(u, [tau[0], tau[1] - tau[2], tau[2]], rtol=1e-14)


def test_bad_design_exits_2_without_traceback(tmp_path):
    data = yaml.safe_load(TRALLFA.read_text())
    data["link2"]["material"]["density_kg_per_m3"] = -1
    data["waist"]["colour"] = "red"
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    code, _out, err = _run("dynamics", bad, "--q", "0,0,0")
    assert code == 2
    assert "Traceback" not in err
    assert f"{bad}: waist.colour: unknown key" in err
    out_file = tmp_path / "out.urdf"
    code, _, err = _run("export", bad, "--format", "urdf", "-o", out_file)
    assert code == 2 and "Traceback" not in err
    assert not out_file.exists()


@pytest.mark.parametrize(
    "args",
    [
        ["dynamics", str(TRALLFA), "--q", "0,1"],
        ["dynamics", str(TRALLFA), "--q", "a,b,c"],
        ["dynamics", str(TRALLFA), "--q", "0,0,0", "--payload", "-1"],
        ["dynamics", str(TRALLFA), "--q", "0,0,0", "--engine", "magic"],
        ["export", str(TRALLFA), "--format", "step", "-o", "x"],
        ["frobnicate"],
        [],
    ],
)
def test_bad_arguments_exit_2(args):
    code, _, err = _run(*args)
    assert code == 2
    assert "Traceback" not in err


@pytest.mark.parametrize("value", ["paper", "drake", None])
def test_dynamics_old_model_option_names_engine(value):
    """The option of earlier versions, --model, is refused in one line naming --engine
    (the name armopt evaluate uses for the same choice), exit 2, before any work."""
    code, out, err = _run(
        "dynamics", str(TRALLFA), "--q", "0,0,0", "--model", *([value] if value else [])
    )
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "--model is now --engine" in lines[0], err
    assert "Traceback" not in err


def test_export_writes_a_model(tmp_path):
    out = tmp_path / "arm.sdf"
    code, stdout, _ = _run("export", TRALLFA, "--format", "sdf", "-o", out)
    assert code == 0 and out.exists() and "wrote" in stdout
    assert "<sdf" in out.read_text()


def test_export_to_missing_folder_exits_2(tmp_path):
    code, _, err = _run("export", TRALLFA, "--format", "urdf", "-o", tmp_path / "no" / "arm.urdf")
    assert code == 2 and "output folder" in err


def test_validate(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("waist: {}\n")
    code, out, err = _run("validate", TRALLFA, PUMA560)
    assert code == 0 and out.count("OK ") == 2
    code, out, err = _run("validate", TRALLFA, bad)
    assert code == 2 and f"OK {TRALLFA}" in out and f"{bad}: waist.shoulder_offset_m" in err


@pytest.mark.parametrize("command", [[], ["dynamics"], ["export"], ["validate"]])
def test_help_has_an_example(command):
    code, out, _ = _run(*command, "--help")
    assert code == 0 and "example" in out


def test_evaluate_writes_metrics_plots_and_animation(tmp_path):
    task = tmp_path / "short.yaml"
    task.write_text(
        "name: short\ncyclic: false\nsetpoints:\n"
        "  - {name: a, joints_rad: [0.0, 0.2, 0.8], dwell_s: 0.0}\n"
        "  - {name: b, joints_rad: [0.3, 0.3, 0.7], dwell_s: 0.3}\n"
    )
    out = tmp_path / "out"
    code, stdout, err = _run(
        "evaluate",
        TRALLFA,
        "--task",
        task,
        "--controller",
        "pd_gravity_table",
        "--payload",
        "0",
        "4",
        "-o",
        out,
    )
    assert code == 0, err
    assert "tool_error_max_mm" in stdout and "4 kg" in stdout
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["payloads_kg"] == [0.0, 4.0] and not doc["failed"]
    assert doc["metrics"]["tool_error_max_mm"] == max(
        r["tool_error_max_mm"] for r in doc["per_payload"]
    )
    assert "drake" in doc["versions"]
    for name in (
        "metrics.csv",
        "timeseries.csv",
        "gravity_table.csv",
        "tool_paths.png",
        "animation.html",
        "joints_payload_4kg.png",
        "power_payload_0kg.png",
    ):
        assert (out / name).stat().st_size > 1000, name


@pytest.mark.parametrize(
    "args",
    [
        ["--controller", "pid"],
        ["--controller", "mrac", "--payload", "-3"],
        ["--controller", "mrac", "--schedule", "random"],
        ["--controller", "mrac", "--task", "no_such_task"],
    ],
)
def test_evaluate_bad_arguments_exit_2(args):
    base = ["evaluate", str(TRALLFA)] + ([] if "--task" in args else ["--task", "machining_cell"])
    code, _, err = _run(*base, *args)
    assert code == 2 and "Traceback" not in err


def test_evaluate_defaults_to_the_study_files_engine():
    """`armopt evaluate` without --engine runs the batch engine, as a study file without
    `engine` and `armopt.evaluate` do (one default everywhere), and says so in --help."""
    from armopt.evaluation import evaluation_settings
    from design.settings import STUDY_DEFAULT_ENGINE
    from optimisation.cli.evaluate import settings_from
    from optimisation.cli.main import build_parser

    args = build_parser().parse_args(
        ["evaluate", str(TRALLFA), "--task", "machining_cell", "--controller", "sliding_mode"]
    )
    settings = settings_from(args)
    assert settings.engine == STUDY_DEFAULT_ENGINE == "batch"
    assert settings.engine == evaluation_settings().engine
    assert type(settings.controller_settings).__name__ == "SlidingModeSettings"
    code, out, _ = _run("evaluate", "--help")
    assert code == 0 and "default batch" in " ".join(out.split())
