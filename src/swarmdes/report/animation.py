"""A run's replay as an animation (``swarmdes simulate --animate run.gif|run.mp4``).

The same replay as the report's page (:func:`swarmdes.report.replay.replay_data`):
the map drawn by :func:`swarmdes.report.figures.draw_map`, the drones as the figures'
quatrefoils at the run's own samples (no interpolation), every lost drone in its own
colour with its path so far, and under the map the sim time and, for each lost
drone, its mode (NOMINAL, PRIMARY, SECONDARY, STALL) and the event it last executed,
in step with the drawing. The mode is the one the event ran in, as the page shows it.

Timing: a frame every ``speed / fps`` simulated seconds, shown for ``1 / fps`` s, so
the animation plays at ``speed`` times real time. The frames are the run's own
samples, so the interval is a whole number of sample intervals, at least one, and the
last sample is always shown: the speed the animation really plays at
(:func:`played_speed`) is what the result and the status line state, with a warning
when it is not the one asked for (a speed of 1e-6 cannot be slower than one sample a
frame; 1e12 leaves just the first and last samples). The default, 10x at 10 fps, plays a
100-300 s run in 10-30 s, one frame per simulated second. GIFs are written by Pillow
(matplotlib's ``PillowWriter``), MP4 (H.264) by matplotlib's ``FFMpegWriter`` where
the ``ffmpeg`` program is on the PATH. The file is rendered to a temporary file in
the same directory and then renamed onto the target.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..foundation.errors import MissingExtraError, ModelError
from ..foundation.validation import check_int, check_positive

if TYPE_CHECKING:
    from ..sim.record import RunResult

__all__ = [
    "ANIMATION_SUFFIXES",
    "DEFAULT_SPEED",
    "DEFAULT_FPS",
    "LostState",
    "AnimationFrame",
    "AnimationResult",
    "check_animation_path",
    "animation_frames",
    "played_speed",
    "animate_run",
]

#: The file types ``--animate`` writes, by suffix.
ANIMATION_SUFFIXES: tuple[str, ...] = (".gif", ".mp4")
#: Playback speed (simulated seconds per second of animation) and frame rate.
DEFAULT_SPEED = 10.0
DEFAULT_FPS = 10
#: The animation's size: 5.0 x 5.8 in at 100 dpi, 500 x 580 pixels (even, as H.264 wants).
_WIDTH_IN, _HEIGHT_IN, _DPI = 5.0, 5.8, 100
#: The lost drones' colours, in the order of the spec's losses.
_LOST_COLOURS = ("#c0392b", "#d68910", "#7d3c98", "#138d75")


@dataclass(frozen=True)
class LostState:
    """One lost drone at a frame: its mode and the event it last executed (``None``
    before its first)."""

    drone: int
    mode: str
    event: str | None


@dataclass(frozen=True)
class AnimationFrame:
    """One frame: the run's sample ``index`` at time ``t``, every drone's (x, y) in
    metres (to the millimetre, as the page has them) and each lost drone's state."""

    t: float
    index: int
    positions: tuple[tuple[float, float], ...]
    lost: tuple[LostState, ...]


@dataclass(frozen=True)
class AnimationResult:
    """What :func:`animate_run` wrote. ``origin_px`` and ``px_per_m`` map metres to the
    frames' pixels: column ``x0 + kx * x``, row ``y0 - ky * y`` (row 0 at the top)."""

    path: Path
    frames: int
    fps: int
    speed: float
    width_px: int
    height_px: int
    bytes: int
    origin_px: tuple[float, float]
    px_per_m: tuple[float, float]

    def pixel(self, x: float, y: float) -> tuple[int, int]:
        """The (column, row) of the point (x, y) m in every frame."""
        return (
            round(self.origin_px[0] + self.px_per_m[0] * x),
            round(self.origin_px[1] - self.px_per_m[1] * y),
        )

    @property
    def duration_s(self) -> float:
        return self.frames / self.fps

    def to_dict(self) -> dict[str, Any]:
        return {
            "path": str(self.path),
            "frames": self.frames,
            "fps": self.fps,
            "speed": self.speed,
            "duration_s": round(self.duration_s, 3),
            "width_px": self.width_px,
            "height_px": self.height_px,
            "bytes": self.bytes,
        }

    def to_text(self) -> str:
        return (
            f"wrote {self.path}: {self.frames} frames at {self.fps:g} fps "
            f"({self.duration_s:.1f} s, {self.speed:g}x real time), "
            f"{self.width_px}x{self.height_px} px, {self.bytes / 1e6:.2f} MB"
        )


