"""Robots in lockstep: the array work of a control step, served for one robot or a batch.

A control step asks the array stages for four things: integrate the oscillators over the
step (:class:`CPGStep`, in the controller's ``advance``), look one step ahead for the
feed-forward (:class:`CPGPeek`), turn the oscillator states now and ahead into joint
targets (:class:`JointTargets`) and those into actuator commands, PD plus the
inverse-dynamics feed-forward (:class:`Command`; these three in the actuation). The
controller and the envs are written as generators that *yield* these requests where they
need them and receive the answer (``None`` for a step, the look-ahead state for a peek, the
targets, the ctrl). Nothing else changes: between two requests each robot runs its own
Python code, in its own order.

* :func:`run_alone` serves one generator: one robot, one request at a time (what
  ``env.step`` does).
* :func:`run_together` serves N generators: each round it collects the pending request
  of every robot and answers them with one batched call per kind
  (:func:`frog_env.cpg.step_together`, :func:`frog_env.cpg.peek_together`,
  :func:`frog_env.joint_targets.joint_targets` over stacked rows,
  :func:`frog_env.control.commands`), so the numpy calls of eqs 1-5 and of the
  feed-forward are paid once per round instead of once per robot (MuJoCo's inertia and
  Jacobians are still read robot by robot). :func:`run_queue` does the same for a queue
  of jobs (whole episodes) in a fixed number of slots.
* :func:`wrapped_step_requests` steps the innermost env of a wrapper chain in lockstep and
  replays its result through the wrappers' own ``step``.

Requests are slotted dataclasses, not frozen ones: every robot builds several per control
step, and a frozen dataclass's ``__init__`` costs about four times as much. Nothing keeps
or changes a request once it has been answered.

The CPG, the joint targets and the inverse dynamics were about 60 % of a scripted control
step's CPU time (docs/design.md, section 2); the batched kernels are elementwise or stacked
products of each robot's own small matrices, so every robot gets the same bits as stepping
it alone.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, TypeVar

import mujoco
import numpy as np
from numpy.typing import NDArray

from frog_env.amplitude import AmplitudeConfig, Amplitudes
from frog_env.control import ControlConfig, InverseDynamics, commands
from frog_env.cpg import CPG, normalised, peek_together, step_together
from frog_env.joint_targets import JointTargetConfig, joint_targets

FloatArray = NDArray[np.float64]
T = TypeVar("T")


@dataclass(slots=True)
class CPGStep:
    """Integrate ``cpg`` over ``dt`` (s) in ``substeps`` RK4 steps (:meth:`CPG.step`)."""

    cpg: CPG
    dt: float
    substeps: int


@dataclass(slots=True)
class CPGPeek:
    """The state of ``cpg`` one RK4 step of ``dt`` (s) ahead (:meth:`CPG.peek`)."""

    cpg: CPG
    dt: float


@dataclass(slots=True)
class JointTargets:
    """The joint targets (rad, (m, 8)) of one robot's CPG ``states`` (m, 4, 2), projected
    onto the unit circle (:func:`frog_env.cpg.normalised`), with its amplitudes (eq. 5 and
    8; :func:`frog_env.joint_targets.joint_targets`). ``stance_angle`` (m, 4): NaN keeps a
    leg's phase-driven stance; ``extension`` (4,) m; ``scale`` the knee lift's fade-in."""

    states: FloatArray
    amps: Amplitudes
    amp_cfg: AmplitudeConfig
    cfg: JointTargetConfig
    scale: float
    stance_angle: FloatArray
    extension: FloatArray


@dataclass(slots=True)
class Command:
    """One robot's actuator command (ctrl, (8,)): PD plus the inverse-dynamics feed-forward
    of its joint targets one step back, now and ahead (``q_prev``, ``q_des``, ``q_next``,
    (8,) rad each) over ``dt`` (s), with its loaded ``stance`` legs (4,), on its MuJoCo
    ``data`` (:func:`frog_env.control.commands`)."""

    id_model: InverseDynamics
    data: mujoco.MjData
    q_prev: FloatArray
    q_des: FloatArray
    q_next: FloatArray
    dt: float
    stance: NDArray[np.bool_]
    cfg: ControlConfig


class BatchRequest(Protocol):
    """A request that serves a batch of its own kind itself (a stage's per-step work, e.g.
    :class:`frog_env.controller.stance.StanceStep`): the kinds above live in modules below
    the controller, these in the controller's stage modules, which import this one."""

    @staticmethod
    def serve_batch(reqs: Sequence[Any]) -> list[Any]:
        """The replies to ``reqs`` (all of this type, distinct robots), in order."""
        ...


Request = CPGStep | CPGPeek | JointTargets | Command | BatchRequest
Reply = FloatArray | tuple[Any, ...] | None
Steps = Generator[Request, Reply, T]
"""A computation that yields :data:`Request` s and returns a ``T``."""


