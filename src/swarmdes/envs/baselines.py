"""Baselines in ``swarmdes/SwarmRecovery-v0``: the RBTS supervisor against random play.

Three policies over the same seeded episodes (episode i is ``reset(seed=seed + i)``):

* ``rbts``: the paper's strategy, the RBTS supervisor ("A Case Study in Recovery of
  Drones using Discrete-Event Systems", Burns et al., arXiv 2604.21740, Sec. II-B),
  read from ``info["rbts_action"]``;
* ``random``: a uniformly random action (``action_space.sample()``);
* ``masked-random``: a uniformly random action among those of ``info["action_mask"]``
  (the decisions the maximally permissive recovery supervisor allows).

Each row counts episodes that reached the OR, unsafe entries, stalls and truncations,
and the mean number of steps per episode; on the kinematic backend also the mean
simulated flight time per episode.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..des.errors import ModelError
from .gym_env import SwarmRecoveryEnv

__all__ = ["POLICIES", "BaselineRow", "BaselineResult", "run_baselines"]

#: The baseline policies, in the order the table lists them.
POLICIES: tuple[str, ...] = ("rbts", "random", "masked-random")


@dataclass(frozen=True)
class BaselineRow:
    policy: str
    episodes: int
    recovered: int
    unsafe: int
    stalled: int
    truncated: int
    steps: int
    #: Simulated seconds over all episodes (0 on the event backend, which has no clock).
    sim_seconds: float = 0.0

    @property
    def recovery_rate(self) -> float:
        return self.recovered / self.episodes

    @property
    def mean_steps(self) -> float:
        return self.steps / self.episodes

    @property
    def mean_sim_seconds(self) -> float:
        return self.sim_seconds / self.episodes

    def to_dict(self) -> dict[str, Any]:
        return {
            "policy": self.policy,
            "episodes": self.episodes,
            "recovery_rate": round(self.recovery_rate, 4),
            "recovered": self.recovered,
            "unsafe_entries": self.unsafe,
            "stalled": self.stalled,
            "truncated": self.truncated,
            "mean_steps": round(self.mean_steps, 2),
            "mean_sim_seconds": round(self.mean_sim_seconds, 2),
        }


@dataclass(frozen=True)
class BaselineResult:
    episodes: int
    seed: int
    max_steps: int
    rows: tuple[BaselineRow, ...]
    backend: str = "event"

    def row(self, policy: str) -> BaselineRow:
        return next(r for r in self.rows if r.policy == policy)

    def to_dict(self) -> dict[str, Any]:
        return {
            "episodes": self.episodes,
            "seed": self.seed,
            "max_steps": self.max_steps,
            "backend": self.backend,
            "rows": [r.to_dict() for r in self.rows],
        }

    def to_text(self) -> str:
        """A Markdown table, one row per policy (with the mean flight time when flown)."""
        flown = self.backend != "event"
        head = "| policy | recovery rate | unsafe entries | stalls | truncated | mean steps |"
        rule = "|---|---:|---:|---:|---:|---:|"
        lines = [head + (" mean sim time |" if flown else ""), rule + ("---:|" if flown else "")]
        for r in self.rows:
            line = (
                f"| {r.policy} | {r.recovery_rate:.1%} | {r.unsafe} | {r.stalled} | "
                f"{r.truncated} | {r.mean_steps:.1f} |"
            )
            lines.append(line + (f" {r.mean_sim_seconds:.1f} s |" if flown else ""))
        lines.append(
            f"\n{self.episodes} seeded episodes each (seeds {self.seed}..."
            f"{self.seed + self.episodes - 1}), at most {self.max_steps} steps, "
            f"{self.backend} backend"
        )
        return "\n".join(lines)


def _run(env: SwarmRecoveryEnv, policy: str, episodes: int, seed: int) -> BaselineRow:
    recovered = unsafe = stalled = truncated = steps = 0
    sim_seconds = 0.0
    for i in range(episodes):
        _obs, info = env.reset(seed=seed + i)
        env.action_space.seed(seed + i)
        while True:
            if policy == "rbts":
                action = int(info["rbts_action"])
            elif policy == "random":
                action = int(env.action_space.sample())
            else:
                action = int(env.action_space.sample(mask=info["action_mask"]))
            _obs, _r, term, trunc, info = env.step(action)
            steps += 1
            if term or trunc:
                recovered += info["recovered"]
                unsafe += info["unsafe"]
                stalled += info["stalled"]
                truncated += bool(trunc)
                sim_seconds += float(info["sim_time_s"])
                break
    return BaselineRow(policy, episodes, recovered, unsafe, stalled, truncated, steps, sim_seconds)


def run_baselines(
    episodes: int = 1000,
    seed: int = 0,
    max_steps: int = 200,
    policies: tuple[str, ...] = POLICIES,
    backend: str = "event",
) -> BaselineResult:
    """Run each policy over ``episodes`` seeded episodes of the default scenario pool.

    ``backend``: one of :data:`~swarmdes.envs.world.BACKENDS`; episode i of every
    policy is the same scenario (``reset(seed=seed + i)``) on either backend.
    """
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ModelError(f"episodes must be a positive integer, got {episodes!r}")
    for p in policies:
        if p not in POLICIES:
            raise ModelError(f"unknown policy {p!r} (choose from {', '.join(POLICIES)})")
    env = SwarmRecoveryEnv(max_steps=max_steps, backend=backend)
    rows = tuple(_run(env, p, episodes, seed) for p in policies)
    return BaselineResult(episodes, seed, max_steps, rows, backend)
