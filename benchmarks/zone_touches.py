"""Where the scripted baseline's zone touches come from.

    python -m benchmarks.zone_touches results/scripted_50.json [--suite dense noisy] \\
        [--json zone_touches.json]

Reads a results file of ``baselines.evaluate --policy scripted``, reruns every episode in it
that had a violation (same suite, split and layout index, same env seed: the run is
deterministic) and compares the episode's first touchdown inside a zone with the foothold
the controller had planned for that leg (``ScriptedController.footholds``). Each touch
falls in one of four classes, decided by where the *planned* foothold lies against the
touched zone's x-extent on the true layout:

* ``planned inside``: the plan put the foot in the zone (a map error: the ``noisy``
  suite's boundary noise, or drift of the foot track);
* ``ahead at near edge``: planned before the zone, landed in it, past its rear edge;
* ``short of far edge``: planned beyond the zone, landed in it, short of its front edge;
* ``other`` (e.g. a foot that slid sideways into a zone).

Per touch it also prints the leg, the gait of the period, the touchdown's error against the
plan, the planned clearance to the zone (m), and how the foot got there: ``landed`` (it came
down from a swing, at least ``SWING_RISE`` above where it touched since its previous
touchdown) or ``slid`` (it never rose that far: a barely loaded stance foot, pushed along
the ground, lost and regained contact more than ``sim.RETOUCH_DISTANCE`` further on, inside
the zone). A clearance below the planner's margin means the plan itself was off (map
noise, or a foot track drifted onto a zone the plan did not see on it). The figures quoted
in docs/paper-mapping.md ("Known open problems") come from this script.
"""

from __future__ import annotations

import argparse
import collections
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from baselines.policies import Policy, load_policy
from baselines.results_io import atomic_write_json, load_results
from baselines.rollout import make_env, run_episode
from baselines.suites import get_suite
from benchmarks.control_steps import each_control_step
from frog_env.constants import HIP_X, LEGS
from frog_env.planner import PlannerConfig
from frog_env.sim import Touchdown, points_in_rectangles
from frog_env.terrain import Layout, Obstacle

CLASSES = ("planned inside", "ahead at near edge", "short of far edge", "other")
SWING_RISE = 0.02
"""m a foot must have risen above its touchdown height, since the leg's previous touchdown,
for the touch to count as a landing rather than a slide."""


@dataclass(frozen=True)
class ZoneTouch:
    """The first touchdown inside a zone of one episode, against its planned foothold."""

    layout: str
    outcome: str
    leg: str
    fore: bool
    gait: str
    t: float
    planned_x: float
    actual_x: float
    zone_x: tuple[float, float]
    clearance: float
    """Distance (m) from the planned foothold to the zone's nearer x edge; < 0 inside."""
    kind: str
    rise: float
    """Highest the foot rose (m) above this touchdown's height since its previous one."""
    landed_x: float
    """x (m) of the leg's last touchdown from a swing: this one if it ``landed``, where the
    stance began if it ``slid`` (NaN if none yet)."""

    @property
    def how(self) -> str:
        """``"landed"`` (from a swing) or ``"slid"`` (along the ground, see module doc)."""
        return "landed" if self.rise >= SWING_RISE else "slid"


def touched_zone(layout: Layout, x: float, y: float) -> Obstacle | None:
    """The obstacle of ``layout`` holding the point (x, y), or None; edges count as inside,
    the rule by which the simulator counts a violation (``sim.points_in_rectangles``)."""
    for ob in layout.obstacles:
        if points_in_rectangles((x, y), (ob.x_min, ob.x_max, ob.y_min, ob.y_max))[0]:
            return ob
    return None


def classify_touch(planned: float, zone: tuple[float, float]) -> tuple[str, float]:
    """(class, clearance) of a touch in a zone spanning ``zone`` (x_min, x_max) whose foot
    was planned at ``planned`` (m)."""
    lo, hi = zone
    if lo <= planned <= hi:
        return "planned inside", -min(planned - lo, hi - planned)
    if planned < lo:
        return "ahead at near edge", lo - planned
    return "short of far edge", planned - hi


