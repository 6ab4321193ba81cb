"""``smass-mj render SCENARIO [--out FILE.mp4|FILE.gif|DIR] [--plot FILE.png] [--shield] ...``.

Runs one episode of SCENARIO with a policy (default: the bundled one for the scenario)
to its end and writes its video (MuJoCo off-screen frames, headless) and/or the
trajectory + rudder figure. See docs/rendering.md.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from smass_mj.cli.outputs import check_dir, check_file
from smass_mj.errors import SmassError

CAMERAS = ("chase", "top", "orbit")  # = smass_mj.render.scene.CAMERAS, without importing GL
MAX_SIZE = 4096
MAX_FPS = 120
MAX_STEPS = 1_000_000
PLOT_SUFFIXES = (".png", ".pdf", ".svg")


def add_parser(sub: Any) -> None:
    p = sub.add_parser("render", help="render an episode to MP4/GIF/PNGs and/or plot it",
                       description="Run one episode and write its video and/or plots.")
    p.add_argument("scenario", metavar="SCENARIO", help="scenario name or TOML file")
    p.add_argument("--out", type=Path, metavar="FILE.mp4|FILE.gif|DIR",
                   help="video: .mp4 (H.264), .gif, or a directory of PNG frames")
    p.add_argument("--plot", type=Path, metavar="FILE.png",
                   help="trajectory and rudder-angle figure (.png, .pdf or .svg)")
    p.add_argument("--policy", metavar="RUN_DIR|CHECKPOINT|NAME",
                   help="run directory, checkpoint, bundled name or a baseline (scripted, "
                        "apf, vo, planner; default: the bundled policy for the scenario)")
    p.add_argument("--camera", default="chase", help=f"one of {', '.join(CAMERAS)}")
    p.add_argument("--width", type=int, default=640, help="frame width in pixels")
    p.add_argument("--height", type=int, default=480, help="frame height in pixels")
    p.add_argument("--fps", type=int, default=10,
                   help="video frame rate; one frame per decision, so playback runs at "
                        "fps x decision period times real time (default 10: 2x)")
    p.add_argument("--seed", type=int, default=0, help="episode seed (start jitter)")
    p.add_argument("--max-steps", type=int, metavar="N",
                   help="stop after N decisions (default: run the episode to its end)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--shield", action="store_true",
                   help="put the safety filter between the policy and the ship")
    p.set_defaults(run=run)


def _check_int(name: str, value: int | None, low: int, high: int) -> None:
    if value is not None and not low <= value <= high:
        raise ValueError(f"--{name} must be an integer in {low}..{high}, got {value}")


def validate(args: argparse.Namespace) -> None:
    """ValueError for any bad option, before anything is simulated or rendered."""
    from smass_mj.media.video import output_kind

    if args.out is None and args.plot is None:
        raise ValueError("nothing to do: give --out FILE.mp4|FILE.gif|DIR and/or "
                         "--plot FILE.png")
    if args.camera not in CAMERAS:
        raise ValueError(f"--camera must be one of {', '.join(CAMERAS)}, got {args.camera!r}")
    _check_int("width", args.width, 16, MAX_SIZE)
    _check_int("height", args.height, 16, MAX_SIZE)
    _check_int("fps", args.fps, 1, MAX_FPS)
    _check_int("max-steps", args.max_steps, 1, MAX_STEPS)
    _check_int("seed", args.seed, 0, 2**63 - 1)
    if args.out is not None and output_kind(args.out) == "mp4" and (
            args.width % 2 or args.height % 2):
        raise ValueError(f"MP4 (H.264, yuv420p) needs an even --width and --height, got "
                         f"{args.width}x{args.height}")
    check_file(args.plot, "--plot", PLOT_SUFFIXES)
    if args.out is not None:
        if output_kind(args.out) == "png":
            check_dir(args.out, "--out")
        else:
            check_file(args.out, "--out")


def run(args: argparse.Namespace) -> int:
    validate(args)
    from smass_mj.scenarios import Scenario, load

    source = load(args.scenario)  # a bad scenario fails here, before any GL probing
    from smass_mj.render import gl

    if args.out is not None:
        gl.select_backend()  # sets MUJOCO_GL (egl, else osmesa) or names missing packages
    import mujoco

    from smass_mj.media.plots import save_episode_plot
    from smass_mj.media.video import run_episode
    from smass_mj.policies import load as load_policy

    ships = bool(source.target_ships if isinstance(source, Scenario)
                 else source.target_ship_slots)  # target ships: the colregs policy
    policy, label = load_policy(args.policy, Path(args.scenario).stem, scripted_fallback=True,
                                with_ships=ships)
    if args.shield:
        from smass_mj.evaluation.shielded import Shielded

        policy = Shielded(policy)
    start = time.perf_counter()
    try:
        rec = run_episode(source, policy, policy_name=label, out=args.out, camera=args.camera,
                          width=args.width, height=args.height, fps=args.fps, seed=args.seed,
                          max_steps=args.max_steps, progress=not args.no_progress)
    except mujoco.FatalError as e:  # e.g. a GL context that cannot draw
        raise SmassError(f"MuJoCo cannot render here ({' '.join(str(e).split())[:200]}); "
                         f"{gl.ADVICE}") from None
    elapsed = time.perf_counter() - start
    frames = rec.steps + 1
    shielded = f", {rec.shield_interventions} shield interventions" if args.shield else ""
    print(f"{rec.scenario}: {rec.outcome} after {rec.time:.1f} s "
          f"({frames - 1} steps, return {rec.episode_return:.2f}, policy {label}{shielded})")
    if args.out is not None:
        print(f"wrote {args.out} ({frames} frames {args.width}x{args.height}, {args.fps} fps, "
              f"camera {args.camera}) in {elapsed:.1f} s ({frames / elapsed:.1f} frames/s)")
    if args.plot is not None:
        try:
            print(f"wrote {save_episode_plot(rec, args.plot)}")
        except OSError as e:
            raise SmassError(f"--plot {args.plot}: cannot write ({e.strerror})") from None
    if rec.error:  # the files show the episode up to the failure; the exit says it failed
        print(f"error: {rec.scenario}: {rec.error}", file=sys.stderr)
        return 1
    return 0


__all__ = ["add_parser", "run"]
