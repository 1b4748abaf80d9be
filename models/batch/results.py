"""The engine's logs and outcomes, and each run's ``SimulationResult`` built from them.

The fields are ``simulate``'s (models/simulation.py): log samples at k * log period up to
the run's end or failing check; the motor torque logged at t_k is the one held over
[t_k - period, t_k) (the publish at t_k precedes the update at t_k, as in Drake); the
joint torque is B u; the reactions are models/reactions.py's Newton-Euler pass at the
logged state with its acceleration under that torque (Drake's reaction output, to 1e-9).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from models import kinematics, run_summary
from models.batch import peaks
from models.controllers import model_payload_kg
from models.run_summary import RunSummary
from models.simulation import SimulationResult
from models.timing import dynamics_time


@dataclass(frozen=True, eq=False)
class ChunkLog:
    """Logged q (rad), v (rad/s) and held motor torque u (N m) of a chunk's runs,
    (runs, samples, 3) each, and the law's memory (mrac's gains), (runs, samples, k); a
    run's samples past its end are never read."""

    q: np.ndarray
    v: np.ndarray
    u: np.ndarray
    memory: np.ndarray

    @classmethod
    def empty(cls, runs: int, samples: int, memory_width: int = 0) -> ChunkLog:
        q, v, u = (np.zeros((runs, samples, 3)) for _ in range(3))
        return cls(q, v, u, np.zeros((runs, samples, memory_width)))


@dataclass(frozen=True, eq=False)
class Outcome:
    """Per chunk run, from the compiled loop: log length, failure reason ("" when it
    finished), end time (s), final state (q, v), actuator work and friction loss (J), the
    peaks at every controller sample (models/batch/peaks.py) and the running summary's
    accumulators (models/run_summary.py)."""

    n_log: np.ndarray
    reasons: list[str]
    t_end_s: np.ndarray
    x_end: np.ndarray
    work: np.ndarray
    peaks: np.ndarray
    summary: np.ndarray  # the loop's accumulators (run_summary.py); count 0: none
    settling: np.ndarray  # and its settling windows' (n, stops, run_summary.SETTLE_WIDTH)

    @classmethod
    def empty(cls, n_log: np.ndarray, duration_s: np.ndarray, stops: int = 0) -> Outcome:
        """As if every run finished its trajectory (``n_log`` samples), with room for the
        settling windows of ``stops`` set-points."""
        n = len(n_log)
        return cls(
            n_log.copy(),
            [""] * n,
            duration_s.copy(),
            np.zeros((n, 6)),
            np.zeros((n, 2)),
            np.zeros((n, peaks.COLUMNS)),
            np.zeros((n, run_summary.WIDTH)),
            np.zeros((n, stops, run_summary.SETTLE_WIDTH)),
        )


def assemble_results(
    chunk, table, trajectories, log: ChunkLog, outcome: Outcome, energy0, initial, *, reactions
) -> list[SimulationResult]:
    """One ``SimulationResult`` per run of ``chunk`` (the engine's ``_Chunk``); ``table``
    is its reference table on the grid, ``trajectories`` each run's column of it,
    ``energy0`` (J) each run's initial mechanical energy and ``initial`` the engine's
    ``_RunArrays`` (its stacked plant, actuation matrices and effort limits, a
    row per run of the chunk).  Without ``reactions`` the reaction series are empty
    (0, 3, 3): the outcome's summary holds their peaks."""
    grid = chunk.grid
    # Without a log (log arrays of no samples) a result has no samples: its summary.
    counts = outcome.n_log.astype(int) if log.q.shape[1] else np.zeros(len(chunk.runs), int)
    logs = [(log.q[r, :n], log.v[r, :n], log.u[r, :n]) for r, n in enumerate(counts)]
    plant = initial.plant
    if reactions:
        reactions = _reactions(chunk.runs, logs, counts, initial)
    else:
        reactions = [(np.zeros((0, 3, 3)), np.zeros((0, 3, 3)))] * len(chunk.runs)
    energy_end = plant.mechanical_energy(outcome.x_end[:, :3], outcome.x_end[:, 3:])
    positions = _tool_positions(chunk.runs, log.q)
    out, tools = [], {}  # a design's payload cases share their reference and its tool points
    for r, run in enumerate(chunk.runs):
        n = int(counts[r])
        reference, tool_reference = _shared_reference(tools, table, grid, run, trajectories[r], n)
        extras = {
            "actuator_work_J": float(outcome.work[r, 0]),
            "friction_loss_J": float(outcome.work[r, 1]),
            "energy_start_J": float(energy0[r]),
            "t_end_s": float(outcome.t_end_s[r]),
            "energy_end_J": float(energy_end[r]),
            "controller_memory": log.memory[r, :n].copy(),
            "controller_rate_peaks": peaks.as_extras(outcome.peaks[r]),
        }
        if outcome.summary[r, run_summary.COUNT] > 0:
            extras["summary"] = RunSummary.of_accumulators(outcome.summary[r], outcome.settling[r])
        out.append(
            _result(
                run,
                logs[r],
                reference,
                reactions[r],
                B=initial.B[r],
                tool=positions[r, :n],
                tool_reference=tool_reference,
                t_s=np.arange(n) * grid.log_period_s,
                controller=chunk.controller,
                model_payload=model_payload_kg(
                    run.model_design or run.design,
                    run.controller_settings or chunk.controller_settings,
                ),
                reason=outcome.reasons[r],
                extras=extras,
            )
        )
    return out