def first_touch(episode: dict[str, Any], policy: Policy) -> ZoneTouch | None:
    """Rerun ``episode`` (a results entry) and return its first touchdown in a zone."""
    suite = get_suite(episode["suite"])
    env = make_env(policy, suite)
    base = env.unwrapped
    touches: list[tuple[Touchdown, float, float]] = []
    feet = base.sim.ids.foot_sites
    peak = np.full(len(LEGS), -np.inf)  # highest foot z since each leg's last touchdown
    landing = np.full(len(LEGS), np.nan)  # x of each leg's last touchdown from a swing

    def spy(ctrl: Any, out: Any) -> None:
        del ctrl
        z = base.data.site_xpos[feet, 2]
        np.maximum(peak, z, out=peak)
        for td in out[0]:
            i = LEGS.index(td.leg)
            rise = float(peak[i] - z[i])
            if rise >= SWING_RISE:
                landing[i] = td.x
            if td.in_zone:
                touches.append((td, rise, float(landing[i])))
            peak[i] = z[i]

    try:
        with each_control_step(base.sim, spy):
            result = run_episode(env, policy, suite, int(episode["index"]), episode["split"])
    finally:
        env.close()
    if not touches:
        return None
    td, rise, landed_x = touches[0]
    ctl = base.controller
    leg = LEGS.index(td.leg)
    logs = [f for f in ctl.footholds if f.leg == leg]
    periods = [p for p in ctl.periods if p.t <= td.t]
    zone = touched_zone(base.sim.layout, td.x, td.y)
    if not logs or zone is None:
        return None
    log = min(logs, key=lambda f: abs(f.t - td.t))
    kind, clearance = classify_touch(log.planned_x, (zone.x_min, zone.x_max))
    error = log.actual_x - log.planned_x
    if (kind == "ahead at near edge" and error <= 0) or (
        kind == "short of far edge" and error >= 0
    ):
        kind = "other"
    return ZoneTouch(
        layout=str(result["layout"]),
        outcome=str(result["outcome"]),
        leg=td.leg,
        fore=HIP_X[leg] > 0,
        gait=periods[-1].gait if periods else "-",
        t=td.t,
        planned_x=log.planned_x,
        actual_x=log.actual_x,
        zone_x=(zone.x_min, zone.x_max),
        clearance=clearance,
        kind=kind,
        rise=rise,
        landed_x=landed_x,
    )


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("results", help="results JSON of baselines.evaluate --policy scripted")
    parser.add_argument("--suite", nargs="+", default=None, help="only these suites")
    parser.add_argument("--json", default=None, help="write the touches to this file")
    args = parser.parse_args(argv)
    try:
        results = load_results(args.results)
    except ValueError as err:
        parser.error(str(err))
    spec = results.get("policy", {}).get("spec")
    if spec != "scripted":
        parser.error(f"{args.results}: policy spec {spec!r}; this benchmark reruns 'scripted'")
    episodes = [
        e
        for e in results["episodes"]
        if e["violations"] > 0 and (args.suite is None or e["suite"] in args.suite)
    ]
    policy = load_policy(spec)
    touches = [t for t in (first_touch(e, policy) for e in episodes) if t is not None]
    print(
        f"{'layout':14s} {'outcome':9s} leg  gait  planned  actual  error  clearance  how    "
        "landed  class"
    )
    for t in touches:
        print(
            f"{t.layout:14s} {t.outcome:9s} {t.leg:4s} {t.gait:5s} {t.planned_x:7.3f} "
            f"{t.actual_x:7.3f} {t.actual_x - t.planned_x:+6.3f} {t.clearance:+9.3f}  "
            f"{t.how:6s} {t.landed_x - t.planned_x:+6.3f}  {t.kind}"
        )
    counts = collections.Counter((t.kind, "fore" if t.fore else "hind") for t in touches)
    slid = collections.Counter(t.kind for t in touches if t.how == "slid")
    margin = PlannerConfig().margin
    close = collections.Counter(t.kind for t in touches if t.clearance < margin)
    print(f"\n{len(touches)} touches in {len(episodes)} episodes with a violation")
    print(f"  (close: planned less than the planner's margin, {margin} m, from the true zone)")
    for kind in CLASSES:
        fore, hind = counts[(kind, "fore")], counts[(kind, "hind")]
        print(
            f"  {kind:20s} {fore + hind:3d}  (fore {fore}, hind {hind}; close {close[kind]}; "
            f"slid {slid[kind]})"
        )
    out = {
        "results": str(args.results),
        "touches": [{**asdict(t), "how": t.how} for t in touches],
        "counts": {f"{k} ({leg})": n for (k, leg), n in sorted(counts.items())},
        "close": dict(close),
        "slid": dict(slid),
    }
    if args.json:
        atomic_write_json(args.json, out)
    return out


if __name__ == "__main__":
    main()
