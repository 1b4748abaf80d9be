"""Print the headline metrics of the trallfa preset, without and with a balancing
counterweight, for each controller at payloads 0, 5 and 10 kg (closed-loop simulation).

Run: .venv/bin/python scripts/trallfa_metrics.py > docs/trallfa_metrics.md
"""

from __future__ import annotations

from dataclasses import replace

from design import balanced, load_design
from design.loader import ROOT
from design.settings import EvaluationSettings
from design.task import load_task
from models.controllers import CONTROLLERS
from optimisation.evaluation import evaluate
from optimisation.metrics import per_payload_metrics

COLUMNS = [
    "coupling_index_max",
    "tool_error_max_mm",
    "settled_error_max_mm",
    "settled_error_static_mm",
    "peak_total_power_W",
    "energy_per_cycle_J",
    "peak_torque_shoulder_N_m",
    "peak_bending_stress_link2_Pa",
    "payload_deflection_max_mm",
]


def main() -> None:
    base = load_design(ROOT / "studies/designs/trallfa.yaml")
    base = replace(base, counterweight=replace(base.counterweight, distance_m=0.3))
    task = load_task(ROOT / "studies/tasks/machining_cell.yaml")
    designs = {
        "no counterweight": base,
        "counterweight balancing 5 kg": balanced(base, payload_kg=5.0),
    }
    print("| design | controller | payload kg | " + " | ".join(COLUMNS) + " |")
    print("|" + "---|" * (3 + len(COLUMNS)))
    for label, design in designs.items():
        for controller in CONTROLLERS:
            ev = evaluate(
                design,
                task,
                EvaluationSettings(controller=controller, payloads_kg=(0.0, 5.0, 10.0)),
            )
            for row in per_payload_metrics(ev):
                cells = [f"{row[c]:.4g}" if c in row else "failed" for c in COLUMNS]
                print(
                    f"| {label} | {controller} | {row['payload_kg']:g} | "
                    + " | ".join(cells)
                    + " |"
                )


if __name__ == "__main__":
    main()
