"""Claim 4, reduced: the gravity table's cost shrinks with its resolution (about as h^2),
and a fine table leaves the settled tool where exact compensation does, far inside the
error of a payload the controller does not know.  With the payload in the table (the
paper's Fig. 5 scheme) the settled error is the table's resolution alone: far below the
unmodelled payload's and falling with the resolution."""

import pytest

# About 8-11 s each (a real analysis, reduced): `make test-fast` leaves them out.
pytestmark = pytest.mark.slow


def test_gravity_table_converges_to_exact_compensation(quick_analysis, tmp_path):
    n = quick_analysis("gravity_database", tmp_path)
    check_unmodelled_payload(n)
    check_payload_in_the_table(n)
    for name in ("settled_error_vs_resolution.png", "torque_difference_vs_resolution.png"):
        assert (tmp_path / name).stat().st_size > 1000


def check_unmodelled_payload(n: dict) -> None:
    """The payload left out of the table (and of the exact twin)."""
    payloads = {"trallfa": (0, 10), "puma560": (0, 4)}
    for arm, (p0, p1) in payloads.items():
        # The table's interpolation error grows with its spacing (bilinear: ~h^2).
        for key in ("max_T2s_error_N_m", "max_T3s_error_N_m"):
            assert n[f"{arm}_20deg_{key}"] > 30 * n[f"{arm}_2deg_{key}"]
        assert n[f"{arm}_exact_table_max_error_N_m"] < 0.1 * n[f"{arm}_2deg_max_T2s_error_N_m"]
        for p in (p0, p1):
            coarse = n[f"{arm}_20deg_{p}kg_settled_shift_max_mm"]
            fine = n[f"{arm}_2deg_{p}kg_settled_shift_max_mm"]
            assert coarse > 10 * fine
            assert fine < 0.05  # mm: a 2 deg table is as good as exact compensation
            assert (
                n[f"{arm}_20deg_{p}kg_torque_difference_max_shoulder_N_m"]
                > n[f"{arm}_2deg_{p}kg_torque_difference_max_shoulder_N_m"]
            )
        # With the payload left out, what limits accuracy is the payload, not the table.
        assert (
            n[f"{arm}_exact_{p1}kg_settled_error_max_mm"]
            > 100 * n[f"{arm}_2deg_{p1}kg_settled_shift_max_mm"]
        )
        assert n[f"{arm}_exact_{p0}kg_settled_error_max_mm"] < 0.05
        assert 1.5 < n[f"{arm}_static_shift_order_in_resolution"] < 2.5


def check_payload_in_the_table(n: dict) -> None:
    """The payload held by the table (and by the exact twin): only the resolution is left."""
    for arm, load in (("trallfa", 10), ("puma560", 4)):
        inc = f"{arm}_included_{load}kg"
        unmodelled = n[f"{arm}_exact_{load}kg_settled_error_max_mm"]
        assert n[f"{inc}_unmodelled_settled_error_max_mm"] == unmodelled
        # The exact twin with the payload in its model settles on the set-point.
        assert n[f"{inc}_exact_settled_error_max_mm"] < 0.05
        fine, coarse = n[f"{inc}_2deg_settled_error_max_mm"], n[f"{inc}_20deg_settled_error_max_mm"]
        # Far below the unmodelled payload's error, and falling with the resolution (~h^2).
        assert coarse < 0.1 * unmodelled
        assert fine < 0.05 * coarse
        assert n[f"{inc}_20deg_table_max_error_N_m"] > 30 * n[f"{inc}_2deg_table_max_error_N_m"]
        assert 1.5 < n[f"{inc}_static_shift_order_in_resolution"] < 2.5