def serve(requests: Sequence[Request]) -> list[Reply]:
    """The replies to ``requests`` (one per request, same order), batched by kind and by
    (``dt``, ``substeps``)."""
    replies: list[Reply] = [None] * len(requests)
    if len(requests) == 1:
        req = requests[0]
        if isinstance(req, CPGStep):
            step_together((req.cpg,), req.dt, req.substeps)
        elif isinstance(req, CPGPeek):
            replies[0] = peek_together((req.cpg,), req.dt)[0]
        elif isinstance(req, Command):
            replies[0] = _commands_together([req])[0]
        elif isinstance(req, JointTargets):
            replies[0] = _targets(req)
        else:
            replies[0] = req.serve_batch([req])[0]
        return replies
    steps: dict[tuple[float, int], list[CPGStep]] = {}
    peeks: dict[float, list[int]] = {}
    targets: dict[tuple[AmplitudeConfig, JointTargetConfig], list[int]] = {}
    ctrl: dict[tuple[ControlConfig, tuple[int, bytes]], list[int]] = {}
    own: dict[type, list[int]] = {}
    for i, req in enumerate(requests):
        if isinstance(req, CPGStep):
            steps.setdefault((req.dt, req.substeps), []).append(req)
        elif isinstance(req, CPGPeek):
            peeks.setdefault(req.dt, []).append(i)
        elif isinstance(req, Command):
            ctrl.setdefault((req.cfg, req.id_model.layout), []).append(i)
        elif isinstance(req, JointTargets):
            targets.setdefault((req.amp_cfg, req.cfg), []).append(i)
        else:
            own.setdefault(type(req), []).append(i)
    for (dt, substeps), group in steps.items():
        step_together([req.cpg for req in group], dt, substeps)
    for dt, idx in peeks.items():
        cpgs = [requests[i].cpg for i in idx]  # type: ignore[union-attr]
        for i, ahead in zip(idx, peek_together(cpgs, dt), strict=True):
            replies[i] = ahead
    for idx in targets.values():
        for i, q in zip(idx, _targets_together([requests[i] for i in idx]), strict=True):  # type: ignore[misc]
            replies[i] = q
    for idx in ctrl.values():
        for i, c in zip(idx, _commands_together([requests[i] for i in idx]), strict=True):  # type: ignore[misc]
            replies[i] = c
    for kind, idx in own.items():
        for i, r in zip(idx, kind.serve_batch([requests[i] for i in idx]), strict=True):
            replies[i] = r
    return replies


def _commands_together(reqs: list[Command]) -> list[FloatArray]:
    """The ctrl of :class:`Command` requests that share their control config and dof
    layout, as one batch."""
    if len(reqs) == 1:
        r = reqs[0]
        ids = r.id_model.ids
        one = commands(
            [r.id_model],
            [r.data],
            (r.q_prev[None], r.q_des[None], r.q_next[None]),
            r.dt,
            r.stance[None],
            ids.kp,
            ids.kv,
            r.cfg,
        )
        return [one[0]]
    ids = [r.id_model.ids for r in reqs]
    ctrl = commands(
        [r.id_model for r in reqs],
        [r.data for r in reqs],
        (
            np.array([r.q_prev for r in reqs]),
            np.array([r.q_des for r in reqs]),
            np.array([r.q_next for r in reqs]),
        ),
        np.array([[r.dt] for r in reqs]),
        np.array([r.stance for r in reqs]),
        np.array([i.kp for i in ids]),
        np.array([i.kv for i in ids]),
        reqs[0].cfg,
    )
    return list(ctrl)


def _targets(req: JointTargets) -> FloatArray:
    return joint_targets(
        normalised(req.states),
        req.amps,
        req.amp_cfg,
        req.cfg,
        req.scale,
        req.stance_angle,
        req.extension,
    )


def _targets_together(reqs: list[JointTargets]) -> list[FloatArray]:
    """:func:`_targets` of requests that share both configs, as one batch of rows."""
    if len(reqs) == 1:
        return [_targets(reqs[0])]
    rows = [len(r.states) for r in reqs]
    m = rows[0]
    same = all(k == m for k in rows)  # the actuation's requests: 2 rows (now, ahead) each

    def per_row(values: list[FloatArray]) -> FloatArray:
        """One robot's value on each of its rows."""
        if same:
            return np.repeat(np.array(values), m, axis=0)
        return np.concatenate(
            [np.broadcast_to(v, (k, *np.shape(v))) for v, k in zip(values, rows, strict=True)]
        )

    amps = Amplitudes(
        per_row([r.amps.theta_plus for r in reqs]),
        per_row([r.amps.theta_minus for r in reqs]),
        per_row([r.amps.u for r in reqs]),
    )
    q = joint_targets(
        normalised(np.concatenate([r.states for r in reqs])),
        amps,
        reqs[0].amp_cfg,
        reqs[0].cfg,
        per_row([np.array([r.scale]) for r in reqs]),  # (rows, 1): a fade-in per robot
        np.concatenate([r.stance_angle for r in reqs]),
        per_row([r.extension for r in reqs]),
    )
    if same:
        return list(q.reshape(len(reqs), m, q.shape[-1]))
    return np.split(q, np.cumsum(rows)[:-1])


