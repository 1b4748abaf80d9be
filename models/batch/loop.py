"""The whole closed loop compiled: one numba kernel runs a chunk of runs through the cycle.

The sampled-data loop of models/simulation.py's Drake diagram, the batch engine's
(models/batch/engine.py) only loop: per run (runs are independent, each with its own
wall clock), the events in Drake's order (the initialization update, log sample 0 and
the watchdog at t = 0, then at each grid step the periodic update if one falls there,
the plant over the step cut at the run's end, the log and the watchdog at the step's
end), with

* the law at the controller rate (``LAWS``: the gravity table's bilinear interpolation
  inside the kernel, as models/batch/gravity.py looks it up), saturated at the drives'
  torque-speed envelope at the sampled speed (models/drives.py's ``TorqueEnvelope``) and
  held (zero-order hold), the joint torque B u clamped at the plant's effort limits;
* the plant's Runge-Kutta substeps (models/batch/kernel.py's ``step_run``: the closed form
  of models/batch/scalar.py, the same source numpy runs) and the energy meter;
* the watchdog's tests (models/batch/watchdog.py) at its period, which stop a failing run
  with a status code the caller turns into watchdog.reason's reason, (``stop_at_saturation``)
  within_limits' torque test at the log's samples, which stops a run the same way, and
  (``max_wall_time_s``) the run's wall clock every ``CLOCK_WATCHES`` watchdog samples
  (``_monotonic_s``);
* running peaks at every controller sample (and every log sample): |u|, the motoring power
  max(u y', 0) per drive and summed, and |y'|, where the 10 ms log under-reads them;
* the time series only when log arrays with the runs' rows are given; with a summary,
  what the metrics would read of them folded at the log's samples instead
  (models/batch/log_summary.py), so that a study's runs need none.

The run's arrays are the engine's (``_RunArrays``); ``run_chunk`` packs them and unpacks the
outcome.  Compiled on first use and cached beside this file.
"""

from __future__ import annotations

import math
import sys

import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from models import run_summary as summary_arrays
from models.batch import peaks as columns
from models.batch import scalar
from models.batch.compiled import (
    called,
    inlined,
    inlined_callable,
    ir_inlined,
    runtime,
    unreferenced_kernel,
)
from models.batch.kernel import _mass_and_bias, joint_frictions, step_run
from models.batch.log_summary import (
    ANGLES,
    DEFLECTION_WIDTH,
    _envelope_bounds,
    _inverse,
    _tool_offset,
    close_log_summary,
    fold_log_sample,
    reference_angles,
)
from models.batch.log_summary import available_torque as _available
from models.batch.reaction_kernel import WIDTH, reactions_of_pose
from models.drive_limits import LIMIT_TOLERANCE

#: The laws the kernel runs, by models/controllers.py's name, and their codes in it.
LAWS = {"pd_gravity_table": 0, "computed_torque": 1, "sliding_mode": 2, "mrac": 3}

#: The kernel's code of sliding_mode with ``sliding_feedforward`` (Slotine and Li's law);
#: 2 is the report's law with the gravity table only (``law_code``).
SLIDING_FEEDFORWARD = 4

#: Columns of a run's law parameters (``law_parameters``): Kp, Kd (3 each), B and B^-1
#: (row-major), then the law's own from _LAW: computed torque's w (3, per drive), z, the
#: believed model's 12 coefficients and 9 friction values; sliding mode's C (3), U1 (3),
#: U2 (3), phi (3), with ``sliding_feedforward`` then the believed model's coefficients and
#: friction too; mrac's lambda (3), adaptation rate, error scale, initial gains (9) and
#: acceleration limits (3).
_KP, _KD, _B, _B_INV, _LAW = 0, 3, 6, 15, 24

#: Watchdog outcomes: the run finished, or the first test it failed (scalar.py's), or
#: (``stop_at_saturation``) a drive at its envelope at a log sample, or its wall-clock
#: budget spent.
FINISHED, NON_FINITE, TOO_FAST, STRAYED, SATURATED, LATE = (
    scalar.FINISHED,
    scalar.NON_FINITE,
    scalar.TOO_FAST,
    scalar.STRAYED,
    scalar.SATURATED,
    scalar.LATE,
)

#: Columns of the accumulators (models/run_summary.py).
_S_SUM_U2, _S_WORK, _S_TOOL_MAX, _S_TOOL_SUM2, _S_SUPPLY_MAX = (
    summary_arrays.SUM_U2,
    summary_arrays.WORK,
    summary_arrays.TOOL_MAX,
    summary_arrays.TOOL_SUM2,
    summary_arrays.SUPPLY_MAX,
)
_S_FORCE, _S_MOMENT, _S_BENDING = (
    summary_arrays.FORCE,
    summary_arrays.MOMENT,
    summary_arrays.BENDING,
)
_S_MARGIN, _S_WITHIN, _S_COUNT, _S_LAST_P, _S_LAST_T = (
    summary_arrays.MARGIN,
    summary_arrays.WITHIN,
    summary_arrays.COUNT,
    summary_arrays.LAST_P,
    summary_arrays.LAST_T,
)

#: Columns of the peaks array (models/batch/peaks.py).
PEAK_TORQUE, PEAK_POWER, PEAK_TOTAL_POWER, PEAK_SPEED, PEAK_NET_POWER, PEAK_COLUMNS = (
    columns.TORQUE,
    columns.POWER,
    columns.TOTAL_POWER,
    columns.SPEED,
    columns.NET_POWER,
    columns.COLUMNS,
)

_pd = inlined(scalar.pd)
_ct_acceleration = inlined(scalar.computed_torque_acceleration)
_sliding_ratios = inlined(scalar.sliding_ratios)
_sliding_torque = inlined(scalar.sliding_torque)
_sliding_layer_ratio = inlined(scalar.sliding_layer_ratio)
_slotine_li_torque = inlined(scalar.slotine_li_torque)
_mrac_torque = inlined(scalar.mrac_torque)
_mrac_rates = inlined(scalar.mrac_rates)
_bilinear = inlined(scalar.bilinear)
_distance = ir_inlined(scalar.distance)
_below_envelope = inlined(scalar.below_envelope)
_watchdog_status = inlined(scalar.watchdog_status)


