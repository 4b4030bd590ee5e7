"""Throughput of the scripted baseline, Ant-v5 and PPO training (issue 24, section 3).

Measures, interleaved in rounds so that a change of machine load hits all of them alike,
in process CPU time (``time.process_time``: other processes on a shared machine do not
count; PPO's torch runs on one thread, as in ``train/ppo.py``):

* ``scripted.n1``: ``env.step`` of the scripted baseline (zero-residual
  ``FrogCrossFoothold-v0``) on the dense suite's test layouts ``0 .. episodes - 1`` in turn;
  resets are timed apart (``reset_cpu_s``);
* ``scripted.batch``: the same for N robots (``--robots``, 32) at once, through the native
  vector env, whose robots step in lockstep with their CPG and joint-target work batched
  (``mode``); its rate is robot-seconds (simulated seconds summed over the robots) per CPU
  second. N = 1 runs the same vector env with one robot;
* ``ant``: ``env.step`` of Gymnasium's ``Ant-v5`` with uniform random actions;
* ``ppo``: SB3 PPO ``learn()`` on a ``DummyVecEnv`` of two foothold envs (dense suite's
  settings, generated layouts), rollout collection, resets and updates together: samples
  (env steps, one gait period each) and simulated seconds per CPU second;
* ``ppo_vector``: the same on the native vector env of eight robots in lockstep
  (``train.vec_sb3``), with the same samples per rollout;
* ``physics``: MuJoCo alone on the scripted baseline's trajectory: one robot's episode on the
  first layout is recorded (its start state and every control step's ``ctrl``), then
  replayed by ``mj_step`` with nothing else per step. Its rate over Ant-v5's,
  ``physics_over_ant``, is the ceiling of ``scripted_rtf_over_ant``: what a controller and
  env bookkeeping that cost nothing would reach.

Each measurement gets ``--seconds`` of CPU time in all, ``--seconds / --rounds`` per round
(at least one unit of work per round); its figure is the best (least disturbed) round, the
median is in the JSON too. Written to ``--json``, atomically:
``scripted_rtf_over_ant`` (N-robot scripted robot-seconds per CPU second over Ant-v5's
simulated seconds per CPU second), ``physics_over_ant``, ``batch_speedup`` (the N-robot
rate over the one-robot rate), the raw figures and the machine. Usage::

    python -m benchmarks.throughput [--episodes 3] [--seconds 30] [--rounds 3] [--json OUT]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Final

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium.vector import AutoresetMode
from numpy.typing import NDArray

from baselines.cli import bounded_int, positive_seconds
from baselines.policies import ScriptedPolicy
from baselines.provenance import code_source, machine, versions
from baselines.results_io import atomic_write_json, check_writable
from baselines.rollout import env_kwargs_for, make_env
from baselines.suites import DENSE, Suite
from benchmarks.control_steps import each_control_step
from benchmarks.step_rate import ANT_ID, CLOCKS

ROBOTS: Final = 32
"""Default N of the many-robot measurement (issue 24)."""
PPO_ENVS: Final = 2
PPO_N_STEPS: Final = 32
"""PPO rollout length per env: one rollout is ``PPO_N_STEPS * PPO_ENVS`` samples."""
PPO_VECTOR_ENVS: Final = 8
"""Robots of the vector-env PPO figure (``n_steps`` scaled to the same rollout)."""
N_MODE: Final = "lockstep"
"""How the N-robot figure is made: the native vector env, robots in lockstep."""
N_MODE_NOTE: Final = (
    "the native vector env of FrogCrossFoothold-v0: N robots in one process, each robot's "
    "controller Python on its own, the CPG integration, its look-ahead and the joint targets "
    "of all robots batched per control step (frog_env.lockstep); physics, inverse dynamics "
    "and the other stages still per robot"
)


@dataclass
class Rounds:
    """The per-round totals of one measurement."""

    units: list[float] = field(default_factory=list)
    """Work per round: robot-seconds simulated (or samples, for PPO's ``samples``)."""
    cpu: list[float] = field(default_factory=list)
    wall: list[float] = field(default_factory=list)

    def add(self, units: float, cpu: float, wall: float) -> None:
        self.units.append(units)
        self.cpu.append(cpu)
        self.wall.append(wall)

    def summary(self, unit: str) -> dict[str, Any]:
        """Best and median rate (``unit`` per CPU second), wall rate, the rounds."""
        rates = [u / c for u, c in zip(self.units, self.cpu, strict=True) if c > 0]
        walls = [u / w for u, w in zip(self.units, self.wall, strict=True) if w > 0]
        nan = float("nan")  # a round too short for the clock (written as null)
        return {
            f"{unit}_per_cpu_s": max(rates, default=nan),
            f"{unit}_per_cpu_s_median": statistics.median(rates) if rates else nan,
            f"{unit}_per_wall_s": max(walls, default=nan),
            "rounds": {unit: self.units, "cpu_s": self.cpu, "wall_s": self.wall},
        }


class ScriptedRobots:
    """N scripted robots on a suite's test layouts, stepped together: one native vector env
    (``gym.make_vec(..., vectorization_mode="vector_entry_point")``, autoreset disabled),
    whose robots run in lockstep with their CPG and joint-target work batched
    (:mod:`frog_env.lockstep`)."""

    def __init__(self, n: int, suite: Suite, episodes: int) -> None:
        self.policy = ScriptedPolicy()
        self.suite, self.episodes, self.n = suite, episodes, n
        self.venv = gym.make_vec(
            self.policy.env_id,
            num_envs=n,
            vectorization_mode="vector_entry_point",
            autoreset_mode=AutoresetMode.DISABLED,
            **env_kwargs_for(self.policy, suite),
        )
        self.robots = [self.venv.unwrapped.robot(k).unwrapped for k in range(n)]
        self.obs: Any = None
        self.next_index = [k % episodes for k in range(n)]
        self.reset_cpu, self.resets, self.env_steps = 0.0, 0, 0
        self._reset(np.ones(n, dtype=bool))

    def _reset(self, mask: NDArray[np.bool_]) -> None:
        """The robots of ``mask``, each on its next layout (``k``, ``k + 1``, ... modulo
        ``episodes``)."""
        seeds: list[int | None] = [None] * self.n
        layouts: list[Any] = [None] * self.n
        for k in np.nonzero(mask)[0].tolist():
            index = self.next_index[k]
            self.next_index[k] = (index + 1) % self.episodes
            seeds[k], layouts[k] = self.suite.episode_seed(index), self.suite.layout(index)
        cpu0 = time.process_time()
        obs, _ = self.venv.reset(seed=seeds, options={"layout": layouts, "reset_mask": mask})
        for k in np.nonzero(mask)[0].tolist():
            self.policy.reset(seeds[k])
        self.reset_cpu += time.process_time() - cpu0
        self.resets += int(mask.sum())
        self.obs = obs

    def step_all(self) -> tuple[float, float, float]:
        """One env step of every robot: robot-seconds simulated, CPU and wall s of the step
        (the resets of robots whose episode ended are timed apart)."""
        t0 = [float(r.data.time) for r in self.robots]
        cpu0, wall0 = time.process_time(), time.perf_counter()
        actions = np.stack([self.policy.act(o) for o in self.obs])
        self.obs, _, terminated, truncated, _ = self.venv.step(actions)
        cpu = time.process_time() - cpu0
        wall = time.perf_counter() - wall0
        now = [float(r.data.time) for r in self.robots]
        sim = sum(b - a for a, b in zip(t0, now, strict=True))
        self.env_steps += self.n
        ended = terminated | truncated | (np.asarray(now) >= self.suite.max_time)
        if ended.any():
            self._reset(ended)
        return sim, cpu, wall

    def round(self, budget: float, out: Rounds) -> None:
        """Step all robots until ``budget`` CPU seconds of steps are spent (at least once)."""
        sim = cpu = wall = 0.0
        while cpu < budget or sim == 0.0:
            s, c, w = self.step_all()
            sim, cpu, wall = sim + s, cpu + c, wall + w
        out.add(sim, cpu, wall)

    def close(self) -> None:
        self.venv.close()


class PhysicsReplay:
    """MuJoCo alone on a scripted trajectory: the start state and each control step's
    ``ctrl`` of one scripted episode (``suite``'s test layout 0, at most ``max_time``
    simulated seconds), replayed by ``mj_step`` with ``frame_skip`` substeps per control
    step, as the env steps it, and nothing else."""

    def __init__(self, suite: Suite, max_time: float = 20.0) -> None:
        policy = ScriptedPolicy()
        env = make_env(policy, suite)
        seed = suite.episode_seed(0)
        obs, _ = env.reset(seed=seed, options={"layout": suite.layout(0)})
        policy.reset(seed)
        sim = env.unwrapped.sim
        self.model, self.data, self.frame_skip = sim.model, sim.data, sim.frame_skip
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        self.spec = spec
        self.start = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, self.start, spec)
        ctrls: list[NDArray[np.float64]] = []
        with each_control_step(sim, lambda ctrl, _: ctrls.append(np.array(ctrl, np.float64))):
            while float(self.data.time) < max_time:
                obs, _, terminated, truncated, _ = env.step(policy.act(obs))
                if terminated or truncated:
                    break
        self.ctrls = np.stack(ctrls)
        self.env = env
        end = self.data.qpos.copy()
        self.replay()
        self.same_trajectory = bool(np.array_equal(self.data.qpos, end))
        """Whether the replay ends in the recorded episode's ``qpos``, bit for bit (it does
        when the env sets nothing but ``ctrl`` between control steps)."""

    def replay(self) -> float:
        """One replay of the recorded episode; its simulated seconds."""
        m, d, n = self.model, self.data, self.frame_skip
        mujoco.mj_setState(m, d, self.start, self.spec)
        t0 = float(d.time)
        for c in self.ctrls:
            d.ctrl[:] = c
            mujoco.mj_step(m, d, nstep=n)
        return float(d.time) - t0

    def round(self, budget: float, out: Rounds) -> None:
        """Replay until ``budget`` CPU seconds are spent (at least once)."""
        sim = cpu = wall = 0.0
        while cpu < budget or sim == 0.0:
            cpu0, wall0 = time.process_time(), time.perf_counter()
            sim += self.replay()
            cpu += time.process_time() - cpu0
            wall += time.perf_counter() - wall0
        out.add(sim, cpu, wall)

    def close(self) -> None:
        self.env.close()


