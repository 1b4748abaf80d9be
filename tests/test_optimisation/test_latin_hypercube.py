"""The Latin hypercube of the lhs sampler and of NSGA-II's first generation
(optimisation/search/cases.py's ``latin_hypercube``): scipy's LatinHypercube to the bit,
so studies keep their cases, without a run importing scipy.stats."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy.stats import qmc

from design.loader import ROOT
from optimisation.search.cases import latin_hypercube


@pytest.mark.parametrize(("d", "n", "seed"), [(1, 1, 0), (2, 3, 1), (3, 10, 7), (5, 64, 123)])
def test_the_hypercube_is_scipys_to_the_bit(d, n, seed):
    expected = qmc.LatinHypercube(d, seed=seed).random(n)
    assert np.array_equal(latin_hypercube(d, n, seed), expected)


def test_a_study_run_does_not_import_scipy_stats(tmp_path):
    """The smoke study's NSGA-II start (its Latin hypercube) in a fresh process."""
    code = (
        "import sys\n"
        "from design.study import load_study\n"
        "from optimisation.search.nsga2 import initial_population\n"
        "initial_population(load_study('studies/smoke.yaml'))\n"
        "print('scipy.stats' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.strip() == "False", (out.stdout, out.stderr)
