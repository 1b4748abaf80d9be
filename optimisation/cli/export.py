"""`armopt export DESIGN --format urdf|sdf -o FILE`: the arm as a model file."""

from __future__ import annotations

import argparse
from pathlib import Path

from design import ConfigError, load_design
from optimisation.cli.common import add_command, non_negative_kg, problem
from optimisation.results.files import write_text_atomically


def register(sub) -> None:
    cmd = add_command(
        sub,
        "export",
        help="write the arm as URDF or SDFormat",
        description="Write the arm (counterweight, gripper and payload as links; joint limits; "
        "drives) as a model file that Drake and other tools load.",
        epilog="example:\n"
        "  armopt export studies/designs/trallfa.yaml --format urdf -o trallfa.urdf",
    )
    cmd.add_argument("design", help="design YAML file")
    cmd.add_argument("--format", choices=("urdf", "sdf"), required=True)
    cmd.add_argument("-o", "--output", required=True, metavar="FILE")
    cmd.add_argument("--payload", type=non_negative_kg, metavar="KG", help="payload mass, kg")
    cmd.set_defaults(func=run)


def check_output_file(out: Path) -> None:
    """Refuse, before building the plant, an -o that is a folder or lies in no folder."""
    if out.is_dir():
        reason = f"is a folder; give a file name such as {out / 'arm.urdf'}"
        raise ConfigError([problem(str(out), "-o", reason)])
    if not out.parent.is_dir():
        reason = (
            f"the output folder {out.parent} is a file"
            if out.parent.exists()
            else "the output folder does not exist"
        )
        raise ConfigError([problem(str(out), "-o", reason)])


def run(args: argparse.Namespace) -> int:
    """Check the design's name and the output path, export, write with the umask's mode."""
    from models.export import export_model, name_problem

    design = load_design(args.design)
    reason = name_problem(design.name)
    if reason:
        raise ConfigError([problem(args.design, "name", reason)])
    out = Path(args.output)
    check_output_file(out)
    text = export_model(design, fmt=args.format, payload_kg=args.payload)
    write_text_atomically(out, text)
    print(f"wrote {out} ({args.format}, {len(text)} bytes)")
    return 0