def check_animation_path(path: str | Path) -> str:
    """The suffix of ``path`` (``.gif`` or ``.mp4``) once it can be written: a known
    suffix, and ``ffmpeg`` on the PATH for ``.mp4``. Raises :class:`ModelError` or
    :class:`MissingExtraError` (one line each) otherwise."""
    suffix = Path(path).suffix.lower()
    if suffix not in ANIMATION_SUFFIXES:
        raise ModelError(
            f"{path}: unknown animation type {suffix or '(no suffix)'!r}; "
            f"use {' or '.join(ANIMATION_SUFFIXES)}"
        )
    if suffix == ".mp4" and _ffmpeg() is None:
        raise MissingExtraError(
            f"{path}: an .mp4 animation needs the ffmpeg program, which is not on the "
            "PATH (Debian: apt-get install ffmpeg); a .gif needs only Pillow",
            name="ffmpeg",
        )
    return suffix


def _ffmpeg() -> str | None:
    import shutil

    from ..foundation.plotting import matplotlib

    return shutil.which(str(matplotlib().rcParams["animation.ffmpeg_path"]))


def _lost_drones(run: RunResult) -> list[int]:
    return [x.drone for x in run.lost] or [run.lost_drone]


def animation_frames(
    run: RunResult, speed: float = DEFAULT_SPEED, fps: int = DEFAULT_FPS
) -> list[AnimationFrame]:
    """The frames of the animation: the samples the report's replay keeps at
    ``fps / speed`` samples per simulated second (:func:`.replay.replay_data`: the
    run's own samples, the last one included), each with the lost drones' states."""
    from .replay import replay_data

    speed = check_positive("speed", speed)
    fps = check_int("fps", fps, minimum=1)
    data = replay_data(run, hz=fps / speed)
    drones = _lost_drones(run)
    events = [e for e in run.events if e.drone in drones]
    out = []
    k = 0
    last: dict[int, tuple[str, str | None]] = {d: ("NOMINAL", None) for d in drones}
    for t, index, xy in zip(data["t"], data["index"], data["xy"], strict=True):
        while k < len(events) and events[k].t <= t + 1e-9:
            last[events[k].drone] = (events[k].mode, events[k].event)
            k += 1
        out.append(
            AnimationFrame(
                t=t,
                index=index,
                positions=tuple((p[0], p[1]) for p in xy),
                lost=tuple(LostState(d, *last[d]) for d in drones),
            )
        )
    return out


def played_speed(frames: list[AnimationFrame], fps: int, speed: float) -> float:
    """The speed ``frames`` really play at, shown ``fps`` a second: the simulated time
    between the first two frames times ``fps`` (three significant digits), or
    ``speed`` when there is only one frame."""
    if len(frames) < 2:
        return speed
    return float(f"{(frames[1].t - frames[0].t) * fps:.3g}")


def _status(frame: AnimationFrame, speed: float) -> tuple[str, list[str]]:
    head = f"t = {frame.t:6.1f} s    ({speed:g}x real time)"
    lines = [f"lost drone {s.drone}: {s.mode:<9}  event {s.event or '-'}" for s in frame.lost]
    return head, lines


