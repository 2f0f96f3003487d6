"""A PettingZoo ``ParallelEnv``: one agent per drone of the swarm.

``drones`` agents ``drone_0`` ... ``drone_{n-1}``; ``lost`` of them (drawn with the
seed) are lost, each in its own seeded scenario, or, with ``estimates``, one lost drone
per given estimate: the several-lost scenario of :mod:`swarmdes.mission.multi`
(docs/design.md, the several-lost composition), where every lost drone runs its own
copy of the supervisor stack over its own events, so their worlds are independent
(:mod:`.world`). A lost drone
in PRIMARY mode chooses its decisions exactly as in ``swarmdes/SwarmRecovery-v0``.
The patrolling drones' actions are the nominal supervisor's: their action space is
``Discrete(1)`` (action 0, "follow the nominal patrol"), their mode NOMINAL and their
estimate the OR. A lost drone that reaches the OR rejoins (mode SECONDARY, reward +1)
and continues as a patrolling drone (its actions are then ignored; the mask allows
only 0); one that stalls or enters an unsafe zone is terminated (reward -1). The
episode ends, every remaining agent terminated, when no drone is in PRIMARY any
more; ``max_steps`` truncates every agent.

``backend="kinematic"`` flies every lost drone as in ``swarmdes/SwarmRecovery-v0``
(each in its own world: the lost drones do not see one another, and no separation
is kept between them); with ``continuous_state=True`` every observation holds
``position`` and ``velocity``, for a patrolling drone the OR's centre at the transit
altitude and zero (the patrol itself is not flown here). ``info["sim_time_s"]`` is a
lost drone's simulated time; one step of the swarm is one decision of each lost drone
in PRIMARY, so the lost drones' clocks need not agree.
"""

from __future__ import annotations

import random
from typing import Any, ClassVar

from ..des.errors import ModelError
from ..foundation.extras import require
from ..mission.grid import MapSpec, ZoneEstimate
from ..recovery.modes import MODES, NOMINAL, PRIMARY
from .gym_env import check_backend, mask_of, observation_space_of, observe
from .render import draw_map
from .world import RecoveryWorld, default_scenarios, make_world

pz: Any = require("pettingzoo", "envs")
gym: Any = require("gymnasium", "envs")
np: Any = require("numpy", "envs")
_ParallelEnv: Any = pz.ParallelEnv

__all__ = ["SwarmRecoveryParallelEnv", "MAX_DRONES"]

#: The most drones (agents) an environment holds. Each has its own spaces, so
#: ``drones=10**18`` would fill the memory before the first reset; the simulation's
#: swarm fits far fewer into an OR sub-zone (16 at the default spacing), and 10,000
#: agents build in under a second.
MAX_DRONES = 10_000