def _shared_reference(tools: dict, table, grid, run, trajectory, n: int) -> tuple:
    """The reference rows at a run's n log samples of its ``trajectory``'s column of
    ``table`` and the tool points along them, read-only, kept in ``tools`` for the run's
    design's other payload cases."""
    key = (id(run.design), int(trajectory), n)
    if key not in tools:
        reference = table[np.arange(n) * grid.log_every, trajectory]
        tools[key] = reference, kinematics.tool_position(run.design, reference[:, :3])
        for shared in tools[key]:
            shared.flags.writeable = False
    return tools[key]


def _reactions(runs, logs, counts, initial) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each run's joint reactions (forces, moments) at its logged states, one compiled
    Newton-Euler pass over all runs' samples (models/batch/reaction_kernel.py) with the
    acceleration Drake's reaction output sees: the plant's (``initial.plant``, stacked over
    the runs), under the input B u clamped at the effort limits (``initial.B``,
    ``initial.joint_limit``)."""
    from models.batch.kernel import packed
    from models.batch.reaction_kernel import pack, reactions_kernel

    if not len(runs):
        return []
    q, v, u = (np.ascontiguousarray(np.concatenate([x[i] for x in logs])) for i in range(3))
    run_of = np.repeat(np.arange(len(runs)), counts)
    bodies = pack([(r.design, r.payload_kg) for r in runs])
    coef, friction = packed(initial.plant)
    forces, moments = np.empty((len(q), 3, 3)), np.empty((len(q), 3, 3))
    with dynamics_time():
        reactions_kernel(
            bodies,
            coef,
            friction,
            np.ascontiguousarray(initial.B, float),
            np.ascontiguousarray(initial.joint_limit, float),
            run_of,
            q,
            v,
            u,
            forces,
            moments,
        )
    edges = np.cumsum(counts)[:-1]
    return list(zip(np.split(forces, edges), np.split(moments, edges)))


def _tool_positions(runs, q) -> np.ndarray:
    """The tool points (runs, samples, 3) (m) of every run's logged angles q (runs,
    samples, 3), one numpy pass (kinematics.tool_points with each run's lengths)."""
    lengths = np.array([kinematics.tool_lengths(r.design) for r in runs], float).reshape(-1, 4)
    return kinematics.tool_points(tuple(lengths.T[:, :, None]), q)


def _result(
    run, logs, reference, reactions, *, B, tool, tool_reference, t_s, controller, model_payload,
    reason, extras,
):  # fmt: skip
    """A run's ``SimulationResult`` from its logs (q, v, u) and their tool points (n, 3),
    reference samples (n, 9) and their tool points (n, 3), joint reactions (forces,
    moments) and actuation matrix B (joint torque = B u)."""
    payload = run.payload_kg
    q, v, u = logs
    u_joint = u @ B.T
    forces, moments = reactions
    return SimulationResult(
        t_s=t_s,
        q_rad=q,
        v_rad_per_s=v,
        q_ref_rad=reference[:, :3],
        v_ref_rad_per_s=reference[:, 3:6],
        a_ref_rad_per_s2=reference[:, 6:],
        motor_torque_N_m=u,
        joint_torque_N_m=u_joint,
        tool_position_m=tool,
        tool_reference_m=tool_reference,
        reaction_force_N=forces,
        reaction_moment_N_m=moments,
        payload_kg=payload,
        model_payload_kg=model_payload,
        controller=controller,
        failed=bool(reason),
        reason=reason,
        fidelity="closed_loop",
        extras=extras,
    )
