"""``swarmdes simulate --animate``: the run's replay as a GIF or MP4
(:mod:`swarmdes.report.animation`). The frames are the run's own samples, the drawn
drones sit where the samples put them, and bad paths are one-line errors."""

from __future__ import annotations

import math
import shutil
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("matplotlib")
pytest.importorskip("PIL")

from PIL import Image

from swarmdes.cli import main
from swarmdes.foundation.errors import MissingExtraError, ModelError
from swarmdes.report import animation as A


@pytest.fixture(scope="module")
def run() -> Any:
    """Trial 2 start 11 (the snapshot figure's run) on the kinematic backend, PID."""
    from swarmdes.sim.hybrid import simulate
    from swarmdes.sim.scenario import make_spec

    return simulate(make_spec("paper-t2-s11", controller="pid", backend="kinematic"))


def cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def test_frames_are_the_runs_samples_at_the_playback_speed(run: Any) -> None:
    frames = A.animation_frames(run, speed=10.0, fps=10)
    dt = run.times[1] - run.times[0]
    stride = round(1.0 / dt)  # one simulated second a frame
    assert [f.index for f in frames[:-1]] == list(range(0, len(run.times), stride))
    assert frames[-1].index == len(run.times) - 1  # the run's end is shown
    for f in frames:
        assert f.t == pytest.approx(run.times[f.index], abs=1e-4)
        for (x, y), p in zip(f.positions, run.positions[f.index], strict=True):
            assert (x, y) == pytest.approx((p[0], p[1]), abs=6e-4)
    # twice the speed, half the frames
    fast = A.animation_frames(run, speed=20.0, fps=10)
    assert len(fast) == pytest.approx(len(frames) / 2, abs=1)


def test_frames_carry_the_lost_drones_mode_and_event(run: Any) -> None:
    frames = A.animation_frames(run)
    lost = run.lost_drone
    assert all([s.drone for s in f.lost] == [lost] for f in frames)
    modes = [f.lost[0].mode for f in frames]
    # the modes in the order the switching FSM takes them
    seen = [m for k, m in enumerate(modes) if k == 0 or modes[k - 1] != m]
    assert seen[0] == "NOMINAL" and "PRIMARY" in seen and "SECONDARY" in seen
    assert seen.index("PRIMARY") < seen.index("SECONDARY")
    for f in frames:  # the state is the last event at or before the frame
        mine = [e for e in run.events if e.drone == lost and e.t <= f.t + 1e-9]
        if mine:
            assert (f.lost[0].mode, f.lost[0].event) == (mine[-1].mode, mine[-1].event)
        else:
            assert (f.lost[0].mode, f.lost[0].event) == ("NOMINAL", None)


def _rgb(im: Any, k: int) -> Any:
    im.seek(k)
    return im.convert("RGB")


