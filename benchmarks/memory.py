"""Peak memory of a closed-loop sweep against its number of designs (`make bench-memory`).

Each size runs in a fresh process: the default study (trallfa_counterweight) switched to
``fidelity: closed_loop`` on the batch engine, its grid replaced by a Latin hypercube of N
designs, run by `armopt sweep` in one worker process, recording cases.csv as a real study
does (no plots, report or verification).  The child prints its peak resident set size
(VmHWM, /proc/self/status) when the sweep ends; memory is flat in N when that figure does
not grow with N.  10,000 designs take several minutes, which is why this is not in
`make bench`.

    python -m benchmarks.memory            # 1,000 and 10,000 designs
    python -m benchmarks.memory 200 2000   # other sizes
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from design.loader import ROOT

SIZES = (1_000, 10_000)


def study_file(n: int, folder: Path) -> Path:
    """The default study as a closed-loop, batch-engine sweep of ``n`` LHS designs."""
    spec = yaml.safe_load((ROOT / "studies/trallfa_counterweight.yaml").read_text())
    spec["name"] = f"memory_{n}"
    spec["base_design"] = str(ROOT / "studies" / spec["base_design"])
    spec["evaluation"].update(fidelity="closed_loop", engine="batch")
    # Metrics defined at both fidelities, so the study is valid at closed_loop.
    spec["objectives"] = [
        {"metric": "coupling_index_max", "direction": "minimize"},
        {"metric": "tool_error_max_mm", "direction": "minimize"},
        {"metric": "peak_total_power_W", "direction": "minimize"},
    ]
    spec["sampler"] = {"kind": "lhs", "samples": n, "seed": 0}
    spec.pop("optimiser", None)
    spec.pop("baseline", None)
    spec["verification"] = {"designs": "none"}
    spec["outputs"] = {"plots": False, "report": False, "animation": False}
    path = folder / f"memory_{n}.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def _peak_rss_bytes() -> int:
    """This process's peak resident set size (VmHWM), bytes."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024
    raise RuntimeError("no VmHWM in /proc/self/status")


def _child(study: str, out: str) -> None:
    """Run the sweep in this process and print its peak RSS and case count as JSON."""
    from optimisation.cli.main import main

    t0 = time.perf_counter()
    code = main(["sweep", study, "--workers", "1", "--out", out])
    seconds = time.perf_counter() - t0
    with open(Path(out) / "cases.csv") as f:
        rows = sum(1 for _ in f) - 1
    print(json.dumps({"code": code, "rows": rows, "s": seconds, "rss": _peak_rss_bytes()}))


def measure(n: int) -> dict:
    """Peak RSS (bytes), rows written and seconds of an ``n``-design sweep, in a fresh process."""
    with tempfile.TemporaryDirectory() as tmp:
        study = study_file(n, Path(tmp))
        out = Path(tmp) / "results"
        proc = subprocess.run(
            [sys.executable, "-m", "benchmarks.memory", "--child", str(study), str(out)],
            capture_output=True,
            text=True,
            cwd=ROOT,
            check=True,
        )
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv: list[str]) -> None:
    if argv[:1] == ["--child"]:
        _child(argv[1], argv[2])
        return
    sizes = [int(a) for a in argv] or list(SIZES)
    print("closed-loop sweep (batch engine, 1 worker), peak resident set size:")
    print("| designs | rows | wall s | designs/s | peak RSS MiB |\n|---|---|---|---|---|")
    results = {n: measure(n) for n in sizes}
    for n, r in results.items():
        rate = n / r["s"]
        print(f"| {n:,} | {r['rows']:,} | {r['s']:.0f} | {rate:.1f} | {r['rss'] / 2**20:.0f} |")
    first, last = results[sizes[0]], results[sizes[-1]]
    print(
        f"peak RSS at {sizes[-1]:,} / at {sizes[0]:,} designs: {last['rss'] / first['rss']:.3f} "
        f"(designs x{sizes[-1] / sizes[0]:g})"
    )


if __name__ == "__main__":
    main(sys.argv[1:])
