"""The kinematic backend of the environments: checkers, the same events as the event
backend, the continuous observation, seeding, the integration step, the baselines."""

from __future__ import annotations

import subprocess
import sys
from typing import Any

import pytest

gym = pytest.importorskip("gymnasium")
np = pytest.importorskip("numpy")
pytest.importorskip("pettingzoo")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from pettingzoo.test import parallel_api_test  # noqa: E402

from swarmdes.des.errors import ModelError  # noqa: E402
from swarmdes.envs import ENV_ID, SwarmRecoveryEnv, SwarmRecoveryParallelEnv  # noqa: E402
from swarmdes.envs.baselines import run_baselines  # noqa: E402
from swarmdes.envs.kinematic import FLIGHT_DT, KinematicWorld  # noqa: E402
from swarmdes.mission.catalogue import PAPER_TRIALS  # noqa: E402
from swarmdes.sim.scenario import ScenarioSpec  # noqa: E402

STARTS = [(t.estimate, s) for t in PAPER_TRIALS if t.recoverable for s in t.estimate]


@pytest.mark.parametrize("continuous", [False, True])
def test_the_checker_passes_on_the_kinematic_backend(continuous: bool) -> None:
    env = gym.make(
        ENV_ID, backend="kinematic", continuous_state=continuous, render_mode="rgb_array"
    )
    check_env(env.unwrapped)
    space = env.observation_space
    assert ("position" in space.spaces) is continuous and ("velocity" in space.spaces) is continuous


def _episode(backend: str, estimate: tuple[int, ...], start: int) -> tuple[list[list[str]], Any]:
    env = SwarmRecoveryEnv(estimate=estimate, start=start, backend=backend)
    _obs, info = env.reset(seed=0)
    steps: list[list[str]] = []
    while True:
        _obs, _r, term, trunc, info = env.step(info["rbts_action"])
        steps.append(info["events"])
        if term or trunc:
            return steps, info


@pytest.mark.parametrize(("estimate", "start"), STARTS)
def test_rbts_makes_the_same_moves_and_outcome_on_both_backends(
    estimate: tuple[int, ...], start: int
) -> None:
    ev_steps, ev_info = _episode("event", estimate, start)
    kin_steps, kin_info = _episode("kinematic", estimate, start)
    ev = [e for s in ev_steps for e in s]
    kin = [e for s in kin_steps for e in s]
    assert [e for e in kin if e[:2] == "m_"] == [e for e in ev if e[:2] == "m_"]
    assert kin_info["recovered"] and ev_info["recovered"]
    assert not (kin_info["unsafe"] or kin_info["stalled"])
    # The same events up to the move into the OR; then the flying drone senses b13
    # first (the hybrid loop's rule), where the event backend may draw the enabled
    # search first.
    last_move = max(i for i, e in enumerate(ev) if e[:2] == "m_")
    assert kin == [*ev[: last_move + 1], "b13"]
    assert kin_info["sim_time_s"] > 0.0 and ev_info["sim_time_s"] == 0.0


def test_the_same_decisions_give_the_same_events_before_the_or() -> None:
    # Masked-random decisions on the event backend, replayed on the kinematic one:
    # every step agrees until the event backend's drone has entered the OR's border.
    checked = 0
    for seed in range(12):
        ev = SwarmRecoveryEnv(backend="event")
        kin = SwarmRecoveryEnv(backend="kinematic")
        _o, info = ev.reset(seed=seed)
        _o, kinfo = kin.reset(seed=seed)
        assert kinfo["scenario"] == info["scenario"]  # the seed draws the same scenario
        ev.action_space.seed(seed)
        for _ in range(60):
            w = ev.world
            if str(w.game.states[w.state][0]) == "B13":
                break
            a = int(ev.action_space.sample(mask=info["action_mask"]))
            _o, _r, term, trunc, info = ev.step(a)
            _o, _r, kterm, ktrunc, kinfo = kin.step(a)
            assert kinfo["events"] == info["events"]
            assert (kterm, ktrunc, kinfo["zone"]) == (term, trunc, info["zone"])
            checked += 1
            if term or trunc:
                break
    assert checked > 200


