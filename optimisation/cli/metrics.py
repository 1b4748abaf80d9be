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
        epilog="example:\n  armopt metrics",
    )
    cmd.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from optimisation.metrics import METRICS

    for name, metric in METRICS.items():
        print(f"{name}  [{metric.unit or '1'}]  ({metric.family})\n    {metric.description}")
    return 0
