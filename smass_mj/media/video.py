"""Run one episode with a policy, record it, and write its frames as MP4, GIF or PNGs.

The episode runs in a one-env engine (:func:`smass_mj.episodes.one_env`, the episode
``ShipEnv.reset(seed=...)`` starts) and is drawn by the renderer
:class:`~smass_mj.envs.ShipEnv` renders with: one frame after the reset and one after
every step, until success, collision, the time limit or ``max_steps``.

Outputs, by the path given:
    ``*.mp4``: H.264 (libx264, yuv420p, faststart) through imageio's ffmpeg plugin;
    ``*.gif``: an animated GIF (frames are kept in memory, about 0.3 MB each at 640x480);
    a directory (existing, or a path without suffix): ``frame_00000.png``, ...

A video is written to a temporary file beside ``path`` and renamed over it once the
episode has ended, so an interrupted render leaves an existing video as it was; each PNG
frame is written aside and renamed, so an interrupted render leaves whole frames only; a
directory that already holds frames is refused (two renders' frames would mix). A GIF's
frame delays are in hundredths of a second and browsers show delays below 20 ms as 100
ms, so a GIF takes at most :data:`MAX_GIF_FPS` frames per second.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.markup import escape
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from smass_mj.engine import Engine
from smass_mj.episodes import Actor, EpisodeRecord, Recorder, one_env, run_episodes
from smass_mj.scenarios import Scenario

OUTPUT_KINDS = ("mp4", "gif", "png")
MAX_GIF_FPS = 50  # a 20 ms frame delay, the shortest browsers show as given


class FrameSink:
    """Writes frames to one output; use :func:`open_sink`."""

    def __init__(self, path: Path, kind: str, fps: float) -> None:
        if kind == "gif" and fps > MAX_GIF_FPS:
            raise ValueError(f"--fps {fps:g}: a GIF plays at most {MAX_GIF_FPS} frames per "
                             "second (browsers show shorter frame delays as 100 ms); use "
                             "an MP4 for more")
        if path.is_symlink() and path.exists():
            path = path.resolve()  # the link's target is written; the link stays
        self.path, self.kind, self.fps = path, kind, fps
        self.count = 0
        self._writer: Any = None
        self._gif: list[Any] = []
        if kind == "png":
            old = next(path.glob("frame_*.png"), None) if path.is_dir() else None
            if old is not None:
                raise ValueError(f"--out {path}: holds frames of another render ({old.name}); "
                                 "give an empty or new directory")
            path.mkdir(parents=True, exist_ok=True)
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
        # the video is written here and renamed over ``path`` by close(keep=True)
        self._partial = path.with_name(f".{path.stem}.partial{path.suffix}")

    def append(self, frame: np.ndarray) -> None:
        """Add one (H, W, 3) uint8 frame."""
        from PIL import Image

        if self.kind == "mp4":
            if self._writer is None:
                h, w = frame.shape[:2]
                if w % 2 or h % 2:
                    raise ValueError(f"MP4 (H.264, yuv420p) needs an even width and height, "
                                     f"got {w}x{h}")
                import imageio.v2 as imageio

                self._writer = imageio.get_writer(
                    self._partial, format="FFMPEG", mode="I", fps=self.fps, codec="libx264",
                    pixelformat="yuv420p", quality=7, macro_block_size=2,
                    ffmpeg_params=["-preset", "veryfast", "-movflags", "+faststart"], ffmpeg_log_level="error")
            self._writer.append_data(frame)
        elif self.kind == "gif":
            self._gif.append(Image.fromarray(frame).quantize(
                256, method=Image.Quantize.FASTOCTREE))
        else:  # each frame whole or not there: written aside, then renamed
            name = f"frame_{self.count:05d}.png"
            aside = self.path / f".{name}.partial"
            Image.fromarray(frame).save(aside, format="PNG", compress_level=1)
            aside.replace(self.path / name)
        self.count += 1

    def close(self, keep: bool = True) -> None:
        """Finish the file (for GIF: encode every frame now) and put it at ``path``; with
        ``keep=False`` (the episode did not end) drop it and leave ``path`` as it was."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        if self._gif and keep:
            self._gif[0].save(self._partial, format="GIF", save_all=True,
                              append_images=self._gif[1:],
                              duration=10 * round(100 / self.fps),
                              loop=0, optimize=False)
        self._gif = []
        if self.kind == "png" or not self._partial.exists():
            return
        if keep:
            self._partial.replace(self.path)
        else:
            self._partial.unlink()


def output_kind(path: Path) -> str:
    """``mp4``, ``gif`` or ``png`` (a folder) for an output path; ValueError otherwise."""
    suffix = path.suffix.lower()
    if suffix in (".mp4", ".gif"):
        return suffix[1:]
    if path.is_dir() or suffix == "":
        return "png"
    raise ValueError(f"--out {path}: use a .mp4 or .gif file, or a directory for PNG frames")


def open_sink(path: Path, fps: float) -> FrameSink:
    """A frame sink for ``path`` (kind from :func:`output_kind`)."""
    return FrameSink(Path(path), output_kind(Path(path)), fps)


def run_episode(scenario: str | Scenario, policy: Actor, *, policy_name: str = "",
                out: Path | None = None, camera: str = "chase", width: int = 640,
                height: int = 480, fps: float = 10.0, seed: int = 0,
                max_steps: int | None = None, progress: bool = True) -> EpisodeRecord:
    """Run one episode (:func:`smass_mj.episodes.run_episodes` on a one-env engine, the
    stream ``ShipEnv.reset(seed=seed)`` uses); write its frames to ``out`` if given;
    return its record with the trajectory.

    The env is built with the policy's ``env_kwargs`` and checked with its ``check_env``
    (PolicyError if they do not fit). A rich progress bar on stderr counts the steps.
    """
    engine, obs = one_env(scenario, policy, seed)
    sc = engine.scenarios[0]
    assert sc is not None  # reset() sets it
    limit = math.ceil(engine.state.layout.time_limit[0] / engine.dt - 1e-9)
    total = min(limit, max_steps) if max_steps is not None else limit
    recorder = Recorder(engine, [(0, seed)], policy_name, trajectories=True)
    renderer = sink = None
    ended = False
    what = escape(f"{sc.name} -> {out}" if out is not None else sc.name)
    columns = (TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
               TextColumn("steps"), TimeElapsedColumn(), TimeRemainingColumn())
    try:
        if out is not None:
            from smass_mj.render.scene import SceneRenderer

            renderer = SceneRenderer(engine, width=width, height=height, camera=camera)
            sink = open_sink(out, fps)
            sink.append(renderer.frame())
        with Progress(*columns, disable=not progress, transient=False,
                      console=Console(stderr=True)) as bar:
            task = bar.add_task(what, total=total)

            def on_step(e: Engine, reward: np.ndarray, running: np.ndarray) -> None:
                recorder.on_step(e, reward, running)
                if renderer is not None and sink is not None:
                    renderer.record()
                    sink.append(renderer.frame())
                bar.advance(task)

            run_episodes(engine, policy, obs, on_step=on_step, on_end=recorder.on_end,
                         max_steps=max_steps)
            steps = len(recorder.records[0].trajectory.time) - 1  # type: ignore[union-attr]
            bar.update(task, total=steps, completed=steps)
        ended = True
        return recorder.records[0]
    finally:
        if sink is not None:
            sink.close(keep=ended)
        if renderer is not None:
            renderer.close()
