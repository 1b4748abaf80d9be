"""The gravity table (models/gravity_table.py) against the paper's closed-form torques."""

import numpy as np
import pytest
from helpers.factories import preset

from design import paper_parameters
from models import paper
from models.gravity_table import (
    build_gravity_table,
    gravity_table_from_design,
    interpolation_error_N_m,
)
from models.plant import build_arm_plant


def _max_second_derivatives(spans, exact):
    """max |d2T/dtheta2^2| and max |d2T/dtheta3^2| (T2s, T3s) over the table's span: the
    closed form by central differences (h = 1e-3, error ~1e-7 relative) on an 801^2 grid,
    which misses the maxima of these sinusoids by < 1e-5 relative (spacing <= 6 mrad)."""
    (span2, span3), h = spans, 1e-3
    a, b = np.meshgrid(np.linspace(*span2, 801), np.linspace(*span3, 801), indexing="ij")

    def t(da, db):
        return exact(np.stack([np.zeros_like(a), a + da, b + db], -1))[..., 1:]

    centre = t(0.0, 0.0)
    d22 = (t(h, 0.0) - 2.0 * centre + t(-h, 0.0)) / h**2
    d33 = (t(0.0, h) - 2.0 * centre + t(0.0, -h)) / h**2
    return np.abs(d22).max(axis=(0, 1)), np.abs(d33).max(axis=(0, 1))


@pytest.fixture(scope="module", params=["trallfa", "puma560"])
def arm(request):
    """(plant, context, (theta2 span, theta3 span), exact closed form, max second derivatives)."""
    design = preset(request.param)
    plant = build_arm_plant(design=design)
    spans = tuple(
        (d.position_min_rad, d.position_max_rad)
        for d in (design.drives.shoulder, design.drives.elbow)
    )
    p = paper_parameters(design)

    def exact(q):
        return paper.static_torque(p, q)

    context = plant.plant.CreateDefaultContext()
    return plant, context, spans, exact, _max_second_derivatives(spans, exact)


def _table(arm, resolution_deg):
    plant, context, (span2, span3), *_ = arm
    return build_gravity_table(
        plant,
        context,
        theta2_range_rad=span2,
        theta3_range_rad=span3,
        resolution_rad=np.radians(resolution_deg),
    )