@intrinsic
def _borrowed(typingctx, array):
    """The array without its memory's reference count (a null meminfo): the view the
    kernel's hot loop works on, each binding of which in an inlined helper would
    otherwise count a reference with an atomic add (NRT_incref), the loop's largest
    cost.  Safe only while the array it borrows from is alive: the kernel's arguments
    and buffers are, for the whole call."""

    def codegen(context, builder, signature, args):
        source = context.make_array(signature.args[0])(context, builder, value=args[0])
        view = context.make_array(signature.return_type)(context, builder)
        for name in ("nitems", "itemsize", "data", "shape", "strides"):
            setattr(view, name, getattr(source, name))
        view.meminfo = cgutils.get_null_value(view.meminfo.type)
        view.parent = cgutils.get_null_value(view.parent.type)
        return view._getvalue()

    if not isinstance(array, types.Array):
        return None
    return array(array), codegen


#: POSIX's CLOCK_MONOTONIC, the clock time.perf_counter reads on Linux.
_CLOCK_MONOTONIC = 6 if sys.platform == "darwin" else 1


@intrinsic
def _monotonic_s(typingctx):
    """The monotonic clock (s) from libc's clock_gettime, called by name from the compiled
    code: a wall-clock budget read inside the loop, which keeps the kernel cacheable (a
    ctypes function pointer would not be)."""

    def codegen(context, builder, signature, args):
        i32, i64, f64 = ir.IntType(32), ir.IntType(64), ir.DoubleType()
        spec = cgutils.alloca_once(builder, ir.LiteralStructType([i64, i64]))  # timespec
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(i32, [i32, spec.type]), "clock_gettime"
        )
        builder.call(fn, [ir.Constant(i32, _CLOCK_MONOTONIC), spec])
        s, ns = (builder.load(cgutils.gep_inbounds(builder, spec, 0, i)) for i in (0, 1))
        fraction = builder.fmul(builder.sitofp(ns, f64), ir.Constant(f64, 1e-9))
        return builder.fadd(builder.sitofp(s, f64), fraction)

    return types.float64(), codegen


#: The wall-clock budget is read every this many watchdog samples (and at t = 0): a read
#: costs about as much as a tenth of a grid step, so the budget's test stays cheap.
CLOCK_WATCHES = 10


@called
def _with_deadline(limits):
    """The kernel's ``limits`` for a run starting now: its wall-clock budget (s, limits[4])
    made a deadline on ``_monotonic_s``'s clock (inf: none, the clock not read)."""
    budget = limits[4]
    deadline = _monotonic_s() + budget if budget < math.inf else budget
    return (limits[0], limits[1], limits[2], limits[3], deadline, limits[5])


@inlined
def _late(limits, k):
    """Whether the run is past its deadline (``_with_deadline``) at grid step k, the clock
    read when k is a multiple of limits[5]; an infinite deadline never reads it."""
    return limits[4] < math.inf and k % limits[5] == 0 and _monotonic_s() > limits[4]


@inlined
def _borrowed_tables(g):
    """The gravity tables' arrays (``_gravity``'s ``g``), each ``_borrowed``."""
    return (
        _borrowed(g[0]),
        _borrowed(g[1]),
        _borrowed(g[2]),
        _borrowed(g[3]),
        _borrowed(g[4]),
        _borrowed(g[5]),
        _borrowed(g[6]),
    )


@inlined_callable
def _cell(angle, origin, step, size):
    """GravityTables._cell for one angle: floor((angle - origin) / step) clamped to
    [0, size - 2], a NaN angle in cell 0.  The rounded quotient's floor is the exact one
    that ``//`` gives (by fmod, several times slower) unless the quotient lies within
    rounding of a whole number, where ``//`` decides."""
    x = angle - origin
    quotient = x / step
    cell = np.floor(quotient)
    if not 1e-9 < quotient - cell < 1.0 - 1e-9:  # NaN too
        cell = x // step
    if not cell >= 0.0:  # below the grid, or NaN (numpy's fmax sends NaN to 0)
        cell = 0.0
    if cell > size - 2:
        cell = size - 2
    return int(cell)


@inlined
def _gravity(g, r, q, out):
    """GravityTables.at for run r at pose q: (0, T2s, T3s) into ``out`` (N m); ``g`` is
    (nodes2, nodes3, torques, table, size, origin, step)."""
    i, u = gravity_axis(g, r, runtime(0), q[1])
    k, w = gravity_axis(g, r, runtime(1), q[2])
    gravity_blend(g, r, i, k, u, w, out)


@inlined
def gravity_axis(g, r, axis, angle):
    """Run r's table along ``axis`` (0: theta2, 1: theta3) at ``angle`` (rad): its cell
    (``_cell``) and the angle's fraction of the cell, as ``_gravity`` takes them."""
    nodes, origin, step, size = g[0] if axis == 0 else g[1], g[5], g[6], g[4]
    j = g[3][r]
    cell = _cell(angle, origin[r, axis], step[r, axis], size[r, axis])
    return cell, (angle - nodes[j, cell]) / step[r, axis]


@inlined
def gravity_blend(g, r, i, k, u, w, out):
    """Run r's table in cell (i, k) at fractions (u, w) (``gravity_axis``): (0, T2s, T3s)
    into ``out`` (N m), scalar.py's bilinear blend."""
    torques, j = g[2], g[3][r]
    out[0] = 0.0
    for m in range(2):
        out[m + 1] = _bilinear(
            u,
            w,
            torques[j, i, k, m],
            torques[j, i + 1, k, m],
            torques[j, i, k + 1, m],
            torques[j, i + 1, k + 1, m],
        )