def run_alone(steps: Steps[T]) -> T:
    """Run ``steps`` to its end, serving each request at once; its return value."""
    reply: Reply = None
    try:
        while True:
            reply = serve((steps.send(reply),))[0]
    except StopIteration as stop:
        return stop.value  # type: ignore[no-any-return]


def run_together(all_steps: Sequence[Steps[Any]]) -> list[Any]:
    """Run every generator of ``all_steps`` to its end in lockstep rounds (one request of
    each live generator per round, served by :func:`serve`); their return values in order.

    Each generator sees exactly the replies it would get from :func:`run_alone`."""
    if len(all_steps) == 1:
        return [run_alone(all_steps[0])]
    results: list[Any] = [None] * len(all_steps)
    pending: dict[int, Request] = {}
    for i, steps in enumerate(all_steps):
        try:
            pending[i] = next(steps)
        except StopIteration as stop:
            results[i] = stop.value
    while pending:
        live = list(pending)
        replies = serve([pending[i] for i in live])
        for i, reply in zip(live, replies, strict=True):
            try:
                pending[i] = all_steps[i].send(reply)
            except StopIteration as stop:
                results[i] = stop.value
                del pending[i]
    return results


def run_queue(
    jobs: Sequence[Callable[[int], Steps[T]]],
    slots: int,
    on_result: Callable[[int, T], None] | None = None,
) -> list[T]:
    """Run ``jobs`` in lockstep, at most ``slots`` at a time; their return values in order.

    Job ``j`` is called with the slot it runs in (0 .. slots - 1: e.g. which of ``slots``
    envs it may use) and returns its generator; when a job ends, the next one takes its
    slot, and ``on_result(j, value)`` is called at once (so a caller keeps what finished
    if a later job raises). Each job sees exactly the replies it would get from
    :func:`run_alone`."""
    if isinstance(slots, bool) or not isinstance(slots, int) or slots < 1:
        raise ValueError(f"slots={slots!r} must be an int >= 1")
    results: list[Any] = [None] * len(jobs)
    waiting = list(range(len(jobs)))[::-1]  # popped from the end: job 0 first
    free = list(range(min(slots, len(jobs))))[::-1]
    live: dict[int, tuple[int, Steps[T]]] = {}  # job -> (slot, generator)
    pending: dict[int, Request] = {}

    def finished(job: int, value: T) -> None:
        results[job] = value
        if on_result is not None:
            on_result(job, value)

    def start() -> None:
        while free and waiting:
            job, slot = waiting.pop(), free.pop()
            steps = jobs[job](slot)
            try:
                pending[job] = next(steps)
            except StopIteration as stop:
                free.append(slot)
                finished(job, stop.value)
                continue
            live[job] = (slot, steps)

    start()
    while pending:
        order = list(pending)
        replies = serve([pending[j] for j in order])
        for job, reply in zip(order, replies, strict=True):
            slot, steps = live[job]
            try:
                pending[job] = steps.send(reply)
            except StopIteration as stop:
                del pending[job], live[job]
                free.append(slot)
                finished(job, stop.value)
        start()
    return results


class _Replay:
    """Stands in, for one step, for the env below a wrapper: its ``step`` returns the
    result the env's ``step_requests`` computed in lockstep; anything else is the env's."""

    def __init__(self, env: Any, result: Any) -> None:
        self._env, self._result = env, result

    def step(self, action: Any) -> Any:
        return self._result

    def __getattr__(self, name: str) -> Any:
        return getattr(self._env, name)


def wrapped_step_requests(env: Any, action: Any) -> Steps[Any]:
    """``env.step(action)`` as lockstep requests, ``env`` a wrapper chain (``gym.make``'s
    TimeLimit and checkers, SB3's Monitor, ...) over an env with ``step_requests``: the
    innermost such env steps in lockstep, and its result then goes up through the
    wrappers' own ``step`` logic unchanged. A chain without one is a plain ``env.step``."""
    parent, inner = None, env
    while not callable(getattr(inner, "step_requests", None)):
        below = getattr(inner, "env", None)
        if below is None:
            return env.step(action)
        parent, inner = inner, below
    result = yield from inner.step_requests(action)
    if parent is None:
        return result
    parent.env = _Replay(inner, result)
    try:
        return env.step(action)
    finally:
        parent.env = inner
