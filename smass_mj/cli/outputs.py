"""Output paths of the commands: checked before any work, and file names made from data.

A command checks every path it will write (``--json``, ``--markdown``, ``--plot``,
``--out``, ``--videos``, ...) before it loads a policy or runs an episode, so a typo costs
nothing: :func:`check_file` and :func:`check_dir` refuse a file path that is a directory,
a directory path that is a file, and a path under a file or an unwritable directory.
Writability is tried, not inferred from permission bits (which say yes to root on a
read-only or virtual file system): an existing file is opened for appending, and a
directory gets a temporary file that is removed at once. Missing parent directories are
fine (the commands create them).

:func:`safe_stem` turns a name from data (a scenario's) into a file name's stem that
stays inside the directory it is joined to.
"""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

_UNSAFE = re.compile(r"[^\w.+-]+")


def _writable_ancestor(path: Path, option: str) -> None:
    """The nearest existing ancestor of ``path`` must be a writable directory."""
    parent = path.parent
    while not parent.exists():
        if parent == parent.parent:
            break
        parent = parent.parent
    if not parent.is_dir():
        raise ValueError(f"{option} {path}: {parent} is not a directory")
    _try_directory(parent, path, option)


def _try_directory(directory: Path, path: Path, option: str) -> None:
    """Create and remove a temporary file in ``directory``; ValueError if it cannot."""
    try:
        fd, probe = tempfile.mkstemp(prefix=".smass-mj-probe-", dir=directory)
    except OSError as e:
        raise ValueError(f"{option} {path}: cannot write in {directory} "
                         f"({e.strerror or e})") from None
    os.close(fd)
    os.unlink(probe)


def _check_link(path: Path, option: str) -> None:
    """ValueError for a symbolic link that leads nowhere (a missing target or a loop)."""
    if path.is_symlink() and not path.exists():
        try:
            target = os.readlink(path)
        except OSError:
            target = "?"
        raise ValueError(f"{option} {path}: is a symbolic link to {target}, which does not "
                         "exist (or loops); remove the link or give another path")


def check_file(path: Path | None, option: str, suffixes: tuple[str, ...] = ()) -> None:
    """ValueError unless ``path`` (None: not asked for) can be written as a file."""
    if path is None:
        return
    _check_link(path, option)
    if path.is_dir():
        raise ValueError(f"{option} {path}: is a directory")
    if suffixes and path.suffix.lower() not in suffixes:
        raise ValueError(f"{option} {path}: use a {', '.join(suffixes)} file")
    if path.exists():
        try:
            with open(path, "ab"):
                pass
        except OSError as e:
            raise ValueError(f"{option} {path}: cannot overwrite it "
                             f"({e.strerror or e})") from None
        return
    _writable_ancestor(path, option)


def check_dir(path: Path | None, option: str) -> None:
    """ValueError unless ``path`` (None: not asked for) is or can become a directory."""
    if path is None:
        return
    _check_link(path, option)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{option} {path}: is a file, not a directory")
    if path.is_dir():
        _try_directory(path, path, option)
        return
    _writable_ancestor(path, option)


def safe_stem(name: str, fallback: str = "scenario") -> str:
    """``name`` as a file name's stem: runs of characters other than letters, digits,
    ``.``, ``+``, ``-`` and ``_`` become one ``_``; no leading dot; at most 100 characters."""
    stem = _UNSAFE.sub("_", name).lstrip(".")[:100]
    return stem or fallback


def inside(directory: Path, name: str) -> Path:
    """``directory / name``, refusing a name that would leave ``directory``."""
    path = directory / name
    if path.resolve().parent != directory.resolve():
        raise ValueError(f"{name!r}: not a file name inside {directory}")
    return path


__all__ = ["check_dir", "check_file", "inside", "safe_stem"]
