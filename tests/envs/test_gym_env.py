"""swarmdes/SwarmRecovery-v0: Gymnasium's checker, seeding, masks, rendering, baselines."""

from __future__ import annotations

import pytest

gym = pytest.importorskip("gymnasium")
np = pytest.importorskip("numpy")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import swarmdes.envs  # noqa: E402
from swarmdes.des.errors import ModelError  # noqa: E402
from swarmdes.envs import ENV_ID, SwarmRecoveryEnv  # noqa: E402
from swarmdes.envs.baselines import run_baselines  # noqa: E402


def test_registered_and_passes_the_checker() -> None:
    assert ENV_ID == "swarmdes/SwarmRecovery-v0"
    env = gym.make(ENV_ID, render_mode="rgb_array")
    check_env(env.unwrapped)
    assert isinstance(env.unwrapped, SwarmRecoveryEnv)


def _rollout(seed: int) -> list[tuple[int, int, float]]:
    env = SwarmRecoveryEnv()
    _obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = []
    for _ in range(30):
        a = int(env.action_space.sample(mask=info["action_mask"]))
        obs, r, term, trunc, info = env.step(a)
        out.append((a, int(obs["last_event"]), r))
        if term or trunc:
            break
    return out


def test_reset_seed_makes_episodes_reproducible() -> None:
    assert _rollout(5) == _rollout(5)
    assert any(_rollout(5) != _rollout(s) for s in (6, 7, 8))


def test_observation_holds_the_estimate_as_a_zone_mask() -> None:
    env = SwarmRecoveryEnv(estimate=(1, 2, 6, 7), start=2)
    obs, info = env.reset(seed=0)
    assert np.flatnonzero(obs["estimate"]).tolist() == [1, 2, 6, 7]
    assert obs["last_event"] == 0 and obs["mode"] == 1  # PRIMARY
    assert info["zone"] == 2
    assert info["action_mask"][info["rbts_action"]] == 1


def test_supervisor_reaches_the_or_and_random_actions_can_be_unsafe() -> None:
    env = SwarmRecoveryEnv(estimate=(1, 2), start=1)
    _obs, info = env.reset(seed=1)
    total = 0.0
    for _ in range(200):
        obs, r, term, trunc, info = env.step(info["rbts_action"])
        total += r
        if term:
            break
    assert term and info["recovered"] and not info["unsafe"] and r == 1.0
    assert env.world.true_zone() == 13 and obs["mode"] == 3  # SECONDARY
    with pytest.raises(ModelError, match="reset"):
        env.step(0)
    # Searching (in the scan order), then moving east from zone 9 enters unsafe zone 10.
    env = SwarmRecoveryEnv(estimate=(9,), start=9)
    m_e = env.action_names.index("m_e")
    seen_unsafe = False
    for seed in range(20):
        obs, info = env.reset(seed=seed)
        for _ in range(20):
            w = env.world
            feasible = {
                e.name for i, e in enumerate(w.game.events) if w.game.feasible[w.state] >> i & 1
            }
            searches = [env.action_names.index(n) for n in sorted(feasible) if n[:2] == "s_"]
            back = [env.action_names.index("r")] if "r" in feasible else []
            a = m_e if "m_e" in feasible else (searches or back or [0])[0]
            if a == m_e:
                assert info["action_mask"][m_e] == 0  # the supervisor forbids it
            obs, r, term, trunc, info = env.step(a)
            if term or trunc:
                break
        seen_unsafe |= info["unsafe"]
        if info["unsafe"]:
            assert r == -1.0 and info["zone"] == 10
    assert seen_unsafe


def test_render_draws_the_map() -> None:
    env = SwarmRecoveryEnv(estimate=(1, 2), start=2, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (5 * 24 + 12, 5 * 24 + 12, 3)
    # zone 2 (row 0, col 1) holds the drone: its centre pixel is the drone colour
    assert tuple(frame[6 + 12, 6 + 24 + 12]) == (30, 30, 120)
    assert SwarmRecoveryEnv().render() is None


def test_bad_arguments_are_one_line_errors() -> None:
    with pytest.raises(ModelError, match="not recoverable"):
        SwarmRecoveryEnv(estimate=(1, 2, 3, 4, 5))
    with pytest.raises(ModelError, match="backend"):
        SwarmRecoveryEnv(backend="pybullet")
    with pytest.raises(ModelError, match="max_steps"):
        SwarmRecoveryEnv(max_steps=0)


def test_baselines_supervisor_is_safe_and_recovers() -> None:
    res = run_baselines(episodes=60, seed=0)
    rbts, rnd, masked = (res.row(p) for p in ("rbts", "random", "masked-random"))
    assert rbts.recovered == 60 and rbts.unsafe == 0 and rbts.stalled == 0
    assert masked.unsafe == 0 and masked.stalled == 0
    assert rnd.recovered < rbts.recovered
    assert "| rbts | 100.0% | 0 |" in res.to_text()


def test_missing_extra_names_it(monkeypatch: pytest.MonkeyPatch) -> None:
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['gymnasium'] = None\n"
        "try:\n import swarmdes.envs\n"
        "except Exception as e: print(type(e).__name__, e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "MissingExtraError" in out.stdout and "'envs' extra" in out.stdout
    assert swarmdes.envs.ENV_ID