def _ant_round(env: gym.Env, budget: float, out: Rounds) -> None:
    """Ant-v5 with random actions for ``budget`` CPU seconds (its resets count: cheap)."""
    dt = float(env.unwrapped.dt)
    t0 = {k: c() for k, c in CLOCKS.items()}
    n = 0
    while True:
        for _ in range(50):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            if terminated or truncated:
                env.reset()
        n += 50
        if CLOCKS["cpu"]() - t0["cpu"] >= budget:
            break
    elapsed = {k: c() - t0[k] for k, c in CLOCKS.items()}
    out.add(n * dt, elapsed["cpu"], elapsed["wall"])


class SimClock(gym.Wrapper):
    """Adds up the simulated seconds its env's steps advance (resets are not steps)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.simulated = 0.0

    def step(self, action: Any) -> Any:
        data = self.env.unwrapped.data
        t0 = float(data.time)
        result = self.env.step(action)
        self.simulated += float(data.time) - t0
        return result


def vec_sim_clock(venv: Any, robots: Sequence[gym.Env]) -> Any:
    """``venv`` (an SB3 vec env) in a wrapper whose ``simulated`` adds up the simulated
    seconds its robots' steps advance (a robot that ended in a step counts up to its end,
    its reset is not a step). Built here because SB3 is an optional extra."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class VecSimClock(VecEnvWrapper):
        def __init__(self) -> None:
            super().__init__(venv)
            self.simulated = 0.0
            self._before: list[float] = []

        def reset(self) -> Any:
            return self.venv.reset()

        def step_async(self, actions: Any) -> None:
            self._before = [float(r.data.time) for r in robots]
            self.venv.step_async(actions)

        def step_wait(self) -> Any:
            obs, rewards, dones, infos = self.venv.step_wait()
            for i, robot in enumerate(robots):
                end = float(infos[i]["time"]) if dones[i] else float(robot.data.time)
                self.simulated += end - self._before[i]
            return obs, rewards, dones, infos

    return VecSimClock()