@inlined
def _saturate(u, v, B, envelope, active):
    """TorqueEnvelope.saturate of one run in place on u (scalar.envelope_bounds at the
    drives' speeds y' = B^T v); ``envelope`` (3, 3) rows: limit, corner speed, slope."""
    for i in range(3):
        limit = envelope[0, i]
        lo, hi = -limit, limit
        if active:
            w = B[0, i] * v[0] + B[1, i] * v[1] + B[2, i] * v[2]  # y' = B^T v
            lo, hi = _envelope_bounds(limit, envelope[1, i], envelope[2, i], w, max, min)
        if u[i] < lo:
            u[i] = lo
        if u[i] > hi:
            u[i] = hi


@inlined
def _actuated(p, x, x_ref, i):
    """Component i of B^T (x_ref - x): an error in actuated coordinates (B in p)."""
    return (
        p[_B + i] * (x_ref[0] - x[0])
        + p[_B + 3 + i] * (x_ref[1] - x[1])
        + p[_B + 6 + i] * (x_ref[2] - x[2])
    )


@inlined
def _to_motor(p, x, i):
    """Component i of B^-1 x (B^-1 in p)."""
    return p[_B_INV + 3 * i] * x[0] + p[_B_INV + 3 * i + 1] * x[1] + p[_B_INV + 3 * i + 2] * x[2]


@called
def _computed_torque(p, q, v, q_ref, v_ref, a_ref, u, work):
    """computed_torque's motor torque: B^-1 (inverse dynamics of the believed model at
    the commanded acceleration), into u; ``work`` (3, 3) is scratch."""
    a, tau, a_y = work[0], work[1], work[2]
    z = p[_LAW + 3]
    for i in range(3):  # the PD per drive, on the actuated errors (models/controllers.py)
        e, ed = _actuated(p, q, q_ref, i), _actuated(p, v, v_ref, i)
        a_y[i] = _ct_acceleration(0.0, e, ed, p[_LAW + i], z)
    for i in range(3):
        a[i] = a_ref[i] + _to_joint(p, a_y, i)
    _model_inverse(p, _LAW + 4, q, v, a, v, tau)
    for i in range(3):
        u[i] = _to_motor(p, tau, i)


@called
def _to_joint(p, x, i):
    """Component i of B^-T x (B^-1 in p): a per-drive value back in joint coordinates."""
    return p[_B_INV + i] * x[0] + p[_B_INV + 3 + i] * x[1] + p[_B_INV + 6 + i] * x[2]


@called
def _model_inverse(p, at, q, v, a, vf, tau):
    """The believed model's inverse dynamics tau(q, v, a) with its friction at the rates
    ``vf`` into ``tau`` (3,), its 12 coefficients and 9 friction values at p[at:]
    (ArmDynamics.inverse_dynamics with friction_rate vf)."""
    c, f = p[at : at + 12], p[at + 12 : at + 21]
    s2, c2, s3, c3 = np.sin(q[1]), np.cos(q[1]), np.sin(q[2]), np.cos(q[2])
    f1, f2, f3 = joint_frictions(f, vf[0], vf[1], vf[2])
    m11, m22, m23, m33, h1, h2, h3 = _mass_and_bias(c, s2, c2, s3, c3, v[0], v[1], v[2], f1, f2, f3)
    tau[0], tau[1], tau[2] = _inverse(m11, m22, m23, m33, h1, h2, h3, a[0], a[1], a[2])


@called
def _slotine_li(p, q, v, q_ref, v_ref, a_ref, u, work):
    """sliding_mode with the model's feed-forward (models/controllers._slotine_li): u = B^-1
    tau^(q, q_r', q_r''; friction at q_ref') - U1 sat(S / (C phi)), into u; ``work`` (3, 3)
    is scratch."""
    v_r, a_r, tau = work[0], work[1], work[2]
    for i in range(3):  # C e_y and C e_y' per drive, into tau and u as scratch
        tau[i] = p[_LAW + i] * _actuated(p, q, q_ref, i)
        u[i] = p[_LAW + i] * _actuated(p, v, v_ref, i)
    for i in range(3):  # q_r' = q_ref' + B^-T C e_y, q_r'' = q_ref'' + B^-T C e_y'
        v_r[i] = v_ref[i] + _to_joint(p, tau, i)
        a_r[i] = a_ref[i] + _to_joint(p, u, i)
    _model_inverse(p, _LAW + 12, q, v_r, a_r, v_ref, tau)
    for i in range(3):
        e = _actuated(p, q, q_ref, i)
        ed = _actuated(p, v, v_ref, i)
        sat = _unit_clip(_sliding_layer_ratio(e, -ed, p[_LAW + i], p[_LAW + 9 + i]))
        u[i] = _slotine_li_torque(sat, p[_LAW + 3 + i], _to_motor(p, tau, i))


@inlined
def _law(law, r, q, v, ref, p, g, memory, period_s, u, work):
    """The law's motor torque for run r at state (q, v) and reference ``ref`` (q_ref,
    v_ref, a_ref: (3,) each) into u, and its memory after the forward-Euler step over
    ``period_s`` (sample_law); ``p`` is the run's law parameters (``law_parameters``),
    ``work`` ((3, 3), (3,)) scratch."""
    q_ref, v_ref, a_ref = ref
    work3, grav = work
    if law == 1:
        _computed_torque(p, q, v, q_ref, v_ref, a_ref, u, work3)
        return
    if law == SLIDING_FEEDFORWARD:
        _slotine_li(p, q, v, q_ref, v_ref, a_ref, u, work3)
        return
    _gravity(g, r, q, grav)
    for i in range(3):
        e = _actuated(p, q, q_ref, i)
        ed = _actuated(p, v, v_ref, i)
        ff = _to_motor(p, grav, i)
        kp, kd = p[_KP + i], p[_KD + i]
        if law == 0:
            u[i] = _pd(kp, kd, e, ed, ff)
        elif law == 2:
            c, phi = p[_LAW + i], p[_LAW + 9 + i]
            x_region, x_e, x_w = _sliding_ratios(e, -ed, c, phi)
            u1, u2 = p[_LAW + 3 + i], p[_LAW + 6 + i]
            signs = (_unit_clip(x_region), _unit_clip(x_e), _unit_clip(x_w))
            u[i] = _sliding_torque(signs[0], signs[1], signs[2], e, -ed, u1, u2, kp, kd, ff)
        else:
            _mrac(p, memory, i, e, ed, a_ref, ff, period_s, u)


