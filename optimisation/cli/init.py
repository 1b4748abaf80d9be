"""`armopt init --design NAME|FILE [--task NAME|FILE] [-o FILE]`: write a working, commented
counterweight study of a preset or a design file, with the default study's servo settings,
as a first study to edit."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

import yaml

from design import ConfigError
from design.loader import ROOT, load_design, resolve_shipped
from design.mass_properties import balancing_counterweight_mass_kg, link_mass_properties
from optimisation.cli.common import add_command, problem

#: The default study, whose evaluation (servo tuning, schedule, engine) a new study copies so
#: that its first run compares designs by the same rules as `make study`.
DEFAULT_STUDY = ROOT / "studies" / "trallfa_counterweight.yaml"
#: The heaviest payload as a share of the arm's static payload capacity (the payload its
#: drives hold at the worst pose of their joint ranges): a sixth leaves most of the torque
#: for the motion and the servo (the PUMA 560's rated 2.5 kg is a sixth of its 15 kg).
PAYLOAD_SHARE = 1.0 / 6.0


def register(sub) -> None:
    cmd = add_command(
        sub,
        "init",
        help="write a first counterweight study for a preset or a design file",
        description="Write a commented study file that runs as written: counterweight mass and "
        "distance and third-link mass of the design, on its machining-cell task, with the "
        "default study's servo settings (each design at the fastest servo its drives allow). "
        "The bounds and payloads are derived from the design and explained in the file.",
        epilog="example:\n  armopt init --design puma560 -o puma_study.yaml\n"
        "  armopt run puma_study.yaml",
    )
    cmd.add_argument("--design", required=True, help="a preset name or a design file")
    cmd.add_argument("--task", help="a shipped task name or a task file (default: the design's)")
    cmd.add_argument(
        "--payload-max",
        type=float,
        help="the heaviest payload, kg (default: a sixth of the arm's static payload capacity)",
    )
    cmd.add_argument("-o", "--out", help="the study file to write (default: NAME_study.yaml)")
    cmd.add_argument("--force", action="store_true", help="overwrite an existing file")
    cmd.set_defaults(func=run)


def _shipped_or_path(value: str, folder: str, out: Path) -> tuple[str, Path]:
    """(what the study writes for ``value``, the file it names): a shipped name as it is, a
    path relative to the study file's folder."""
    path = resolve_shipped(value, Path.cwd() / "_", folder)
    if not path.is_file():
        raise ConfigError([problem(f"--{folder.removesuffix('s')}", value, "no such file")])
    if path.parent == ROOT / "studies" / folder and Path(value).name == value.removesuffix(".yaml"):
        return path.stem, path
    return os.path.relpath(path.resolve(), out.resolve().parent), path


def _task_for(design_name: str) -> str:
    """The shipped machining cell sized for this arm, else the trallfa's."""
    own = ROOT / "studies" / "tasks" / f"machining_cell_{design_name}.yaml"
    return own.stem if own.is_file() else "machining_cell"


def _round_up(x: float, step: float) -> float:
    return math.ceil(x / step - 1e-9) * step


def _numbers(design, payload_max: float | None) -> dict:
    """The study's bounds and payloads, derived from the design (see the file's comments)."""
    from optimisation.metrics.design_metrics import payload_capacity

    capacity = payload_capacity(design)[0]
    p_max = (
        payload_max
        if payload_max is not None
        else max(0.5, 0.5 * round(2 * PAYLOAD_SHARE * capacity))
    )
    l3 = design.link3.length_m
    balance = balancing_counterweight_mass_kg(design, payload_kg=p_max)
    m3 = link_mass_properties(design.link3).mass_kg
    return {
        "capacity": capacity,
        "payloads": [0.0, round(p_max / 2, 3), round(p_max, 3)],
        "cw_max": _round_up(1.25 * balance, 5.0),
        "balance": balance,
        "d_lo": round(0.125 * l3, 3),
        "d_hi": round(0.5 * l3, 3),
        "l3": l3,
        "m3": (round(0.5 * m3, 2), round(2.5 * m3, 2)),
        "m3_now": m3,
    }