class SwarmRecoveryParallelEnv(_ParallelEnv):  # type: ignore[misc]
    """The swarm as agents (see the module docstring)."""

    metadata: ClassVar[dict[str, Any]] = {
        "name": "swarmdes_swarm_recovery_v0",
        "render_modes": ["rgb_array"],
    }

    def __init__(
        self,
        drones: int = 10,
        lost: int = 1,
        estimate: tuple[int, ...] | None = None,
        estimates: tuple[tuple[int, ...], ...] | None = None,
        map: MapSpec | None = None,
        max_steps: int = 200,
        render_mode: str | None = None,
        backend: str = "event",
        continuous_state: bool = False,
        flight_dt: float | None = None,
    ) -> None:
        check_backend(backend, continuous_state, flight_dt)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ModelError(f"render_mode {render_mode!r} is not one of rgb_array")
        self.backend = backend
        self.continuous_state = bool(continuous_state)
        self.flight_dt = flight_dt
        if isinstance(drones, bool) or not isinstance(drones, int) or drones < 1:
            raise ModelError(f"drones must be a positive integer, got {drones!r}")
        if drones > MAX_DRONES:
            raise ModelError(f"drones={drones} is over the limit of {MAX_DRONES:,} agents")
        self.map = map if map is not None else MapSpec()
        self.fixed: tuple[ZoneEstimate, ...] | None = None
        if estimates is not None:
            if estimate is not None:
                raise ModelError("give either estimate or estimates, not both")
            self.fixed = tuple(self.map.validate_estimate(e) for e in estimates)
            lost = len(self.fixed)
        if isinstance(lost, bool) or not isinstance(lost, int) or not 1 <= lost <= drones:
            raise ModelError(f"lost must be between 1 and drones ({drones}), got {lost!r}")
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
            raise ModelError(f"max_steps must be a positive integer, got {max_steps!r}")
        if self.fixed is not None:
            self.pool: tuple[ZoneEstimate, ...] = self.fixed
        elif estimate is not None:
            self.pool = (self.map.validate_estimate(estimate),)
        else:
            self.pool = default_scenarios(self.map)
        for est in self.pool:  # refuse a non-recoverable estimate now, not at reset
            make_world(backend, self.map, est, est[0], random.Random(0), flight_dt)
        self.lost = lost
        self.max_steps = max_steps
        self.render_mode = render_mode
        self.possible_agents = [f"drone_{i}" for i in range(drones)]
        probe = make_world(
            backend, self.map, self.pool[0], self.pool[0][0], random.Random(0), flight_dt
        )
        self._num_actions = probe.num_actions
        # One space object per agent, returned each time (PettingZoo seeds them).
        self._obs_spaces = {
            a: observation_space_of(self.map, len(probe.event_names()), self.continuous_state)
            for a in self.possible_agents
        }
        self._act_spaces = {a: gym.spaces.Discrete(probe.num_actions) for a in self.possible_agents}
        self._event_names = probe.event_names()
        self.worlds: dict[str, RecoveryWorld] = {}
        self.agents: list[str] = []
        self.steps = 0
        self._rng = random.Random()
        self._patrol_state: tuple[Any, Any] = (None, None)
        if self.continuous_state:
            from .kinematic import rest_state

            pos, vel = rest_state(self.map, self.map.or_zone)
            self._patrol_state = (
                np.array(pos, dtype=np.float32),
                np.array(vel, dtype=np.float32),
            )

    def observation_space(self, agent: str) -> Any:
        """The observation space of ``agent`` (one object per agent)."""
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> Any:
        """The action space of ``agent`` (one object per agent)."""
        # Every agent may be lost in some episode, so each has the lost drone's space;
        # a patrolling drone's only allowed action (its mask) is 0.
        return self._act_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Start an episode: draw the lost drones and their scenarios with ``seed``."""
        self._rng = random.Random(seed)
        rng = self._rng
        self.agents = list(self.possible_agents)
        self.steps = 0
        self.worlds = {}
        for k, agent in enumerate(rng.sample(self.agents, self.lost)):
            est = (
                self.fixed[k]
                if self.fixed is not None
                else self.pool[rng.randrange(len(self.pool))]
            )
            start = est[rng.randrange(len(est))]
            self.worlds[agent] = make_world(
                self.backend,
                self.map,
                est,
                start,
                random.Random(rng.getrandbits(62)),
                self.flight_dt,
            )
        return {a: self._observe(a) for a in self.agents}, {a: self._info(a) for a in self.agents}

    def _observe(self, agent: str) -> dict[str, Any]:
        w = self.worlds.get(agent)
        if w is not None:
            return observe(w, self.continuous_state)
        est = np.zeros(self.map.num_zones + 1, dtype=np.int8)
        est[self.map.or_zone] = 1
        obs: dict[str, Any] = {"estimate": est, "last_event": 0, "mode": MODES.index(NOMINAL)}
        if self.continuous_state:
            obs["position"], obs["velocity"] = self._patrol_state
        return obs

    def _info(self, agent: str) -> dict[str, Any]:
        w = self.worlds.get(agent)
        if w is None or w.mode != PRIMARY:
            mask = np.zeros(self._num_actions, dtype=np.int8)
            mask[0] = 1
            return {
                "action_mask": mask,
                "lost": w is not None,
                "rbts_action": 0,
                "sim_time_s": 0.0 if w is None else w.sim_time,
            }
        rbts = w.rbts_action()
        return {
            "action_mask": mask_of(w),
            "lost": True,
            "rbts_action": -1 if rbts is None else rbts,
            "zone": w.true_zone(),
            "sim_time_s": w.sim_time,
        }

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[dict[str, Any], dict[str, float], dict[str, bool], dict[str, bool], dict[str, Any]]:
        """Apply every live agent's action; the five dicts of the parallel API."""
        rewards = {a: 0.0 for a in self.agents}
        terminations = {a: False for a in self.agents}
        for agent in self.agents:
            w = self.worlds.get(agent)
            if w is None or w.mode != PRIMARY:
                continue
            if agent not in actions:
                raise ModelError(f"step() needs an action for {agent}, which is searching")
            outcome = w.step(actions[agent])  # the world checks it (world.action_index)
            rewards[agent] = outcome.reward
            if outcome.unsafe or outcome.stalled:
                terminations[agent] = True
        self.steps += 1
        searching = any(
            w.mode == PRIMARY for a, w in self.worlds.items() if not terminations.get(a, True)
        )
        if not searching:
            terminations = {a: True for a in self.agents}
        truncated = searching and self.steps >= self.max_steps
        truncations = {a: truncated for a in self.agents}
        obs = {a: self._observe(a) for a in self.agents}
        infos = {a: self._info(a) for a in self.agents}
        self.agents = [a for a in self.agents if not (terminations[a] or truncations[a])]
        return obs, rewards, terminations, truncations, infos

    def render(self) -> Any:
        """An ``rgb_array`` frame: every lost drone and the union of their estimates."""
        if self.render_mode != "rgb_array":
            return None
        est: set[int] = set()
        where: list[int] = []
        for w in self.worlds.values():
            est |= w.estimate_zones()
            where.append(w.true_zone())
        return draw_map(self.map, est, where, np)