@called
def _mrac(p, memory, i, e, ed, a_ref, ff, period_s, u):
    """mrac's torque of coordinate i into u and its gains' forward-Euler step over the
    period, projected at and clipped to [0.1, 10] times their initial values (mrac and
    sample_law), at the commanded acceleration in actuated coordinates a_y = B^T a_ref
    (``_actuated`` from zero, each x - 0.0 being x)."""
    a_y = p[_B + i] * a_ref[0] + p[_B + 3 + i] * a_ref[1] + p[_B + 6 + i] * a_ref[2]
    lam, gain, scale = p[_LAW + i], p[_LAW + 3], p[_LAW + 4]
    k0 = p[_LAW + 5 : _LAW + 14]
    u[i] = _mrac_torque(memory[i], memory[3 + i], memory[6 + i], e, ed, a_y, ff)
    rates = _mrac_rates(gain, k0[i], k0[3 + i], k0[6 + i], e, ed, a_y, lam, scale, p[_LAW + 14 + i])
    for m in range(3):
        j = 3 * m + i
        rate = rates[m]
        lo, hi = 0.1 * k0[j], 10.0 * k0[j]
        if memory[j] <= lo and rate < 0:
            rate = 0.0
        if memory[j] >= hi and rate > 0:
            rate = 0.0
        x = memory[j] + period_s * rate
        memory[j] = min(max(x, lo), hi) if x == x else x


@inlined
def _unit_clip(x):
    """x clipped to [-1, 1], a NaN kept."""
    return _clip(x, 1.0)


@inlined
def _clip(x, limit):
    """x clipped to [-limit, limit], a NaN kept (np.clip's)."""
    if x < -limit:
        return -limit
    if x > limit:
        return limit
    return x


@called
def _record(log_q, log_v, log_u, log_memory, r, sample, q, v, u, memory):
    """Log sample ``sample`` of run r."""
    for i in range(3):
        log_q[r, sample, i] = q[i]
        log_v[r, sample, i] = v[i]
        log_u[r, sample, i] = u[i]
    for i in range(memory.shape[0]):
        log_memory[r, sample, i] = memory[i]


@inlined
def _peaks(u, v, B, out):
    """Fold the sample (held u, joint rates v) into the run's peaks ``out`` (PEAK_COLUMNS,)."""
    total = 0.0
    net = 0.0
    for i in range(3):
        w = v[0] * B[0, i] + v[1] * B[1, i] + v[2] * B[2, i]
        power = u[i] * w
        net += power
        if power < 0.0:
            power = 0.0
        total += power
        out[PEAK_TORQUE + i] = max(out[PEAK_TORQUE + i], abs(u[i]))
        out[PEAK_POWER + i] = max(out[PEAK_POWER + i], power)
        out[PEAK_SPEED + i] = max(out[PEAK_SPEED + i], abs(w))
    out[PEAK_TOTAL_POWER] = max(out[PEAK_TOTAL_POWER], total)
    out[PEAK_NET_POWER] = max(out[PEAK_NET_POWER], net)


@inlined
def _summarise(acc, u, v, B, envelope, active, error, t, tolerance, structure):
    """Fold the sample at t (s) (held u, joint rates v, tool error in m) into the run's
    accumulators ``acc`` (models/run_summary.py's columns, as RunSummary.of_log reads a
    log): u^2, the trapezoid of the motoring power, the tool error, the supply power, the
    torque margin at the envelope's available torque, the within-limits flag and the
    joints' reaction and bending peaks (``structure``: the run's packed bodies, plant
    coefficients, friction and effort limits, a (3,) scratch array and the sample's
    ``_pose``)."""
    _fold_reactions(acc, u, v, B, structure)
    fold_series(acc, u, v, B, envelope, active, error, t, tolerance)


@inlined
def fold_series(acc, u, v, B, envelope, active, error, t, tolerance):
    """``_summarise`` but the reactions, the sample's tool ``error`` (m) given: its u^2,
    motoring power, tool error, supply power, torque margin and within-limits flag into
    ``acc`` (perfect tracking's kernel, models/batch/tracking.py, folds its own reactions
    with ``fold_reaction_peaks``, its tool error 0)."""
    first = acc[_S_COUNT] == 0.0
    supply = 0.0
    for i in range(3):
        w = B[0, i] * v[0] + B[1, i] * v[1] + B[2, i] * v[2]  # y' = B^T v
        power = max(u[i] * w, 0.0)
        acc[_S_SUM_U2 + i] += u[i] * u[i]
        if not first:
            acc[_S_WORK + i] += (t - acc[_S_LAST_T]) * (acc[_S_LAST_P + i] + power) / 2.0
        acc[_S_LAST_P + i] = power
        limit = envelope[0, i]
        available = _available(u[i], w, envelope, i, active)
        acc[_S_MARGIN + i] = min(acc[_S_MARGIN + i], (available - abs(u[i])) / limit)
        if not _below_envelope(u[i], available, tolerance):
            acc[_S_WITHIN] = 0.0
        supply += limit * abs(w)
    acc[_S_SUPPLY_MAX] = max(acc[_S_SUPPLY_MAX], supply)
    acc[_S_TOOL_MAX] = max(acc[_S_TOOL_MAX], error)
    acc[_S_TOOL_SUM2] += error * error
    acc[_S_LAST_T] = t
    acc[_S_COUNT] += 1.0


@called
def _saturated(u, v, B, envelope, active, tolerance):
    """Whether a drive of the sample (held u, joint rates v) fails within_limits' torque
    test, not |u_i| < available_i (1 - tolerance) (models/drive_limits.py)."""
    for i in range(3):
        w = B[0, i] * v[0] + B[1, i] * v[1] + B[2, i] * v[2]  # y' = B^T v
        if not _below_envelope(u[i], _available(u[i], w, envelope, i, active), tolerance):
            return True
    return False