def test_gif_frames_show_the_drones_where_the_samples_put_them(run: Any, tmp_path: Path) -> None:
    out = tmp_path / "run.gif"
    got = A.animate_run(run, out, speed=20.0)
    frames = A.animation_frames(run, speed=20.0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.gif"]  # no temporary left
    assert got.bytes == out.stat().st_size and got.frames == len(frames)
    with Image.open(out) as im:
        assert im.n_frames == len(frames)
        assert im.size == (got.width_px, got.height_px)
        assert im.info["duration"] == 100  # 10 fps
        first, last = _rgb(im, 0), _rgb(im, im.n_frames - 1)
        assert first.tobytes() != last.tobytes()
        # frames where the lost drone is away from the swarm: its colour at its
        # position, a swarm drone's black at the swarm drone farthest from it
        lost = run.lost_drone
        checked = 0
        for k in (3, len(frames) // 3, len(frames) // 2):
            f = frames[k]
            me = f.positions[lost]
            others = [p for i, p in enumerate(f.positions) if i != lost]
            if min(math.dist(me, p) for p in others) < 0.6:
                continue
            img = _rgb(im, k)
            r, g, b = img.getpixel(got.pixel(*me))
            assert r > 150 and g < 110 and b < 110, (k, (r, g, b))
            far = max(others, key=lambda p: math.dist(me, p))
            assert max(img.getpixel(got.pixel(*far))) < 90, k
            checked += 1
        assert checked >= 2


def test_mp4_through_ffmpeg(run: Any, tmp_path: Path) -> None:
    if shutil.which("ffmpeg") is None:
        pytest.skip("ffmpeg is not on the PATH (Debian package ffmpeg)")
    out = tmp_path / "run.mp4"
    got = A.animate_run(run, out, speed=40.0)
    data = out.read_bytes()
    assert data[4:8] == b"ftyp"  # an ISO media file
    assert got.frames == len(A.animation_frames(run, speed=40.0))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mp4"]


def test_mp4_without_ffmpeg_names_what_is_missing(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from swarmdes.foundation.plotting import matplotlib

    monkeypatch.setitem(matplotlib().rcParams, "animation.ffmpeg_path", "no-such-ffmpeg-here")
    with pytest.raises(MissingExtraError, match="needs the ffmpeg program"):
        A.check_animation_path(tmp_path / "run.mp4")
    code, out, err = cli(["simulate", "--animate", str(tmp_path / "run.mp4")], capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "ffmpeg" in err and err.startswith("swarmdes: error:")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("name", "fragment"),
    [("run.avi", "unknown animation type '.avi'"), ("run", "unknown animation type")],
)
def test_unknown_suffix_is_one_line_exit_2(
    name: str, fragment: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(ModelError):
        A.check_animation_path(name)
    code, out, err = cli(["simulate", "--animate", str(tmp_path / name)], capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and fragment in err


def test_unwritable_path_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "d.gif").mkdir()
    for target, fragment in (
        (tmp_path / "missing" / "run.gif", "No such directory"),
        (tmp_path / "d.gif", "Is a directory"),
    ):
        code, out, err = cli(["simulate", "--animate", str(target)], capsys)
        assert code == 2 and out == "" and err.count("\n") == 1 and fragment in err


def test_speed_needs_animate_and_must_be_positive(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], run: Any
) -> None:
    code, _out, err = cli(["simulate", "--animate-speed", "5"], capsys)
    assert code == 2 and "--animate-speed needs --animate" in err
    with pytest.raises(ModelError, match="speed"):
        A.animation_frames(run, speed=0.0)


def test_simulate_animate_writes_and_says_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import json

    out = tmp_path / "t2s11.gif"
    argv = ["simulate", "--scenario", "paper-t2-s11", "--backend", "kinematic"]
    argv += ["--controller", "pid", "--animate", str(out), "--animate-speed", "40", "--json"]
    code, stdout, err = cli(argv, capsys)
    assert code == 0
    summary = json.loads(stdout)  # stdout stays one JSON object
    assert summary["rejoined"] is True
    assert err.startswith(f"wrote {out}: ") and " at 10 fps " in err and "40x real time" in err
    with Image.open(out) as im:
        # 40 simulated seconds a second at 10 fps: a frame every 4 s, and the last sample
        assert im.n_frames == math.ceil(summary["sim_seconds"] / 4.0 - 1e-9) + 1


# --- hostile input ---------------------------------------------------------------------


@pytest.mark.parametrize("speed", ["0", "-1", "nan", "inf", "-inf"])
def test_a_bad_speed_is_refused_before_the_run(
    speed: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: Any
) -> None:
    # it used to be checked after the whole simulation, naming "speed"
    import swarmdes.sim.hybrid as hybrid

    def no_run(spec: Any) -> Any:
        raise AssertionError("the simulation ran before the speed was checked")

    monkeypatch.setattr(hybrid, "simulate", no_run)
    argv = ["simulate", "--animate", str(tmp_path / "r.gif"), f"--animate-speed={speed}"]
    code, out, err = cli(argv, capsys)
    assert code == 2 and out == "", err
    assert err.count("\n") == 1 and err.startswith("swarmdes: error: --animate-speed="), err
    assert not list(tmp_path.iterdir())


@pytest.fixture(scope="module")
def short_run() -> Any:
    """Three simulated seconds of the default scenario (72 samples)."""
    from swarmdes.sim.hybrid import simulate
    from swarmdes.sim.scenario import make_spec

    return simulate(
        make_spec("paper-t2-s11", controller="pid", backend="kinematic").replace(max_time_s=3.0)
    )


@pytest.mark.parametrize("speed", [1e-6, 1e12, 1e308, 5e-324, 0.15, 0.1])
def test_the_stated_speed_is_the_one_the_animation_plays_at(
    speed: float, short_run: Any, tmp_path: Path
) -> None:
    # 1e-6x cannot be slower than one sample a frame, and 1e12x leaves the first and last
    # samples: the result used to claim the speed asked for. 0.15x at 10 fps asks for a
    # frame every 0.015 s, not a whole number of the run's sample intervals. 1e308
    # overflowed the stride (an OverflowError traceback).
    from swarmdes.foundation.errors import SwarmdesWarning

    frames = A.animation_frames(short_run, speed=speed)
    true = (frames[1].t - frames[0].t) * 10
    assert A.played_speed(frames, 10, speed) == pytest.approx(true, rel=1e-2)
    target = tmp_path / "r.GIF"  # an upper-case suffix is a GIF too
    if abs(true - speed) > 0.01 * speed:
        with pytest.warns(SwarmdesWarning, match="the animation plays at"):
            result = A.animate_run(short_run, target, speed=speed)
    else:
        result = A.animate_run(short_run, target, speed=speed)
    assert result.speed == pytest.approx(true, rel=1e-2)
    assert f"{result.speed:g}x real time" in result.to_text()
    with Image.open(target) as im:
        # Pillow merges identical neighbouring frames, adding their durations
        durations = []
        for k in range(im.n_frames):
            im.seek(k)
            durations.append(im.info["duration"])
        assert im.format == "GIF" and sum(durations) == result.frames * 100 == len(frames) * 100


@pytest.mark.parametrize("after", [0, 2])
def test_ctrl_c_while_rendering_leaves_no_file(
    after: int, short_run: Any, tmp_path: Path, monkeypatch: Any
) -> None:
    # Ctrl-C before the first frame was grabbed ended in PillowWriter's IndexError (its
    # finish() saving no frames), a traceback in place of "swarmdes: interrupted"
    from matplotlib.animation import PillowWriter

    grab_frame = PillowWriter.grab_frame
    grabbed = []

    def grab(self: Any, **kwargs: Any) -> None:
        if len(grabbed) == after:
            raise KeyboardInterrupt
        grabbed.append(1)
        grab_frame(self, **kwargs)

    monkeypatch.setattr(PillowWriter, "grab_frame", grab)
    target = tmp_path / "r.gif"
    target.write_bytes(b"the previous animation")
    with pytest.raises(KeyboardInterrupt):
        A.animate_run(short_run, target, speed=10.0)
    assert target.read_bytes() == b"the previous animation"
    assert [p.name for p in tmp_path.iterdir()] == ["r.gif"]


def test_a_failed_rendering_loses_not_the_runs_result(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: Any
) -> None:
    # the summary used to be printed only after the animation was written
    def fail(*args: Any, **kwargs: Any) -> Any:
        raise PermissionError(13, "Permission denied", str(tmp_path / "r.gif"))

    monkeypatch.setattr(A, "animate_run", fail)
    argv = ["simulate", "--backend", "kinematic", "--controller", "pid", "--max-time", "5"]
    code, out, err = cli([*argv, "--json", "--animate", str(tmp_path / "r.gif")], capsys)
    assert code == 2 and err == f"swarmdes: error: {tmp_path / 'r.gif'}: Permission denied\n"
    import json

    assert json.loads(out)["sim_seconds"] == pytest.approx(5.0, abs=0.1)