def animate_run(
    run: RunResult,
    path: str | Path,
    *,
    speed: float = DEFAULT_SPEED,
    fps: int = DEFAULT_FPS,
) -> AnimationResult:
    """Write the replay of ``run`` to ``path`` (``.gif`` or ``.mp4``, see
    :func:`check_animation_path`) at ``speed`` times real time, ``fps`` frames a
    second (:func:`animation_frames`); returns what was written."""
    from ..foundation.fileio import atomic_write
    from ..foundation.plotting import new_figure
    from ..sim.geometry import Geometry
    from .figures import draw_map, quatrefoil

    suffix = check_animation_path(path)
    frames = animation_frames(run, speed, fps)
    fps = int(fps)
    if not frames:
        raise ModelError(f"run {run.spec.name} has no samples to animate")
    played = played_speed(frames, fps, speed)
    if abs(played - speed) > 0.01 * speed:
        import warnings

        from ..foundation.errors import SwarmdesWarning

        warnings.warn(
            SwarmdesWarning(
                f"{path}: a speed of {speed:g}x real time is not possible with the run's "
                f"samples and {fps} frames a second; the animation plays at {played:g}x "
                f"({len(frames)} frames)"
            ),
            stacklevel=2,
        )
    speed = played
    drones = _lost_drones(run)
    colour = {d: _LOST_COLOURS[i % len(_LOST_COLOURS)] for i, d in enumerate(drones)}
    geom = Geometry(run.spec.map, run.spec.zone_size_m, run.spec.altitude_m)

    fig = new_figure(_WIDTH_IN, _HEIGHT_IN, dpi=_DPI)
    status_h = (1.6 + 1.25 * len(drones)) * 9.0 / 72.0
    ax = fig.add_axes(
        (0.02, (status_h + 0.05) / _HEIGHT_IN, 0.96, 1 - (status_h + 0.1) / _HEIGHT_IN)
    )
    draw_map(ax, geom, number_size=8.0)
    ax.set_xticks([])
    ax.set_yticks([])
    for side in ax.spines.values():
        side.set_visible(False)
    qf = quatrefoil()
    pts_per_m = (
        ax.get_window_extent().width / fig.dpi * 72.0 / (ax.get_xlim()[1] - ax.get_xlim()[0])
    )
    icon = max(5.0, 0.8 * run.spec.swarm_spacing_m * pts_per_m)
    first = frames[0]
    swarm_ids = [i for i in range(len(first.positions)) if i not in drones]
    swarm = ax.scatter(
        [first.positions[i][0] for i in swarm_ids],
        [first.positions[i][1] for i in swarm_ids],
        marker=qf,
        s=icon**2,
        color="black",
        linewidths=0,
        zorder=9,
    )
    paths, marks, tags = {}, {}, {}
    for d in drones:
        (paths[d],) = ax.plot([], [], color=colour[d], linewidth=1.3, alpha=0.75, zorder=9)
        marks[d] = ax.scatter(
            [first.positions[d][0]],
            [first.positions[d][1]],
            marker=qf,
            s=(1.7 * icon) ** 2,
            color=colour[d],
            edgecolors="white",
            linewidths=0.7,
            zorder=10,
        )
        tags[d] = ax.annotate(
            str(d),
            first.positions[d],
            xytext=(6, 5),
            textcoords="offset points",
            fontsize=8,
            fontweight="bold",
            color=colour[d],
            zorder=11,
        )
    head_text = fig.text(0.04, (status_h - 0.02) / _HEIGHT_IN, "", fontsize=9, va="top")
    lost_texts = [
        fig.text(
            0.04,
            (status_h - 0.02 - 1.25 * 9.0 / 72.0 * (k + 1)) / _HEIGHT_IN,
            "",
            fontsize=9,
            va="top",
            family="monospace",
            color=colour[d],
        )
        for k, d in enumerate(drones)
    ]

    def show(frame: AnimationFrame) -> None:
        swarm.set_offsets([frame.positions[i] for i in swarm_ids])
        for d in drones:
            trail = run.positions[: frame.index + 1]
            paths[d].set_data([p[d][0] for p in trail], [p[d][1] for p in trail])
            marks[d].set_offsets([frame.positions[d]])
            tags[d].xy = frame.positions[d]
        head, lines = _status(frame, speed)
        head_text.set_text(head)
        for text, line in zip(lost_texts, lines, strict=True):
            text.set_text(line)

    fig.canvas.draw()
    x0, y0 = ax.transData.transform((0.0, 0.0))
    x1, y1 = ax.transData.transform((1.0, 1.0))
    height_px = round(fig.bbox.height)
    origin = (float(x0), float(height_px - y0))
    scale = (float(x1 - x0), float(y1 - y0))

    def produce(tmp: str) -> None:
        import os

        from matplotlib.animation import FFMpegWriter, PillowWriter

        # the writers pick the format by the file's suffix: render to tmp + suffix
        work = tmp + suffix
        writer: Any = PillowWriter(fps=fps) if suffix == ".gif" else FFMpegWriter(fps=fps)
        stopped: BaseException | None = None
        try:
            try:
                with writer.saving(fig, work, _DPI):
                    try:
                        for frame in frames:
                            show(frame)
                            writer.grab_frame(facecolor="white")
                    except BaseException as err:
                        stopped = err
                        raise
            except BaseException:
                # the writer's finish() runs on the way out and may fail in turn (Pillow
                # with no frame yet): the cause, often a Ctrl-C, is what propagates
                if stopped is not None:
                    raise stopped from None
                raise
            os.replace(work, tmp)
        finally:
            if os.path.exists(work):
                os.unlink(work)

    atomic_write(path, produce)
    out = Path(path)
    return AnimationResult(
        path=out,
        frames=len(frames),
        fps=fps,
        speed=speed,
        width_px=round(fig.bbox.width),
        height_px=height_px,
        bytes=out.stat().st_size,
        origin_px=origin,
        px_per_m=scale,
    )