class PPORun:
    """SB3 PPO on foothold envs; ``round`` runs ``learn()`` calls. ``vector=False``: a
    DummyVecEnv of :data:`PPO_ENVS` single envs; True: the native vector env of
    :data:`PPO_VECTOR_ENVS` robots in lockstep (``train.vec_sb3.make_sb3_vec_env``), with
    the same samples per rollout."""

    def __init__(self, suite: Suite, steps: int, seed: int = 0, vector: bool = False) -> None:
        import torch
        from stable_baselines3 import PPO
        from stable_baselines3.common.vec_env import DummyVecEnv

        torch.set_num_threads(1)
        policy = ScriptedPolicy()
        n_envs = PPO_VECTOR_ENVS if vector else PPO_ENVS
        if vector:
            from train.vec_sb3 import make_sb3_vec_env

            inner = make_sb3_vec_env(policy.env_id, n_envs, **env_kwargs_for(policy, suite))
            robots = [inner.venv.robot(i) for i in range(n_envs)]
            self.venv: Any = vec_sim_clock(inner, robots)
            self.clock: Any = self.venv
        else:
            self.clocks = [SimClock(make_env(policy, suite)) for _ in range(n_envs)]
            self.venv = DummyVecEnv([self._thunk(c) for c in self.clocks])
            self.clock = self
        self.venv.seed(seed)
        self.steps, self.n_envs, self.vector = steps, n_envs, vector
        n_steps = min(PPO_N_STEPS * PPO_ENVS // n_envs, max(1, steps // n_envs))
        self.model = PPO(
            "MlpPolicy",
            self.venv,
            n_steps=n_steps,
            batch_size=min(64, n_steps * n_envs),
            seed=seed,
            device="cpu",
            verbose=0,
        )
        self.samples = Rounds()

    @property
    def simulated(self) -> float:
        return sum(c.simulated for c in self.clocks)

    @staticmethod
    def _thunk(env: gym.Env) -> Callable[[], gym.Env]:
        return lambda: env

    def warm_up(self) -> None:
        """One rollout and update (first-call costs of torch and SB3), not timed."""
        self.model.learn(total_timesteps=1, reset_num_timesteps=True)

    def _learn(self) -> tuple[int, float, float, float]:
        sim0 = self.clock.simulated
        t0 = {k: c() for k, c in CLOCKS.items()}
        self.model.learn(total_timesteps=self.steps, reset_num_timesteps=True)
        elapsed = {k: c() - t0[k] for k, c in CLOCKS.items()}
        sim = self.clock.simulated - sim0
        return int(self.model.num_timesteps), sim, elapsed["cpu"], elapsed["wall"]

    def round(self, budget: float, out: Rounds) -> None:
        """``learn()`` calls until ``budget`` CPU seconds are spent (at least one)."""
        samples = sim = cpu = wall = 0.0
        while True:
            n, s, c, w = self._learn()
            samples, sim, cpu, wall = samples + n, sim + s, cpu + c, wall + w
            if cpu >= budget:
                break
        out.add(sim, cpu, wall)
        self.samples.add(samples, cpu, wall)

    def close(self) -> None:
        self.venv.close()


def measure(
    episodes: int = 3,
    seconds: float = 30.0,
    rounds: int = 3,
    robots: int = ROBOTS,
    ppo_steps: int = 256,
) -> dict[str, Any]:
    """Run the interleaved measurement (see the module docstring)."""
    suite = DENSE
    budget = seconds / rounds
    one = ScriptedRobots(1, suite, episodes)
    many = ScriptedRobots(robots, suite, episodes)
    ant = gym.make(ANT_ID)
    ant.reset(seed=0)
    ant.action_space.seed(0)
    ppo = PPORun(suite, ppo_steps)
    ppo_vec = PPORun(suite, ppo_steps, vector=True)
    physics = PhysicsReplay(suite)
    # Warm-up: first-call costs and caches of every path.
    one.round(0.0, Rounds())
    many.round(0.0, Rounds())
    _ant_round(ant, 0.0, Rounds())
    ppo.warm_up()
    ppo_vec.warm_up()
    physics.round(0.0, Rounds())
    res = {k: Rounds() for k in ("n1", "n", "ant", "ppo", "ppo_vec", "physics")}
    for _ in range(rounds):
        one.round(budget, res["n1"])
        many.round(budget, res["n"])
        _ant_round(ant, budget, res["ant"])
        ppo.round(budget, res["ppo"])
        ppo_vec.round(budget, res["ppo_vec"])
        physics.round(budget, res["physics"])
    n1 = res["n1"].summary("robot_sim_s")
    nn = res["n"].summary("robot_sim_s")
    ant_fig = res["ant"].summary("sim_s")
    physics_fig = res["physics"].summary("sim_s")
    sim_fig, sample_fig = res["ppo"].summary("sim_s"), ppo.samples.summary("samples")
    rounds_fig = {"samples": sample_fig.pop("rounds")["samples"], **sim_fig.pop("rounds")}
    ppo_fig = {**sample_fig, **sim_fig, "rounds": rounds_fig}
    vec_sim, vec_samples = res["ppo_vec"].summary("sim_s"), ppo_vec.samples.summary("samples")
    vec_rounds = {"samples": vec_samples.pop("rounds")["samples"], **vec_sim.pop("rounds")}
    ppo_vec_fig = {**vec_samples, **vec_sim, "rounds": vec_rounds}
    rate_n1, rate_n = n1["robot_sim_s_per_cpu_s"], nn["robot_sim_s_per_cpu_s"]
    for r in (one, many):
        r.close()
    ppo.close()
    ppo_vec.close()
    physics.close()
    ant_dt = float(ant.unwrapped.dt)
    ant.close()
    return {
        "scripted_rtf_over_ant": rate_n / ant_fig["sim_s_per_cpu_s"],
        "physics_over_ant": physics_fig["sim_s_per_cpu_s"] / ant_fig["sim_s_per_cpu_s"],
        "batch_speedup": rate_n / rate_n1,
        "scripted": {
            "env_id": one.policy.env_id,
            "suite": suite.name,
            "layouts": list(range(episodes)),
            "n1": {
                "robots": 1,
                **n1,
                "env_steps": one.env_steps,
                "resets": one.resets,
                "reset_cpu_s": one.reset_cpu / one.resets,
            },
            "batch": {
                "robots": robots,
                "mode": N_MODE,
                "note": N_MODE_NOTE,
                **nn,
                "env_steps": many.env_steps,
                "resets": many.resets,
                "reset_cpu_s": many.reset_cpu / many.resets,
            },
        },
        "ant": {"env_id": ANT_ID, "actions": "uniform random", "dt": ant_dt, **ant_fig},
        "physics": {
            "what": "mj_step alone, replaying one scripted episode's ctrl (layout 0)",
            "frame_skip": physics.frame_skip,
            "control_steps": len(physics.ctrls),
            "same_trajectory": physics.same_trajectory,
            **physics_fig,
        },
        "ppo": {
            "env_id": one.policy.env_id,
            "suite_settings": suite.name,
            "n_envs": PPO_ENVS,
            "n_steps": ppo.model.n_steps,
            "learn_timesteps": ppo_steps,
            "torch_threads": 1,
            **ppo_fig,
        },
        "ppo_vector": {
            "env_id": one.policy.env_id,
            "suite_settings": suite.name,
            "vec_env": "train.vec_sb3.make_sb3_vec_env (native vector env, robots in lockstep)",
            "n_envs": PPO_VECTOR_ENVS,
            "n_steps": ppo_vec.model.n_steps,
            "learn_timesteps": ppo_steps,
            "torch_threads": 1,
            **ppo_vec_fig,
        },
        "clock": "process CPU time, best round (medians and wall-clock rates beside)",
        "seconds": seconds,
        "rounds": rounds,
        "budget_per_round_s": budget,
        "machine": machine(),
        "versions": versions(),
        "source": code_source(),
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.throughput", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "--episodes", type=bounded_int(1, 1000), default=3, help="dense test layouts cycled"
    )
    parser.add_argument(
        "--seconds", type=positive_seconds, default=30.0, help="CPU s per measurement, all rounds"
    )
    parser.add_argument(
        "--rounds", type=bounded_int(1, 100), default=3, help="interleaved rounds (best counts)"
    )
    parser.add_argument(
        "--robots", type=bounded_int(1, 1024), default=ROBOTS, help="N of the many-robot figure"
    )
    parser.add_argument(
        "--ppo-steps", type=bounded_int(2, 100_000), default=256, help="timesteps per learn()"
    )
    parser.add_argument("--json", help="write the results to this file")
    args = parser.parse_args(argv)
    if args.json is not None:
        try:
            check_writable(args.json, "--json")
        except ValueError as err:
            parser.error(str(err))
    res = measure(args.episodes, args.seconds, args.rounds, args.robots, args.ppo_steps)
    s = res["scripted"]
    print(
        f"scripted N=1      x{s['n1']['robot_sim_s_per_cpu_s']:8.1f} sim s per CPU s  "
        f"(reset {s['n1']['reset_cpu_s']:.3f} CPU s)\n"
        f"scripted N={s['batch']['robots']:<6d} x{s['batch']['robot_sim_s_per_cpu_s']:8.1f} "
        f"robot-s per CPU s ({s['batch']['mode']})\n"
        f"Ant-v5            x{res['ant']['sim_s_per_cpu_s']:8.1f} sim s per CPU s\n"
        f"physics only      x{res['physics']['sim_s_per_cpu_s']:8.1f} sim s per CPU s "
        f"(mj_step replaying the scripted ctrl)\n"
        f"PPO               {res['ppo']['samples_per_cpu_s']:9.1f} samples per CPU s, "
        f"x{res['ppo']['sim_s_per_cpu_s']:.1f} sim s per CPU s (DummyVecEnv of {PPO_ENVS})\n"
        f"PPO vector env    {res['ppo_vector']['samples_per_cpu_s']:9.1f} samples per CPU s, "
        f"x{res['ppo_vector']['sim_s_per_cpu_s']:.1f} sim s per CPU s "
        f"({PPO_VECTOR_ENVS} robots in lockstep)\n"
        f"scripted_rtf_over_ant {res['scripted_rtf_over_ant']:.4f}   "
        f"physics_over_ant {res['physics_over_ant']:.4f}   "
        f"batch_speedup {res['batch_speedup']:.3f}"
    )
    if args.json is not None:
        atomic_write_json(args.json, res)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