@inlined
def _fold_reactions(acc, u, v, B, structure):
    """The sample's joint reactions (reaction_kernel.reactions_of_pose, at the pose's
    sines and cosines ``_pose`` took) into the peaks of |F|, |M| per joint and the
    bending moments at the roots of links 2 and 3 (run_summary.bending_moments)."""
    bodies, coef, friction, limit, tau, pose = structure
    trig = (pose[0], pose[1], pose[2], pose[3], pose[4], pose[5])
    fold_reaction_peaks(acc, reactions_of_pose(bodies, coef, friction, B, limit, trig, v, u, tau))


@inlined
def fold_reaction_peaks(acc, out):
    """A sample's joint reactions ``out`` ((force, moment) triples per joint, as
    reactions.reactions_at gives them) into ``acc``'s peaks of |F|, |M| and the root
    bending moments."""
    for j in range(3):
        f, m = out[j]
        force = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
        moment = math.sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2])
        acc[_S_FORCE + j] = max(acc[_S_FORCE + j], force)
        acc[_S_MOMENT + j] = max(acc[_S_MOMENT + j], moment)
    m2, m3 = out[1][1], out[2][1]
    acc[_S_BENDING] = max(acc[_S_BENDING], math.hypot(m2[1], m2[2]))
    acc[_S_BENDING + 1] = max(acc[_S_BENDING + 1], math.hypot(m3[0], m3[1]))


@called
def _watch(q, v, error, speed_limit, watched, limits):
    """watchdog.failures for one run with its tool error (m): (status, the error),
    scalar.watchdog_status; ``limits`` is (max_speed_factor, max_tool_error_m)."""
    finite = runtime(True)
    for i in range(3):
        finite = finite and math.isfinite(q[i]) and math.isfinite(v[i])
    s = speed_limit
    code = _watchdog_status(
        finite, v[0], v[1], v[2], s[0], s[1], s[2], error, watched, limits[0], limits[1]
    )
    return code, error


@inlined
def _pose(q, out):
    """The sines and cosines a sample's tests read of the pose q, each taken once: cos,
    sin of theta1, theta2 and theta3, then sin, cos of phi = theta2 + theta3, into
    ``out`` (8,)."""
    phi = q[1] + q[2]
    out[0], out[1], out[2], out[3] = np.cos(q[0]), np.sin(q[0]), np.cos(q[1]), np.sin(q[1])
    out[4], out[5], out[6], out[7] = np.cos(q[2]), np.sin(q[2]), np.sin(phi), np.cos(phi)


@inlined
def _tool_error(lengths, pose, ref_j, k):
    """The distance (m) of the tool at the ``_pose`` from the tool at the reference angles
    of row k of the trajectory's table (models/kinematics.py's tool point)."""
    l1, l2, l3 = lengths[0], lengths[1], lengths[2]
    a = _tool_offset(l1, l2, l3, pose[0], pose[1], pose[2], pose[3], pose[6], pose[7])
    q1, q2, q3 = ref_j[k, 0], ref_j[k, 1], ref_j[k, 2]
    phi = q2 + q3
    c1, s1, c2, s2 = np.cos(q1), np.sin(q1), np.cos(q2), np.sin(q2)
    sp, cp = np.sin(phi), np.cos(phi)
    return _distance(a, _tool_offset(l1, l2, l3, c1, s1, c2, s2, sp, cp), math.sqrt)


@inlined
def _sample_tests(r, k, at, s, summarise, watch, runs, logs, limits):
    """The summary (``summarise``) and the watchdog (``watch``, its wall-clock deadline
    too: ``_late``) of run r at step k and time ``at`` (s), sharing the pose's sines and
    cosines and, when the watchdog's reference row is the summary's, the tool error:
    (status, tool error in m).  At the log's sample s (-1: not one, or no summary)
    log_summary.fold_log_sample folds the sample too and gives the tool error, from the
    reference's angles taken once.
    ``runs``: the run's (u, v, q, B, envelope row, envelope active, lengths,
    accumulators, reference table, watched flags, nearest rows, speed limits,
    structure); ``logs``: its settling accumulators and fold_log_sample's ``run``."""
    u, v, q, B, er, active, lengths, acc, ref_j, watched, nearest, speed, structure = runs
    pose = structure[5]
    _pose(q, pose)
    row = k if summarise else nearest[k]
    if s >= 0:
        error = fold_log_sample(acc, logs[0], s, k, pose, v, u, ref_j, logs[1], structure)
    else:
        error = _tool_error(lengths, pose, ref_j, row)
    if summarise:
        _summarise(acc, u, v, B, er, active, error, at, limits[2], structure)
    if not watch:
        return FINISHED, error
    if nearest[k] != row:
        error = _tool_error(lengths, pose, ref_j, nearest[k])
    code, error = _watch(q, v, error, speed, watched[k], limits)
    return (LATE if code == FINISHED and _late(limits, k) else code), error


@inlined
def _take(ref_j, k, out):
    """Row k of a trajectory's reference table into ``out``: (q_ref, v_ref, a_ref), (3,)
    each."""
    q_ref, v_ref, a_ref = out
    for i in range(3):
        q_ref[i] = ref_j[k, i]
        v_ref[i] = ref_j[k, 3 + i]
        a_ref[i] = ref_j[k, 6 + i]


