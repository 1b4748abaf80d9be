"""Assemble docs/findings.md from the sections the paper studies' authors keep beside their
figures (docs/findings/<study>/FINDINGS.md), in the order of the paper's claims, with a
verdict table read from each study's findings.json: one line a claim, its verdict (holds /
partly / fails, from the judgements its verdict sentence makes), its key number and its
rule in at most 40 words.  A judgement or a number not found stops the build, naming it.

Run after `armopt run studies/paper/*.yaml`:  .venv/bin/python scripts/build_findings.py
"""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

# This checkout's packages, not whichever checkout the environment installed (a worktree or
# a second clone would otherwise rebuild the other checkout's docs/findings.md).
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from design.loader import ROOT


@dataclass(frozen=True)
class Row:
    """One claim's line: ``judgements``, regular expressions whose first group is a
    judgement of the claim's verdict sentence ("holds", "holds partly", "only partly",
    "fails", "does not hold"; every one must match); ``key``, the key number from the
    findings' numbers; ``rule``, what the verdict is judged under (at most 40 words)."""

    name: str
    title: str
    judgements: tuple[str, ...]
    key: Callable[[dict], str]
    rule: str


ROWS = [
    Row(
        "counterweight_balancing",
        "1. Counterweight balancing makes the arm linear and decoupled",
        (r"^(holds) for a parallelogram elbow", r"(only partly) for a relative elbow"),
        lambda n: (
            f"trallfa coupling index at balance: parallelogram "
            f"{n['trallfa_parallelogram_coupling_at_balance']:.2g}, relative "
            f"{n['trallfa_relative_coupling_at_balance']:.2f}"
        ),
        "The closed form's inertia over the workspace with c3 = 0 for the empty gripper; the "
        "waist's centrifugal torques on the machining cycle, perfect tracking; drives as in "
        "the presets.",
    ),
    Row(
        "heavy_third_link",
        "2. A heavily built third link offsets the gripper load",
        (r"^(fails) under max_bandwidth",),
        lambda n: (
            f"trallfa, 0-10 kg: heaviest link with a feasible servo "
            f"{n['trallfa_bw_0-10kg_heaviest_feasible_factor']:g}x the preset's, best "
            f"{n['trallfa_bw_0-10kg_best_factor']:g}x "
            f"({n['trallfa_bw_0-10kg_best_settled_error_mm']:.2f} mm settled)"
        ),
        "Each link-3 mass (re-balanced) gets its own max_bandwidth servo: the largest w, each "
        "drive up to half its own first resonance, keeping every drive within its limits for "
        "every payload of its range; closed loop, batch engine.",
    ),
    Row(
        "decoupled_waist",
        "3. Decoupling the waist motion smooths the actuator load",
        (r"^(holds|fails|holds partly) \(trallfa / puma560\) at equal cycle time",),
        lambda n: (
            f"trallfa constant-pressure supply at the drive-limited "
            f"{n['trallfa_paced_equal_cycle_time_s']:.2f} s cycle: "
            f"{n['trallfa_paced_decoupled_waist_peak_supply_power_W']:.0f} W decoupled against "
            f"{n['trallfa_paced_simultaneous_peak_supply_power_W']:.0f} W simultaneous"
        ),
        "Both schedules Toppra-paced within each preset's drives (torque margin 0.3) and run "
        "in the slower one's cycle; peak supply by drive type: constant pressure (trallfa, "
        "hydraulic), bus power with and without regeneration (PUMA, electric); closed loop.",
    ),
    Row(
        "gravity_database",
        "4. Gravity compensation by a precomputed database",
        (r"^(holds) on both presets",),
        lambda n: (
            f"trallfa 5 deg table: settled tool within "
            f"{n['trallfa_headline_settled_shift_max_mm']:.2f} mm of exact compensation "
            f"({n['trallfa_headline_payload_error_mm']:.1f} mm from a 10 kg unmodelled payload)"
        ),
        "The PD servo with the table at each resolution against exact gravity compensation, "
        "settled tool error in the dwells; the payload in the table as the paper's Fig. 5 "
        "scheme, and unmodelled beside it.",
    ),
    Row(
        "model_reduction",
        "5. Model reduction cuts the cost of simulation",
        (r"the claim (holds)",),
        lambda n: (
            f"trallfa full (1)-(3) against balanced (13)-(15), vectorised: "
            f"{
                n['trallfa_full_derivative_vectorised_us_per_state']
                / n['trallfa_balanced_derivative_vectorised_us_per_state']:.1f}x the cost"
        ),
        "Each model scored where its assumption holds, by open-loop replay over 0.1 s windows; "
        "cost like for like, every model in numpy from models/paper.py, timed interleaved; "
        "Drake as context.",
    ),
    Row(
        "rival_controllers",
        "6. Rival control strategies",
        (
            r"Sliding mode 'insensitive to parameter variations' (does not hold|holds)",
            r"MRAC adapting to the load (holds partly|does not hold|holds)",
        ),
        lambda n: (
            f"trallfa: plant errors move sliding mode's settled error by "
            f"{n['trallfa_sliding_mode_plant_error_settled_change_mm']:.2f} mm (PD "
            f"{n['trallfa_pd_gravity_table_plant_error_settled_change_mm']:.2f} mm); its "
            f"feed-forward cuts the 10 kg max error to "
            f"{n['trallfa_sliding_mode_payload_10kg_tool_error_max_mm']:.3g} mm (PD "
            f"{n['trallfa_pd_gravity_table_payload_10kg_tool_error_max_mm']:.3g} mm)"
        ),
        "Each law at its own max_bandwidth servo within the drives, each drive up to half its "
        "own resonance; sliding mode Slotine and Li's, with feed-forward; plant errors in link "
        "3, friction, gripper; only settled runs within limits ranked.",
    ),
    Row(
        "coordinated_motion",
        "7. Coordinated against uncoordinated motion",
        (r"^(holds partly)",),
        lambda n: (
            f"trallfa tool path from the joint-interpolated one: uncoordinated "
            f"{n['trallfa_uncoordinated_reference_from_joint_interpolation_mm']:.0f} mm, "
            f"simultaneous "
            f"{n['trallfa_simultaneous_reference_from_joint_interpolation_mm']:.0f} mm"
        ),
        "Planned tool paths against joint interpolation; PD servos tuned Kp = M w^2 at 3-15 "
        "rad/s with computed torque beside; Figure 1's step commands against the planned "
        "profile on the batch engine.",
    ),
]
MAX_RULE_WORDS = 40
WORDS = {"holds": "holds", "holds partly": "partly", "only partly": "partly"}
WORDS |= {"fails": "fails", "does not hold": "fails"}


