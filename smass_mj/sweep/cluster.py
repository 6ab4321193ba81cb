"""Where trials run: a local Ray instance on this machine, or an existing Ray cluster.

Without an address, a Ray instance is started for the duration of the command, sized to
the CPUs this process may use, with every server bound to 127.0.0.1, no dashboard, and
its workers at the niceness of this process (Ray's default is 15).
``address="auto"`` joins the cluster started on this machine with ``ray start``;
``"ray://host:port"`` joins a remote one through Ray Client; any other ``host:port`` is a
cluster's GCS address. Nothing else differs between the two: the same trials are handed
to the same Ray Tune calls.

Ray is an optional dependency (the ``ray`` extra); without it, :func:`import_ray` is a
one-line ConfigError saying how to install it.
"""

from __future__ import annotations

import os
import socket
from collections.abc import Iterator
from contextlib import contextmanager
from types import ModuleType

from smass_mj.errors import ConfigError

INSTALL = 'pip install -e ".[ray]"'
LOCAL_OBJECT_STORE = 256 * 1024**2  # bytes: trials exchange files, not objects


def import_ray(local: bool = False) -> ModuleType:
    """``ray`` (with ``ray.tune`` imported), or a ConfigError naming the extra to install.

    ``local``: the process is about to start its own instance; Ray is then told, before
    it is first imported, that this node is the whole cluster, so it binds its servers to
    the loopback address (``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0``; on Linux Ray otherwise
    binds every interface).
    """
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if local:
        os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
        # Ray starts its workers at niceness 15; on a machine shared with other work that
        # leaves a trial a fraction of the CPU a plain `smass-mj train` gets
        os.environ.setdefault("RAY_worker_niceness", "0")
    try:
        import ray
        import ray.tune  # noqa: F401  (Tune is in the extra too)
    except ImportError as e:
        raise ConfigError(f"Ray Tune is not installed ({e.name}): {INSTALL}") from None
    if local:
        from ray._private import ray_constants

        # already imported in this process (e.g. by an earlier sweep that joined a cluster)
        ray_constants.ENABLE_RAY_CLUSTER = False
    return ray


REACH_TIMEOUT = 10.0  # s: how long a cluster's address may take to answer


def _reachable(address: str) -> None:
    """ConnectionError unless something listens at ``host:port`` (``ray://host:port``
    too): Ray's own connection retries run for minutes against a closed port. Other
    forms (``auto``) are Ray's to resolve."""
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    host = host.removeprefix("[").removesuffix("]")  # [::1]:6379
    if not sep or not port.isdigit() or not host:
        return
    try:
        socket.create_connection((host, int(port)), timeout=REACH_TIMEOUT).close()
    except OSError as e:
        raise ConnectionError(f"nothing answers at {host}:{port} ({e.strerror or e})"
                              ) from None


def local_cpus() -> int:
    """The CPUs this process may run on."""
    return len(os.sched_getaffinity(0))


@contextmanager
def connected(address: str | None, quiet: bool = False,
              cpus: int | None = None) -> Iterator[ModuleType]:
    """Ray, connected for the duration of the block (see the module docstring); a local
    instance gets ``cpus`` CPUs (default: those this process may use)."""
    ray = import_ray(local=address is None)
    if ray.is_initialized():
        yield ray  # a caller (a test) has connected already
        return
    kwargs = {"log_to_driver": not quiet, "logging_level": "ERROR" if quiet else "WARNING"}
    try:
        if address is None:  # "local": a new instance even when a cluster runs here
            ray.init(address="local", num_cpus=cpus or local_cpus(), include_dashboard=False,
                     object_store_memory=LOCAL_OBJECT_STORE, **kwargs)
        else:
            _reachable(address)
            ray.init(address=address, **kwargs)
    except (ConnectionError, RuntimeError, ValueError) as e:
        where = "a local Ray instance" if address is None else f"the Ray cluster at {address}"
        raise ConfigError(f"cannot connect to {where}: {str(e).splitlines()[0]}") from None
    try:
        yield ray
    finally:
        ray.shutdown()