def test_the_continuous_state_follows_the_geometry() -> None:
    env = SwarmRecoveryEnv(estimate=(1, 2), start=1, backend="kinematic", continuous_state=True)
    obs, info = env.reset(seed=0)
    world = env.world
    assert isinstance(world, KinematicWorld)
    fs = ScenarioSpec()
    cx, cy = world.geo.centre(1)
    assert obs["position"].tolist() == pytest.approx(
        [cx, cy, fs.altitude_m + fs.transit_climb_m], abs=1e-6
    )
    assert obs["velocity"].tolist() == [0.0, 0.0, 0.0]
    assert env.observation_space.contains(obs)
    last_t = 0.0
    speeds = []
    while True:
        obs, _r, term, _trunc, info = env.step(info["rbts_action"])
        assert env.observation_space.contains(obs)
        assert info["sim_time_s"] >= last_t
        last_t = info["sim_time_s"]
        x, y, _z = (float(v) for v in obs["position"])
        speeds.append(float(np.hypot(*obs["velocity"][:2])))
        if info["events"][-1] == "b_n":
            # the border is sensed within border_detect_m of it
            assert world.geo.border_distance(world.zone, "n", x, y) <= fs.border_detect_m
        if term:
            break
        # the drone is where the plant's G_M says (a crossing is sensed past the border)
        assert world.geo.zone_at(x, y) == info["zone"]
    assert info["recovered"] and world.geo.zone_at(x, y) == 13
    assert world.geo.depth_inside(13, x, y) >= fs.reentry_depth_m
    assert max(speeds) <= fs.cruise_speed_mps + 1e-6
    assert 30.0 < last_t < 90.0  # trial 1, zone 1: the paper reports 38.1 s


def _rollout(seed: int) -> list[tuple[int, int, tuple[float, ...]]]:
    env = SwarmRecoveryEnv(backend="kinematic", continuous_state=True)
    _obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = []
    for _ in range(40):
        a = int(env.action_space.sample(mask=info["action_mask"]))
        obs, _r, term, trunc, info = env.step(a)
        out.append((a, int(obs["last_event"]), tuple(obs["position"].tolist())))
        if term or trunc:
            break
    return out


def test_reset_seed_makes_kinematic_episodes_reproducible() -> None:
    assert _rollout(3) == _rollout(3)
    assert any(_rollout(3) != _rollout(s) for s in (4, 5, 6))


def test_a_finer_integration_step_senses_the_same_events() -> None:
    # The longest Table I start (trial 3, zone 2), at the hybrid loop's 1/240 s.
    est, start = (1, 2, 6, 7), 2
    runs = []
    for dt in (None, 1.0 / 240.0):
        env = SwarmRecoveryEnv(estimate=est, start=start, backend="kinematic", flight_dt=dt)
        _o, info = env.reset(seed=0)
        events: list[str] = []
        while True:
            _o, _r, term, _t, info = env.step(info["rbts_action"])
            events += info["events"]
            if term:
                break
        runs.append((events, info["recovered"], info["sim_time_s"]))
    (coarse, ok1, t1), (fine, ok2, t2) = runs
    assert coarse == fine and ok1 and ok2
    assert abs(t1 - t2) < 2.0 and pytest.approx(1 / 24) == FLIGHT_DT


def test_bad_backend_settings_are_one_line_errors() -> None:
    with pytest.raises(ModelError, match="backend"):
        SwarmRecoveryEnv(backend="pybullet")
    with pytest.raises(ModelError, match="continuous_state"):
        SwarmRecoveryEnv(continuous_state=True)
    with pytest.raises(ModelError, match="flight_dt"):
        SwarmRecoveryEnv(flight_dt=0.01)
    with pytest.raises(ModelError, match="flight_dt"):
        SwarmRecoveryEnv(backend="kinematic", flight_dt=0.5)
    with pytest.raises(ModelError, match="no continuous state"):
        SwarmRecoveryEnv().world.continuous_state()


@pytest.mark.parametrize("estimates", [None, ((1, 2), (1, 6, 11))])
def test_the_parallel_env_passes_on_the_kinematic_backend(
    estimates: tuple[tuple[int, ...], ...] | None,
) -> None:
    env = SwarmRecoveryParallelEnv(
        drones=4, estimates=estimates, backend="kinematic", continuous_state=True
    )
    parallel_api_test(env, num_cycles=200)
    _obs, infos = env.reset(seed=1)
    lost = sorted(a for a, i in infos.items() if i["lost"])
    rejoined: set[str] = set()
    while env.agents:
        acts = {a: infos[a]["rbts_action"] for a in env.agents}
        obs, rewards, _terms, _truncs, infos = env.step(acts)
        rejoined |= {a for a, r in rewards.items() if r == 1.0}
        for a in env.agents:
            assert env.observation_space(a).contains(obs[a])
    assert rejoined == set(lost)
    assert all(env.worlds[a].sim_time > 0.0 for a in lost)


def test_kinematic_baselines_supervisor_is_safe_and_recovers() -> None:
    res = run_baselines(episodes=15, seed=0, backend="kinematic")
    rbts, masked = res.row("rbts"), res.row("masked-random")
    assert rbts.recovered == 15 and rbts.unsafe == 0 and rbts.stalled == 0
    assert masked.unsafe == 0 and masked.stalled == 0
    assert rbts.mean_sim_seconds > 10.0
    text = res.to_text()
    assert "mean sim time" in text and "kinematic backend" in text
    assert res.to_dict()["backend"] == "kinematic"