def study_text(*, design_ref: str, design, task_ref: str, payload_max: float | None) -> str:
    """The commented study file (YAML text)."""
    n = _numbers(design, payload_max)
    evaluation = yaml.safe_load(DEFAULT_STUDY.read_text(encoding="utf-8"))["evaluation"]
    evaluation["payloads_kg"] = n["payloads"]
    servo = yaml.safe_dump({"evaluation": evaluation}, sort_keys=False, default_flow_style=None)
    name = f"{design.name}_counterweight"
    return f"""\
# A first counterweight study of {design.name}, written by `armopt init`.  Run it with
#   armopt run THIS_FILE --workers 2
# and edit anything below: `armopt validate THIS_FILE` checks it without running it.
#
# The question (the paper's, section 5): how heavy should the third link be, and where and how
# heavy its counterweight?  Each design is compared at the fastest servo its own drives allow
# (tuning max_bandwidth, the default study's servo settings, copied from
# studies/trallfa_counterweight.yaml), with payloads the controller's model does not know.
name: {name}
description: Counterweight mass and distance and third-link mass of {design.name}.
base_design: {design_ref}
variables:
  # 0 to 1.25 x the counterweight that balances the heaviest payload at the preset's
  # distance ({n["balance"]:.1f} kg at {design.counterweight.distance_m:g} m), rounded up to 5 kg.
  - path: counterweight.mass_kg
    bounds: [0.0, {n["cw_max"]:g}]
    grid_points: 3
  # 1/8 to 1/2 of link 3's length ({n["l3"]:g} m) behind the elbow.
  - path: counterweight.distance_m
    bounds: [{n["d_lo"]:g}, {n["d_hi"]:g}]
    grid_points: 3
  # 0.5 to 2.5 x link 3's own mass ({n["m3_now"]:.2f} kg): a uniform density change, so the
  # centroid stays and every inertia scales with the mass.
  - path: link3.mass_kg
    bounds: [{n["m3"][0]:g}, {n["m3"][1]:g}]
    grid_points: 3
task: {task_ref}
# payloads_kg: 0 to the heaviest payload, a sixth of the arm's static payload capacity
# ({n["capacity"]:.1f} kg, the load its drives hold at the worst pose) unless --payload-max gave it.
{servo.rstrip()}
objectives:
  - {{metric: coupling_index_max, direction: minimize}}     # inertial coupling (0: decoupled)
  - {{metric: settled_error_max_mm, direction: minimize}}   # tool error at the stops, mm
  - {{metric: peak_total_power_W, direction: minimize}}     # peak motoring power, W
constraints:
  - {{metric: within_drive_limits, min: 1.0}}   # every drive within its torque-speed envelope
  - {{metric: settled, min: 1.0}}               # the tool at rest by the end of each dwell
sampler: {{kind: grid, seed: 0}}                # 3 x 3 x 3 = 27 cases
# For a search beyond the grid, add:
# optimiser: {{kind: nsga2, population: 32, generations: 3, seed: 4}}
baseline: {{label: the design as it is, overrides: {{}}}}
# The recommended design (the knee) run again on Drake, the reference physics, once per
# payload: a check of the batch engine where it matters.  `designs: front` runs every
# front design there (each Drake run is far slower than a batch-engine case).
verification: {{designs: knee, tolerance: 0.01}}
outputs: {{plots: true, report: true, animation: false}}
"""


def run(args: argparse.Namespace) -> int:
    from design.study import study_from_mapping
    from optimisation.results.files import write_text_atomically
    from optimisation.search.cases import check_study, spec_name_problems

    out = Path(args.out) if args.out else None
    design_ref, design_path = _shipped_or_path(args.design, "designs", out or Path("x"))
    design = load_design(design_path)
    out = out or Path(f"{design.name}_study.yaml")
    if out.exists() and not args.force:
        raise ConfigError([problem("--out", str(out), "exists (give --force to overwrite)")])
    if args.payload_max is not None and not (
        math.isfinite(args.payload_max) and args.payload_max >= 0
    ):
        raise ConfigError([problem("--payload-max", str(args.payload_max), "must be >= 0 kg")])
    if args.task:
        task_ref, _ = _shipped_or_path(args.task, "tasks", out)
    else:
        task_ref = _task_for(design.name)
    text = study_text(
        design_ref=design_ref, design=design, task_ref=task_ref, payload_max=args.payload_max
    )
    # The file must load as written (relative paths from its own folder) before it is written.
    check_study(
        study_from_mapping(
            yaml.safe_load(text), source=str(out), path=out, checks=(spec_name_problems,)
        )
    )
    write_text_atomically(out, text)
    print(f"wrote {out}: run it with `armopt run {out} --workers 2`")
    return 0