@unreferenced_kernel
def closed_loop_kernel(
    law, plant, params, g, envelope, schedule, tableau, state, out, fold, buffers
):  # long: one loop, the events in order
    """Every run of the chunk through its cycle (the module's docstring gives the order).

    plant: (coef (n, 12), friction (n, 9), B (n, 3, 3), joint_limit (n, 3), speed_limit
    (n, 3), lengths (n, 3), bodies (n, reaction_kernel.WIDTH)); params: the laws'
    parameters (n, P) (``law_parameters``); g: the gravity tables (``_gravity``);
    envelope: ((n, 3, 3) limit / corner / slope rows, any active); schedule: (reference
    (trajectories, rows, 9), trajectory (n,), watched (trajectories, rows), nearest
    (rows,), last_step (n,), duration_s (n,), (control_every, log_every, watch_every),
    (step_s, control period_s), (max_speed_factor, max_tool_error_m, the within-limits
    tolerance, stop_at_saturation, each run's wall-clock budget in s or inf, the grid
    steps between its reads of the clock), at_control);
    tableau: (a, b, substeps, metered);
    state: q, v (n, 3), work (n, 2) and the law's memory (n, m), from their initial values
    to the end, in place;
    out: (log_q, log_v, log_u, log_memory, peaks, status, fail_step, fail_error,
    summary), the logs (n, samples, 3 or m) or with no rows to log nothing, the
    accumulators (n, WIDTH) (models/run_summary.py) or with one row none;
    fold: what the summary folds at the log's samples needs (models/batch/log_summary.py):
    (B^-1 (n, 3, 3), deflection constants (n, DEFLECTION_WIDTH), settling windows
    (trajectories, stops, 2), the log period (s), the windows' accumulators (n, stops,
    SETTLE_WIDTH), the reference's ``ANGLES`` at the log's samples (trajectories, samples,
    ANGLES));
    buffers: the loop's scratch (``_buffers``).
    """
    summarised = out[8].shape[0] == state[0].shape[0]
    for r in range(state[0].shape[0]):
        _cycle(r, law, plant, params, g, envelope, schedule, tableau, state, out, fold, buffers)
        if summarised:
            close_log_summary(out[8][r], fold[3], fold[0][r])


def _buffers(b: np.ndarray) -> tuple:
    """``closed_loop_kernel``'s scratch for a tableau with weights b: the stages' rates
    (3, stages >= 2, 3), u and tau (3,), the law's work ((3, 3), (3,)) and the reference
    rows (q_ref, v_ref, a_ref, each (3,): filled element by element, where a view per step
    would cost a reference on the table's memory in the hot loop) and a sample's pose
    (8,).  Allocated here, the kernel allocates nothing and counts no references
    (compiled.py's ``unreferenced_kernel``)."""
    scratch = np.empty((3, max(b.shape[0], 2), 3))
    rows = (np.empty(3), np.empty(3), np.empty(3)), np.empty(8)
    return (scratch, np.empty(3), np.empty(3), (np.empty((3, 3)), np.empty(3)), rows)


@ir_inlined
def _cycle(
    r, law, plant, params, g, envelope, schedule, tableau, state, out, fold, buffers
):  # long: one run's events in order
    """Run r through its cycle (``closed_loop_kernel``'s arguments; ``buffers`` its
    scratch).  Each run's rows are taken once, and the events fall by counters (the step
    modulo each period), not by an integer division per step."""
    coef, friction, B, joint_limit, speed_limit, lengths, bodies = plant
    reference, trajectory, watched, nearest, last_step, duration_s = schedule[:6]
    (control_every, log_every, watch_every), (step_s, period_s), limits, at_control = schedule[6:]
    a, b, substeps, metered = tableau
    a, b, g, nearest = _borrowed(a), _borrowed(b), _borrowed_tables(g), _borrowed(nearest)
    log_q, log_v, log_u, log_memory, peaks, status, fail_step, fail_error, acc = out
    log_q, log_v, log_u = _borrowed(log_q), _borrowed(log_v), _borrowed(log_u)
    log_memory = _borrowed(log_memory)
    scratch, u, tau, work, (ref_k, pose) = buffers
    scratch, u, tau, pose = _borrowed(scratch), _borrowed(u), _borrowed(tau), _borrowed(pose)
    work = (_borrowed(work[0]), _borrowed(work[1]))
    ref_k = (_borrowed(ref_k[0]), _borrowed(ref_k[1]), _borrowed(ref_k[2]))
    summarised = acc.shape[0] == state[0].shape[0]
    logged = log_q.shape[0] == state[0].shape[0]
    j = trajectory[r]
    qr, vr = _borrowed(state[0][r]), _borrowed(state[1][r])
    wr, mr = _borrowed(state[2][r]), _borrowed(state[3][r])
    Br, pr, er = _borrowed(B[r]), _borrowed(params[r]), _borrowed(envelope[0][r])
    peak, ref_j, watch_j = _borrowed(peaks[r]), _borrowed(reference[j]), _borrowed(watched[j])
    cr, fr, lim = _borrowed(coef[r]), _borrowed(friction[r]), _borrowed(joint_limit[r])
    speed, lengths_r = _borrowed(speed_limit[r]), _borrowed(lengths[r])
    active, last, duration = envelope[1], last_step[r], duration_s[r]
    acc_r = _borrowed(acc[r] if summarised else acc[0])
    limits, tolerance, stop = _with_deadline(limits), limits[2], limits[3]
    structure = (_borrowed(bodies[r]), cr, fr, lim, work[0][0], pose)
    runs = (u, vr, qr, Br, er, active, lengths_r, acc_r, ref_j, watch_j, nearest, speed, structure)
    logs = _log_run(fold, plant, limits, r, j, summarised, Br, er, active)
    # The initialization event, log sample 0 and the watchdog at t = 0.
    zero = runtime(0)  # a helper called here and in the loop compiles once (compiled.py)
    _take(ref_j, zero, ref_k)
    _law(law, r, qr, vr, ref_k, pr, g, mr, period_s, u, work)
    _saturate(u, vr, Br, er, active)
    if logged:
        _record(log_q, log_v, log_u, log_memory, r, zero, qr, vr, u, mr)
    _peaks(u, vr, Br, peak)
    s = 0 if summarised else -1  # the log's sample the summary folds, or none
    code, error = _sample_tests(r, zero, 0.0, s, summarised, runtime(True), runs, logs, limits)
    if code == FINISHED and stop and _saturated(u, vr, Br, er, active, tolerance):
        code = SATURATED
    if code != FINISHED:
        status[r], fail_step[r], fail_error[r] = code, 0, error
        return
    phase_c = phase_l = phase_w = sample = 0  # k modulo each period; k // log_every
    for k in range(last + 1):
        if phase_c == 0:
            _take(ref_j, k, ref_k)
            _law(law, r, qr, vr, ref_k, pr, g, mr, period_s, u, work)
            _saturate(u, vr, Br, er, active)
        for i in range(3):
            tau[i] = _clip(Br[i, 0] * u[0] + Br[i, 1] * u[1] + Br[i, 2] * u[2], lim[i])
        h = min(max(duration - k * step_s, 0.0), step_s)
        step_run(cr, fr, qr, vr, tau, h, a, b, substeps, metered, wr, scratch)
        if k == last:
            return
        n = k + 1
        phase_c = 0 if phase_c + 1 == control_every else phase_c + 1
        phase_w = 0 if phase_w + 1 == watch_every else phase_w + 1
        phase_l += 1
        if phase_l == log_every:
            phase_l, sample = 0, sample + 1
            if logged:
                _record(log_q, log_v, log_u, log_memory, r, sample, qr, vr, u, mr)
        if phase_c == 0 or phase_l == 0:
            _peaks(u, vr, Br, peak)
        due = summarised and (phase_l == 0 or (at_control and phase_c == 0))
        if due or phase_w == 0:
            s = sample if summarised and phase_l == 0 else -1
            code, error = _sample_tests(r, n, n * step_s, s, due, phase_w == 0, runs, logs, limits)
            if code != FINISHED:
                status[r], fail_step[r], fail_error[r] = code, n, error
                return
        if phase_l == 0 and stop and _saturated(u, vr, Br, er, active, tolerance):
            status[r], fail_step[r], fail_error[r] = SATURATED, n, 0.0
            return