def test_the_event_backend_does_not_load_the_simulation() -> None:
    code = (
        "import sys\n"
        "from swarmdes.envs import SwarmRecoveryEnv\n"
        "env = SwarmRecoveryEnv(); env.reset(seed=0)\n"
        "print(any(m.startswith('swarmdes.sim') for m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# --- hostile input ---------------------------------------------------------------------


@pytest.mark.parametrize("backend", ["event", "kinematic"])
@pytest.mark.parametrize(
    ("action", "message"),
    [
        (1.7, "an action must be an integer in 0..9, got 1.7"),  # was read as action 1
        ("1", "an action must be an integer"),  # was read as action 1
        (True, "an action must be an integer"),  # was read as action 1
        (None, "an action must be an integer"),  # was a TypeError
        (float("nan"), "an action must be an integer"),  # was a ValueError
        (np.array([0]), "an action must be an integer"),  # was a TypeError
        (99, "action 99 is outside 0..9"),
        (-1, "action -1 is outside 0..9"),
        (2**70, "is outside 0..9"),
    ],
)
def test_a_bad_action_is_refused_before_anything_moves(
    backend: str, action: Any, message: str
) -> None:
    env = SwarmRecoveryEnv(backend=backend, estimate=(1, 2, 6, 7), start=6)
    env.reset(seed=0)
    state, t = env.world.state, env.world.sim_time
    with pytest.raises(ModelError, match=message.replace(".", r"\.")):
        env.step(action)
    assert (env.world.state, env.world.sim_time, env.steps) == (state, t, 0)
    # the integers Gymnasium gives are taken: a NumPy integer, a 0-d array
    assert env.action_space.contains(np.int64(0))
    env.step(np.int64(0))
    env.reset(seed=0)
    env.step(np.array(0))


def test_odd_settings_and_reset_options_are_refused() -> None:
    # bool("no") is True: a string switched the continuous state on
    with pytest.raises(ModelError, match="continuous_state must be True or False"):
        SwarmRecoveryEnv(backend="kinematic", continuous_state="no")  # type: ignore[arg-type]
    with pytest.raises(ModelError, match="backend \\['event'\\] is not one of"):
        SwarmRecoveryEnv(backend=["event"])  # type: ignore[arg-type]
    with pytest.raises(ModelError, match="render_mode 'bogus'"):
        SwarmRecoveryParallelEnv(render_mode="bogus")
    for dt in (0, -0.01, float("nan"), float("inf"), 1e9, True, "0.05"):
        with pytest.raises(ModelError, match="flight_dt must be in"):
            SwarmRecoveryEnv(backend="kinematic", flight_dt=dt)  # type: ignore[arg-type]
    env = SwarmRecoveryEnv(backend="kinematic", flight_dt=np.float32(0.05))  # NumPy's float
    assert env.world.dt == pytest.approx(0.05) and type(env.world.dt) is float
    env = SwarmRecoveryEnv()
    # a start outside the estimate was replaced by a random zone of it, silently
    with pytest.raises(ModelError, match="start=99 is not a zone of the estimate"):
        env.reset(seed=0, options={"estimate": [1, 2, 6, 7], "start": 99})
    with pytest.raises(ModelError, match="start='6' is not a zone"):
        env.reset(seed=0, options={"estimate": [1, 2, 6, 7], "start": "6"})
    # a misspelt option was ignored
    with pytest.raises(ModelError, match="reset options \\['estmate'\\]"):
        env.reset(seed=0, options={"estmate": [1, 2]})
    # huge seeds are seeds; negative ones are Gymnasium's to refuse
    env.reset(seed=2**200)
    with pytest.raises(gym.error.Error):
        env.reset(seed=-1)


def test_the_parallel_env_names_a_missing_or_bad_action() -> None:
    env = SwarmRecoveryParallelEnv(drones=3, lost=1, estimate=(1, 2, 6, 7))
    env.reset(seed=0)
    (lost,) = env.worlds
    with pytest.raises(ModelError, match=f"step\\(\\) needs an action for {lost}"):
        env.step({})  # was a KeyError
    with pytest.raises(ModelError, match="an action must be an integer"):
        env.step({a: 1.5 for a in env.agents})  # was read as action 1
    # a list of 10**18 agent names filled the memory
    with pytest.raises(ModelError, match="drones=1000000000000000000 is over the limit"):
        SwarmRecoveryParallelEnv(drones=10**18)