def test_table_is_exact_at_its_nodes(arm):
    exact = arm[3]
    db = _table(arm, 5.0)
    a, b = np.meshgrid(db.theta2_rad, db.theta3_rad, indexing="ij")
    nodes = np.stack([np.zeros_like(a), a, b], -1)
    truth = exact(nodes)
    scale = np.abs(truth).max()
    np.testing.assert_allclose(db.t2s_N_m, truth[..., 1], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(db.t3s_N_m, truth[..., 2], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(db(nodes), truth, rtol=0, atol=1e-12 * scale)
    for q in nodes.reshape(-1, 3)[::7]:
        np.testing.assert_allclose(db.at(q), exact(q), rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("resolution_deg", [10.0, 5.0, 2.0])
def test_bilinear_error_is_within_the_interpolation_bound(arm, resolution_deg):
    """|T - T_db| <= (h2^2 max|T_22| + h3^2 max|T_33|) / 8 for bilinear interpolation, and
    for these sinusoidal torques the bound is nearly attained (measured 0.992-0.9997 of it)."""
    *_, exact, (d22, d33) = arm
    db = _table(arm, resolution_deg)
    h2, h3 = db.resolution_rad
    bound = (h2**2 * d22 + h3**2 * d33) / 8.0
    err = interpolation_error_N_m(db, exact)
    measured = np.array([err["max_T2s_error_N_m"], err["max_T3s_error_N_m"]])
    assert np.all(measured <= bound), (measured, bound)
    assert np.all(measured > 0.5 * bound), (measured, bound)


def test_error_falls_fourfold_when_the_resolution_halves(arm):
    """Second order: the RMS error scales as h^2 (h is the actual node spacing, which
    only roughly halves since each axis spans its range with a whole number of cells)."""
    exact = arm[3]
    previous = None
    for resolution_deg in (8.0, 4.0, 2.0):
        db = _table(arm, resolution_deg)
        err = interpolation_error_N_m(db, exact)
        rms = np.array([err["rms_T2s_error_N_m"], err["rms_T3s_error_N_m"]])
        h = np.array(db.resolution_rad)
        if previous is not None:
            ratio = previous[0] / rms
            np.testing.assert_allclose(ratio, (previous[1] / h) ** 2, rtol=0.05)
            assert np.all(ratio > 3.5)
        previous = (rms, h)


def test_at_equals_call_for_single_poses(arm):
    """The scalar fast path matches the vectorised interpolation, inside the grid, on its
    nodes and edges, and where both extrapolate the edge cells outside it."""
    span2, span3 = arm[2]
    db = _table(arm, 5.0)
    rng = np.random.default_rng(5)
    inside = np.column_stack(
        [rng.uniform(-3, 3, 300), rng.uniform(*span2, 300), rng.uniform(*span3, 300)]
    )
    # Outside the grid: each angle in a 0.3 rad band below or above its span.
    band = rng.uniform(0.0, 0.3, (2, 100)) * rng.choice([-1.0, 1.0], (2, 100))
    outside = np.column_stack(
        [
            np.zeros(100),
            np.where(band[0] < 0, span2[0], span2[1]) + band[0],
            np.where(band[1] < 0, span3[0], span3[1]) + band[1],
        ]
    )
    edges = np.array(
        [
            [0.0, span2[0], span3[0]],
            [0.0, span2[1], span3[1]],
            [0.0, *db.theta2_rad[3:4], *db.theta3_rad[5:6]],
        ]
    )
    poses = np.vstack([inside, outside, edges])
    batch = db(poses)
    scale = max(np.abs(db.t2s_N_m).max(), np.abs(db.t3s_N_m).max())
    for q, expected in zip(poses, batch):
        np.testing.assert_allclose(db.at(q), expected, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(db(q), expected, rtol=0, atol=1e-12 * scale)
    assert np.all(batch[:, 0] == 0.0)


def test_a_lookup_converts_only_the_rows_it_reads():
    """A fine table ("exact" compensation: 0.1 deg, millions of nodes) is not converted to
    Python floats whole for the scalar path: a lookup reads two rows of each table and
    converts those alone, and gives what the vectorised interpolation gives."""
    design = preset("trallfa")
    span2, span3 = ((d.position_min_rad, d.position_max_rad) for d in design.drives.as_tuple()[1:])
    db = gravity_table_from_design(
        design,
        payload_kg=0.0,
        theta2_range_rad=span2,
        theta3_range_rad=span3,
        resolution_rad=np.radians(0.1),
    )
    q = np.array([0.0, 0.3 * span2[0] + 0.7 * span2[1], 0.6 * span3[0] + 0.4 * span3[1]])
    scale = max(np.abs(db.t2s_N_m).max(), np.abs(db.t3s_N_m).max())
    np.testing.assert_allclose(db.at(q), db(q), rtol=0, atol=1e-12 * scale)
    assert db.t2s_N_m.size > 10**6
    assert [len(rows) for rows in db._float_grids[2:]] == [2, 2]


def test_the_same_parameters_get_the_last_table_again_read_only():
    """The controller's table depends on the design through its paper parameters alone:
    built again for the same ones (an evaluation's model and each payload run's) it is the
    last table, not a copy, and read-only, since every model holding it shares it; another
    payload gets its own."""
    design = preset("puma560")
    spans = {
        "theta2_range_rad": (-1.0, 1.0),
        "theta3_range_rad": (-2.0, 0.5),
        "resolution_rad": np.radians(0.25),
    }
    first = gravity_table_from_design(design, payload_kg=2.0, **spans)
    assert gravity_table_from_design(design, payload_kg=2.0, **spans) is first
    assert not first.t2s_N_m.flags.writeable and not first.t3s_N_m.flags.writeable
    other = gravity_table_from_design(design, payload_kg=3.0, **spans)
    assert other is not first and not np.array_equal(other.t2s_N_m, first.t2s_N_m)


@pytest.mark.parametrize("name", ["trallfa", "puma560"])
def test_the_closed_form_table_is_the_drake_plants(name):
    """The controller's table (gravity_table_from_design: the closed form, no Drake plant)
    equals the one tabulated on the design's Drake plant (build_gravity_table) to 1e-12 of
    its largest torque, node for node, with a payload and at a fine resolution."""
    from models.gravity_table import gravity_table_from_design

    design = preset(name)
    plant = build_arm_plant(design=design, payload_kg=4.0)
    spans = {
        f"{k}_range_rad": (d.position_min_rad, d.position_max_rad)
        for k, d in (("theta2", design.drives.shoulder), ("theta3", design.drives.elbow))
    }
    resolution = np.radians(1.5)
    drake = build_gravity_table(
        plant, plant.plant.CreateDefaultContext(), resolution_rad=resolution, **spans
    )
    closed = gravity_table_from_design(design, payload_kg=4.0, resolution_rad=resolution, **spans)
    np.testing.assert_array_equal(closed.theta2_rad, drake.theta2_rad)
    np.testing.assert_array_equal(closed.theta3_rad, drake.theta3_rad)
    for got, expected in ((closed.t2s_N_m, drake.t2s_N_m), (closed.t3s_N_m, drake.t3s_N_m)):
        scale = np.abs(expected).max()
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12 * scale)
        assert scale > 10.0


def test_tables_sharing_joint_ranges_share_the_grid_and_keep_their_torques():
    """gravity_table_from_design takes a grid's nodes and their trigonometry once for every
    table whose joints share the ranges: two tables (two payloads) share the node arrays,
    which are read-only, and each table is still paper.static_torque of its own arm at
    every node, to the bit."""
    from models.gravity_table import gravity_table_from_design

    design = preset("trallfa")
    spans = {
        f"{k}_range_rad": (d.position_min_rad, d.position_max_rad)
        for k, d in (("theta2", design.drives.shoulder), ("theta3", design.drives.elbow))
    }
    payloads = (2.0, 6.0)
    tables = [gravity_table_from_design(design, payload_kg=m, **spans) for m in payloads]
    assert tables[0].theta2_rad is tables[1].theta2_rad
    assert not tables[0].theta2_rad.flags.writeable
    assert not np.array_equal(tables[0].t2s_N_m, tables[1].t2s_N_m)
    for m, table in zip(payloads, tables):
        a, b = np.meshgrid(table.theta2_rad, table.theta3_rad, indexing="ij")
        q = np.stack([np.zeros(a.size), a.ravel(), b.ravel()], -1)
        tau = paper.static_torque(paper_parameters(design, payload_kg=m), q)
        assert np.array_equal(table.t2s_N_m, tau[:, 1].reshape(a.shape))
        assert np.array_equal(table.t3s_N_m, tau[:, 2].reshape(a.shape))
