"""The errata's evidence re-runs: the sympy derivation matches every corrected form."""

import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "docs" / "derive_paper_equations.py"


@pytest.mark.slow  # sympy re-derives every equation (about 4 CPU-s)
def test_derivation_script_confirms_the_corrected_forms():
    pytest.importorskip("sympy")
    proc = subprocess.run(
        [sys.executable, str(SCRIPT)], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "YES" in proc.stdout
