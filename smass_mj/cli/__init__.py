"""The ``smass-mj`` command line: one module per command, each with ``add_parser``.

Every command reports bad input as one line on stderr and exits 2; tracebacks are
reserved for bugs. A run stopped by SIGINT or SIGTERM exits 128 + the signal's number
(130, 143) after saving what it can; Ctrl-C while the commands load exits 130 too
(this module imports nothing heavy, so only Python's own start-up and gymnasium's import
come before its handler). A ``MUJOCO_GL`` that MuJoCo does not know is set aside before
anything imports MuJoCo (which would refuse to import), so commands that do not render
work; those that render say what to set (:mod:`smass_mj.render.gl`).
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading
from collections.abc import Sequence
from typing import Any

from smass_mj.errors import Interrupted, SmassError, Terminated

COMMANDS = ("scenarios", "train", "eval", "render", "plot", "suite", "bench", "reproduce",
            "manoeuvre", "identify", "leaderboard", "sweep")


def build_parser() -> argparse.ArgumentParser:
    from smass_mj.render import gl  # loads the scenarios: not at this module's import

    gl.set_aside_unknown_backend()
    parser = argparse.ArgumentParser(
        prog="smass-mj", description="MuJoCo marine simulator and PPO-GAE stack for SMASS.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"smass_mj.cli.{name}_cmd")
        except ModuleNotFoundError as e:
            if e.name != f"smass_mj.cli.{name}_cmd":
                raise
            continue
        module.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except KeyboardInterrupt:
        print("smass-mj: interrupted", file=sys.stderr)
        return 130
    previous = _terminate_as_interrupt()
    try:
        return int(args.run(args) or 0)
    except Interrupted as e:
        print(f"smass-mj {args.command}: interrupted: {e}", file=sys.stderr)
        return 128 + e.signum
    except (SmassError, ValueError, OSError) as e:
        print(f"smass-mj {args.command}: error: {one_line(e)}", file=sys.stderr)
        return 2
    except Terminated:
        print(f"smass-mj {args.command}: terminated (SIGTERM)", file=sys.stderr)
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        print(f"smass-mj {args.command}: interrupted", file=sys.stderr)
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _terminate_as_interrupt() -> Any:
    """SIGTERM raises :class:`Terminated` while a command runs (training and sweeps put
    their own graceful handlers in place meanwhile); returns the handler it replaced, or
    None off the main thread, where signals cannot be handled."""
    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum: int, frame: Any) -> None:
        raise Terminated

    return signal.signal(signal.SIGTERM, handler)


def one_line(error: BaseException) -> str:
    """An error's message on one line (an OSError's own text when it has no message)."""
    text = " ".join(str(error).split()) or type(error).__name__
    return text[:2000]


if __name__ == "__main__":
    sys.exit(main())
