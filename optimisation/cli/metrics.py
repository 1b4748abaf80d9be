"""`armopt metrics`: the metrics studies can name, with unit and formula."""

from __future__ import annotations

import argparse

from optimisation.cli.common import add_command


def register(sub) -> None:
    cmd = add_command(
        sub,
        "metrics",
        help="list the metrics studies can name",
        description="List every metric of the registry with its unit and formula.",
        epilog="example:\n  armopt metrics\n  armopt metrics --markdown",
    )
    cmd.add_argument(
        "--markdown",
        action="store_true",
        help="print the Markdown table of docs/studies.md's Metrics section",
    )
    cmd.set_defaults(func=run)


def markdown_table() -> str:
    """The metrics as docs/studies.md lists them: one row per metric, name and description."""
    from optimisation.metrics import METRICS

    rows = ["| metric | description |", "|---|---|"]
    for name, metric in METRICS.items():
        text = " ".join(metric.description.split()).replace("|", "\\|")
        rows.append(f"| `{name}` | {text} |")
    return "\n".join(rows)


def run(args: argparse.Namespace) -> int:
    from optimisation.metrics import METRICS

    if args.markdown:
        print(markdown_table())
        return 0
    for name, metric in METRICS.items():
        print(f"{name}  [{metric.unit or '1'}]  ({metric.family})\n    {metric.description}")
    return 0