@inlined
def _log_run(fold, plant, limits, r, j, summarised, B, envelope, active):
    """Run r's settling accumulators (row 0 when not ``summarised``) and its ``run`` of
    log_summary.fold_log_sample from the kernel's arguments (trajectory j's windows and
    reference angles), each ``_borrowed`` as the loop's other rows are."""
    b_inv, deflect, windows, log_period_s, settle, angles = fold
    speed, lengths = _borrowed(plant[4][r]), _borrowed(plant[5][r])
    b_inv_r, deflect_r = _borrowed(b_inv[r]), _borrowed(deflect[r])
    windows_j, angles_j = _borrowed(windows[j]), _borrowed(angles[j])
    run = (B, b_inv_r, envelope, active, speed, deflect_r, windows_j, log_period_s, angles_j)
    return _borrowed(settle[r if summarised else 0]), (*run, lengths, limits[2])


def law_parameters(law: str, model, controller_settings) -> np.ndarray:
    """Each run's law parameters (n, P) in the kernel's columns (``_KP`` ... ``_LAW``) from
    the stacked controller model (models/batch/control.py) and the call's settings, as the
    laws of models/controllers.py read them."""
    n = model.kp.shape[0]
    columns = [model.kp, model.kd, model.B.reshape(n, 9), model.B_inv.reshape(n, 9)]
    w = np.asarray(model.bandwidth_rad_per_s, float).reshape(n, 3)
    cs = controller_settings
    if law == "computed_torque":
        from models.batch.kernel import packed

        coef, friction = packed(model.dynamics)
        columns += [w, np.full((n, 1), cs.damping_ratio), coef, friction]
    elif law == "sliding_mode":
        from models.controllers import sliding_slope_per_s

        c = sliding_slope_per_s(cs, w)
        u = model.switching_torque_N_m
        columns += [c, u[:, 0, :], u[:, 1, :], model.boundary_layer_rad]
        if cs.sliding_feedforward:
            from models.batch.kernel import packed

            columns += list(packed(model.dynamics))
    elif law == "mrac":
        k0 = np.concatenate([model.kp, model.kd, model.nominal_inertia_kg_m2], axis=-1)
        rate = np.full((n, 1), cs.adaptation_rate_per_s)
        scale = np.full((n, 1), cs.adaptation_error_scale_rad)
        columns += [w, rate, scale, k0, model.acceleration_limit_rad_per_s2]
    return np.ascontiguousarray(np.concatenate([np.asarray(x, float) for x in columns], 1))


def law_code(law: str, controller_settings) -> int:
    """The kernel's code of ``law`` (a ``LAWS`` name) under the call's settings."""
    if law == "sliding_mode" and controller_settings.sliding_feedforward:
        return SLIDING_FEEDFORWARD
    return LAWS[law]


def _gravity_arrays(gravity) -> tuple:
    """models/batch/gravity.py's ``GravityTables`` as the kernel's ``g`` tuple."""
    return (
        _c(gravity.theta2_rad),
        _c(gravity.theta3_rad),
        _c(gravity.torques_N_m),
        np.ascontiguousarray(gravity.table, np.int64),
        np.ascontiguousarray(gravity.size, np.int64),
        _c(gravity.origin_rad),
        _c(gravity.step_rad),
    )


def _schedule(
    active, grid, settings, table, watched, at_control: bool, stop: bool, budget_s: float
) -> tuple:
    """The kernel's ``schedule`` tuple for the runs of ``active``; ``at_control``: the
    accumulators fold every controller sample, not only the log's; ``stop``: a run stops
    at the first log sample that fails within_limits' torque test; ``budget_s``: each
    run's wall-clock budget in the kernel (s, inf: none)."""
    rows = table.shape[0]
    nearest = grid.nearest_controls(np.arange(rows))
    # A run walks its trajectory's rows in order: each trajectory's rows contiguous, so
    # the walk streams through memory instead of striding over every trajectory's row.
    return (
        _c(table.transpose(1, 0, 2)),
        np.ascontiguousarray(active.reference, np.int64),
        np.ascontiguousarray(watched.T, np.bool_),
        np.minimum(nearest, rows - 1),
        np.ascontiguousarray(active.last_step, np.int64),
        _c(active.duration_s),
        (int(grid.control_every), int(grid.log_every), int(grid.watch_every)),
        (float(grid.step_s), float(grid.control_period_s)),
        (
            float(settings.max_speed_factor),
            float(settings.max_tool_error_m),
            LIMIT_TOLERANCE,
            bool(stop),
            float(budget_s),
            int(grid.watch_every) * CLOCK_WATCHES,
        ),
        bool(at_control),
    )


