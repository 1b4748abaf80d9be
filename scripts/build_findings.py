"""Assemble docs/findings.md from the sections the paper studies' authors keep beside their
figures (docs/findings/<study>/FINDINGS.md), in the order of the paper's claims, with a
verdict table read from each study's findings.json.

Run after `armopt run studies/paper/*.yaml`:  .venv/bin/python scripts/build_findings.py
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

# This checkout's packages, not whichever checkout the environment installed (a worktree or
# a second clone would otherwise rebuild the other checkout's docs/findings.md).
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from design.loader import ROOT

ORDER = [
    ("counterweight_balancing", "1. Counterweight balancing makes the arm linear and decoupled"),
    ("heavy_third_link", "2. A heavily built third link offsets the gripper load"),
    ("decoupled_waist", "3. Decoupling the waist motion smooths the actuator load"),
    ("gravity_database", "4. Gravity compensation by a precomputed database"),
    ("model_reduction", "5. Model reduction cuts the cost of simulation"),
    ("rival_controllers", "6. Rival control strategies"),
    ("coordinated_motion", "7. Coordinated against uncoordinated motion"),
]

HEADER = """# Findings: the paper's conclusions, tested

Each section is produced by a shipped study: `armopt run studies/paper/NAME.yaml` regenerates its
figures and `findings.json` in `docs/findings/NAME/`; every number quoted here is one those files
hold. Both presets are used: `trallfa` (an arm of the paper's kind; every number an assumption,
documented in `studies/designs/trallfa.yaml`) and `puma560` (published parameters, mapped onto
the paper's topology). The tests in `tests/test_analyses/` run each study's reduced version and
assert the direction of its finding.

| claim | study | verdict (from the study's findings.json) |
|---|---|---|
"""


def main() -> None:
    rows, sections = [], []
    for name, title in ORDER:
        folder = ROOT / "docs" / "findings" / name
        findings = json.loads((folder / "findings.json").read_text())
        verdict = findings.get("verdict", "").replace("|", "/")
        rows.append(f"| {title} | `studies/paper/{name}.yaml` | {verdict} |")
        sections.append((folder / "FINDINGS.md").read_text().strip())
    text = HEADER + "\n".join(rows) + "\n\n" + "\n\n".join(sections) + "\n"
    (ROOT / "docs" / "findings.md").write_text(text)
    print(f"wrote docs/findings.md ({len(text)} characters, {len(sections)} sections)")


if __name__ == "__main__":
    main()
