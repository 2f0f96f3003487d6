"""``swarmdes/SwarmRecovery-v0``: the Gymnasium environment of one lost drone.

One episode is one primary recovery (:mod:`.world`): a seeded scenario (map, estimate,
true start zone, backend) and, each step, the lost drone's next control decision.
The spaces, reward and termination are documented in docs/envs.md; in short:

* action: ``Discrete(1 + #controllable events)``: 0 enables no controllable event,
  k enables the k-th (γ = Σuc ∪ C, at most one event in C);
* observation: ``Dict(estimate=MultiBinary(zones + 1), last_event=Discrete(events + 1),
  mode=Discrete(4))``: the zones of the supervisor's estimate (index 0 is the NFZ),
  the last observed event (0: none; k: the (k-1)-th event of the game order) and the
  switching mode (:data:`swarmdes.recovery.modes.MODES`);
* ``info["action_mask"]``: ``int8`` array, 1 for the decisions the recovery
  supervisor allows; ``info["rbts_action"]``: the paper's strategy (-1 off it);
* with ``continuous_state=True`` (kinematic backend only) the observation also holds
  ``position`` and ``velocity``: ``Box(3)`` each, float32, the lost drone's position
  (m, world frame, z up) and velocity (m/s);
* ``info["sim_time_s"]``: simulated seconds since the reset (0 on the event backend);
* reward: +1 on reaching the OR (terminates), -1 on an unsafe entry (an unsafe zone or
  the NFZ; terminates), -1 on a stall (no event of γ feasible; terminates), -0.01 a
  step otherwise; ``max_steps`` truncates.
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from typing import Any, ClassVar

from ..des.errors import ModelError
from ..foundation.extras import require
from ..mission.grid import MapSpec
from ..recovery.modes import MODES, PRIMARY
from .render import draw_map
from .world import (
    BACKENDS,
    MODE_INDEX,
    RecoveryWorld,
    StepOutcome,
    default_scenarios,
    make_world,
)

gym: Any = require("gymnasium", "envs")
np: Any = require("numpy", "envs")
spaces: Any = gym.spaces
_Env: Any = gym.Env

__all__ = ["SwarmRecoveryEnv", "observation_space_of"]


def observation_space_of(spec: MapSpec, num_events: int, continuous: bool = False) -> Any:
    """The observation space of a map (one lost drone's view), with the continuous part."""
    parts: dict[str, Any] = {
        "estimate": spaces.MultiBinary(spec.num_zones + 1),
        "last_event": spaces.Discrete(num_events + 1),
        "mode": spaces.Discrete(len(MODES)),
    }
    if continuous:
        from .kinematic import continuous_bounds

        low, high, speed = (np.array(b, dtype=np.float32) for b in continuous_bounds(spec))
        parts["position"] = spaces.Box(low, high, dtype=np.float32)
        parts["velocity"] = spaces.Box(-speed, speed, dtype=np.float32)
    return spaces.Dict(parts)


def observe(world: RecoveryWorld, continuous: bool = False) -> dict[str, Any]:
    """The observation of a world (also used by the PettingZoo environment)."""
    est = np.zeros(world.spec.num_zones + 1, dtype=np.int8)
    for z in world.estimate_zones():
        est[z] = 1
    names = world.event_names()
    last = 0 if world.last_event is None else 1 + names.index(world.last_event)
    obs: dict[str, Any] = {"estimate": est, "last_event": last, "mode": MODE_INDEX[world.mode]}
    if continuous:
        pos, vel = world.continuous_state()
        obs["position"] = np.array(pos, dtype=np.float32)
        obs["velocity"] = np.array(vel, dtype=np.float32)
    return obs


def check_backend(backend: str, continuous_state: bool, flight_dt: float | None) -> None:
    """Refuse an unknown backend, or a continuous state or flight step without flight."""
    if not isinstance(backend, str) or backend not in BACKENDS:
        raise ModelError(f"backend {backend!r} is not one of {', '.join(BACKENDS)}")
    if not isinstance(continuous_state, bool | np.bool_):
        # bool("no") is True: a string here would silently switch it on
        raise ModelError(f"continuous_state must be True or False, got {continuous_state!r}")
    if backend != "kinematic" and continuous_state:
        raise ModelError("continuous_state=True needs backend='kinematic'")
    if backend != "kinematic" and flight_dt is not None:
        raise ModelError("flight_dt is a setting of backend='kinematic'")


def mask_of(world: RecoveryWorld) -> Any:
    mask = np.zeros(world.num_actions, dtype=np.int8)
    for a in world.allowed_actions():
        mask[a] = 1
    return mask


class SwarmRecoveryEnv(_Env):  # type: ignore[misc]
    """One lost drone choosing its discrete decisions (see the module docstring).

    ``estimate``/``start``: a fixed scenario; left out, each reset draws a recoverable
    Table I estimate and a start zone in it with the seed. ``reset(options=...)`` may
    override both (``{"estimate": [1, 2], "start": 2}``). ``backend``: ``event`` or
    ``kinematic`` (:data:`~swarmdes.envs.world.BACKENDS`); ``continuous_state`` adds
    the lost drone's position and velocity to the observation (kinematic only);
    ``flight_dt`` is the kinematic integration step (default 1/48 s).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        estimate: Sequence[int] | None = None,
        start: int | None = None,
        map: MapSpec | None = None,
        backend: str = "event",
        max_steps: int = 200,
        render_mode: str | None = None,
        continuous_state: bool = False,
        flight_dt: float | None = None,
    ) -> None:
        check_backend(backend, continuous_state, flight_dt)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ModelError(f"render_mode {render_mode!r} is not one of rgb_array")
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
            raise ModelError(f"max_steps must be a positive integer, got {max_steps!r}")
        self.map = map if map is not None else MapSpec()
        self.backend = backend
        self.continuous_state = bool(continuous_state)
        self.flight_dt = flight_dt
        self.max_steps = max_steps
        self.render_mode = render_mode
        self.pool = (
            (self.map.validate_estimate(estimate),)
            if estimate is not None
            else default_scenarios(self.map)
        )
        self.fixed_start = start
        # A probe world fixes the spaces (the game's alphabet is the map's, not the
        # estimate's) and checks the scenario now rather than at the first reset.
        probe = make_world(
            backend,
            self.map,
            self.pool[0],
            start if start is not None else self.pool[0][0],
            random.Random(0),
            flight_dt,
        )
        self.action_names = probe.action_names()
        self.event_names = probe.event_names()
        self.action_space = spaces.Discrete(probe.num_actions)
        self.observation_space = observation_space_of(
            self.map, len(self.event_names), self.continuous_state
        )
        self.world: RecoveryWorld = probe
        self.steps = 0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Start an episode (seeded by ``seed``); ``options`` may fix estimate and start."""
        super().reset(seed=seed)
        options = options or {}
        unknown = sorted(set(options) - {"estimate", "start"})
        if unknown:
            raise ModelError(f"reset options {unknown} are not estimate or start")
        rng = self.np_random
        if "estimate" in options:
            estimate = self.map.validate_estimate(options["estimate"])
        else:
            estimate = self.pool[int(rng.integers(len(self.pool)))]
        if "start" in options and options["start"] not in estimate:
            # it used to be replaced by a random zone of the estimate, silently
            raise ModelError(
                f"reset option start={options['start']!r} is not a zone of the estimate "
                f"{{{', '.join(map(str, estimate))}}}"
            )
        start = options.get("start", self.fixed_start)
        if start is None or start not in estimate:
            start = estimate[int(rng.integers(len(estimate)))]
        self.world = make_world(
            self.backend,
            self.map,
            estimate,
            start,
            random.Random(int(rng.integers(2**62))),
            self.flight_dt,
        )
        self.steps = 0
        return observe(self.world, self.continuous_state), self._info(None)

    def step(self, action: Any) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """Apply one decision: observation, reward, terminated, truncated, info."""
        if self.world.mode != PRIMARY:
            raise ModelError("step() after the episode ended; call reset()")
        outcome = self.world.step(action)  # the world checks it (world.action_index)
        self.steps += 1
        truncated = not outcome.done and self.steps >= self.max_steps
        return (
            observe(self.world, self.continuous_state),
            outcome.reward,
            outcome.done,
            truncated,
            self._info(outcome),
        )

    def _info(self, outcome: StepOutcome | None) -> dict[str, Any]:
        w = self.world
        rbts = w.rbts_action()
        return {
            "action_mask": mask_of(w),
            "rbts_action": -1 if rbts is None else rbts,
            "zone": w.true_zone(),
            "estimate_zones": sorted(w.estimate_zones()),
            "scenario": {"estimate": list(w.estimate), "start": w.start},
            "sim_time_s": w.sim_time,
            "events": [] if outcome is None else list(outcome.events),
            "recovered": bool(outcome and outcome.recovered),
            "unsafe": bool(outcome and outcome.unsafe),
            "stalled": bool(outcome and outcome.stalled),
        }

    def render(self) -> Any:
        """An ``rgb_array`` frame of the map (``None`` without that render mode)."""
        if self.render_mode != "rgb_array":
            return None
        return draw_map(self.map, self.world.estimate_zones(), [self.world.true_zone()], np)