def run_chunk(
    active,
    *,
    law: str,
    grid,
    settings,
    controller_settings,
    tableau,
    table,
    watched,
    log=None,
    summary: str | None = None,
    bodies=None,
    stop_at_saturation: bool = False,
    windows=None,
    deflection=None,
    budget_s: float = math.inf,
) -> dict:  # long: each of the kernel's inputs named
    """The engine's ``_RunArrays`` ``active`` (every run at rest, before any event)
    through its cycle under ``law`` (a ``LAWS`` name, with the call's
    ``controller_settings``), on the engine's ``grid`` and reference ``table`` (rows,
    trajectories, 9), with ``watched`` (rows, trajectories) the tool test's flags and
    ``tableau`` (a, b, substeps) the scheme.  ``log`` (a ChunkLog with a row per run)
    receives the time series; without it none is written.  ``summary`` ("log": at the log's
    samples, "control": at every controller sample and the log's) folds
    models/run_summary.py's accumulators, returned as ``summary`` (n, WIDTH); its
    structural peaks need ``bodies``, each run's packed ArmBodies (reaction_kernel.pack).
    ``stop_at_saturation`` stops a run (status ``SATURATED``) at its first log sample where
    a drive fails within_limits' torque test, which that run then fails anyway.
    ``windows``, ``deflection``: the summary's log-sample inputs (``_fold_inputs``); its
    windows' accumulators are returned as ``settling``.  ``budget_s``: each run's wall-clock
    budget (s) from its start in the kernel, checked every ``CLOCK_WATCHES`` watchdog
    samples, past which it stops (status ``LATE``); inf: none, the clock never read.

    Returns the end states q, v (n, 3), ``work`` (n, 2) (J), ``memory`` (n, m), ``peaks``
    (n, PEAK_COLUMNS), ``status`` (n,) (``FINISHED`` or the failed test), ``fail_step``
    (n,) and ``fail_error_m`` (n,) (the tool error at the failing check)."""
    n = len(active.index)
    if summary and bodies is None:
        raise ValueError("a summary's reaction peaks need the runs' bodies")
    env = active.envelope
    limits3 = [env.torque_limit_N_m, env.corner_speed_rad_per_s, env.slope_per_rad_per_s]
    state = tuple(
        np.array(x, float, order="C") for x in (active.q, active.v, np.zeros((n, 2)), active.memory)
    )
    no_log = (np.zeros((0, 1, 3)),) * 3 + (np.zeros((0, 1, state[3].shape[1])),)
    logs = no_log if log is None else (log.q, log.v, log.u, log.memory)
    out = {"peaks": np.zeros((n, PEAK_COLUMNS)), "status": np.zeros(n, np.int64)}
    out |= {"fail_step": np.zeros(n, np.int64), "fail_error_m": np.zeros(n)}
    # Without a summary a one-row dummy the kernel never writes.
    out["summary"] = summary_arrays.empty_accumulators(n if summary else 1)
    fold = _fold_inputs(active, grid, n if summary else 1, windows, deflection, table)
    a, b, substeps = tableau
    closed_loop_kernel(
        law_code(law, controller_settings),
        _plant(active, np.zeros((n, WIDTH)) if bodies is None else bodies),
        law_parameters(law, active.model, controller_settings),
        _gravity_arrays(active.model.gravity),
        (_c(np.stack(limits3, 1)), bool(env.active)),
        _schedule(
            active,
            grid,
            settings,
            table,
            watched,
            summary == "control",
            stop_at_saturation,
            budget_s,
        ),
        (a, b, int(substeps), bool(settings.meter_energy)),
        state,
        (*logs, *out.values()),
        fold,
        _buffers(b),
    )
    if summary:
        out["settling"] = fold[4]
    return dict(zip(("q", "v", "work", "memory"), state)) | (
        out if summary else {k: x for k, x in out.items() if k != "summary"}
    )


def _fold_inputs(active, grid, rows: int, windows, deflection, table) -> tuple:
    """The kernel's ``fold`` tuple for the runs of ``active``, with settling accumulators
    (rows, stops, SETTLE_WIDTH): ``windows`` (trajectories, stops, 2), each trajectory's
    settling windows in log samples (models/settling.window_bounds; None: none), and
    ``deflection`` (n, DEFLECTION_WIDTH), the runs' log_summary.deflection_inputs (None:
    no tube links), and the reference's angles at the log's samples from ``table`` (none
    without a summary)."""
    n = len(active.index)
    if windows is None:
        windows = np.zeros((int(np.max(active.reference, initial=0)) + 1, 0, 2), np.int64)
    return (
        _c(np.linalg.inv(active.B)),
        _c(np.zeros((n, DEFLECTION_WIDTH)) if deflection is None else deflection),
        np.ascontiguousarray(windows, np.int64),
        float(grid.log_period_s),
        summary_arrays.empty_settling(rows, windows.shape[1]),
        reference_angles(table, grid.log_every)
        if rows == n
        else np.zeros((len(windows), 1, ANGLES)),
    )


def _plant(active, bodies) -> tuple:
    """The kernel's ``plant`` tuple for the runs of ``active`` with their packed bodies."""
    from models.batch.kernel import packed

    coef, friction = packed(active.plant)
    arrays = (active.B, active.joint_limit, active.speed_limit, active.lengths, bodies)
    return (coef, friction, *(_c(x) for x in arrays))


def _c(x) -> np.ndarray:
    """A C-contiguous float array, as the kernel reads it."""
    return np.ascontiguousarray(x, float)