def verdict_word(row: Row, verdict: str) -> str:
    """holds / partly / fails from the judgements ``row.judgements`` find in ``verdict``:
    all holds, all fails, or else partly."""
    found = []
    for pattern in row.judgements:
        match = re.search(pattern, verdict)
        if match is None:
            raise SystemExit(f"{row.name}: the verdict has no judgement {pattern!r}")
        found.append(WORDS[match.group(1)])
    return found[0] if len(set(found)) == 1 else "partly"


def table_line(row: Row, findings: dict) -> str:
    """The verdict table's line of claim ``row`` from its findings.json."""
    if len(row.rule.split()) > MAX_RULE_WORDS:
        raise SystemExit(f"{row.name}: rule longer than {MAX_RULE_WORDS} words")
    try:
        key = row.key(findings["numbers"])
    except KeyError as missing:
        raise SystemExit(f"{row.name}: findings.json has no number {missing}") from None
    word = verdict_word(row, findings.get("verdict", ""))
    return f"| {row.title} | **{word}** | {key} | {row.rule} |"


HEADER = """# Findings: the paper's conclusions, tested

Each section is produced by a shipped study: `armopt run studies/paper/NAME.yaml` regenerates its
figures and `findings.json` in `docs/findings/NAME/`; every number quoted here is one those files
hold. Both presets are used: `trallfa` (an arm of the paper's kind; every number an assumption,
documented in `studies/designs/trallfa.yaml`) and `puma560` (published parameters, mapped onto
the paper's topology). The tests in `tests/test_analyses/` run each study's reduced version and
assert the direction of its finding. Each line below: the verdict, read from the judgements of
the study's findings.json verdict; its key number; the rule it is judged under. The full verdict
and its numbers are in the claim's section.

| claim | verdict | key number | rule |
|---|---|---|---|
"""


def main() -> None:
    rows, sections = [], []
    for row in ROWS:
        folder = ROOT / "docs" / "findings" / row.name
        rows.append(table_line(row, json.loads((folder / "findings.json").read_text())))
        sections.append((folder / "FINDINGS.md").read_text().strip())
    text = HEADER + "\n".join(rows) + "\n\n" + "\n\n".join(sections) + "\n"
    (ROOT / "docs" / "findings.md").write_text(text)
    print(f"wrote docs/findings.md ({len(text)} characters, {len(sections)} sections)")


if __name__ == "__main__":
    main()
