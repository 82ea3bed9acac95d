"""Joining a Ray cluster, for the batch command's tasks and the web app's worker pool.

``auto`` joins the cluster this machine already belongs to (``$RAY_ADDRESS``, or the last one
``ray start`` made) and otherwise starts a local one on this machine, which needs no set-up. Any
other value is a cluster address: ``HEAD:6379`` from a node of the cluster, or
``ray://HEAD:10001`` through Ray Client from outside it. Ray is imported only here, when a
cluster is actually asked for.

Ray waits minutes for an address where nothing listens (185 s, retrying), so an address (given, or
``$RAY_ADDRESS`` under ``auto``) is first tried with a plain TCP connect that gives up after
:data:`CONNECT_TIMEOUT_S`.
"""

from __future__ import annotations

import os
import socket
from urllib.parse import urlsplit

from livesketch.errors import LiveSketchError, one_line

#: why ``--ray`` cannot work in an install without Ray (an optional extra)
RAY_MISSING = "Ray is not installed (needed for --ray): pip install livesketch[ray]"
#: how long the address may take to accept a connection, seconds
CONNECT_TIMEOUT_S = 10.0


class ClusterError(LiveSketchError):
    """The Ray cluster cannot be reached or used."""


def import_ray():
    """The ``ray`` module; ClusterError (one line naming ``pip install livesketch[ray]``) without it."""
    try:
        import ray
    except ModuleNotFoundError as exc:
        if exc.name != "ray":
            raise
        raise ClusterError(RAY_MISSING) from None
    return ray


def connect(address: str) -> None:
    """Join the Ray cluster at ``address`` (``auto``: the running one, else a new local one).

    Nothing happens when this process is connected already (e.g. a test's ``ray.init(num_cpus=2)``).
    """
    ray = import_ray()
    if ray.is_initialized():
        return
    check_address(address)
    try:
        ray.init(address=None if address == "auto" else address, logging_level="WARNING", log_to_driver=False)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        raise ClusterError(
            f"cannot reach the Ray cluster at {address!r} ({one_line(str(exc), 160)}); "
            "start one with `ray start --head` or use auto"
        ) from None


def check_address(address: str) -> None:
    """ClusterError (one line) when the cluster ``address`` names (``$RAY_ADDRESS`` under auto) does not answer."""
    if address == "auto":
        check_reachable(os.environ.get("RAY_ADDRESS", ""), "start it, or unset RAY_ADDRESS for a local cluster")
    else:
        check_reachable(address)


def host_port(address: str) -> tuple[str, int] | None:
    """The host and port a cluster address names (``HOST:PORT``, ``ray://HOST:PORT``), else None
    (``auto``, ``local``, an empty ``$RAY_ADDRESS``, no port: Ray reads those itself)."""
    try:
        parts = urlsplit("//" + address.removeprefix("ray://"))
        host, port = parts.hostname, parts.port
    except ValueError:  # a port that is not a number, or out of range
        return None
    return (host, port) if host and port else None


def check_reachable(
    address: str, hint: str = "start one with `ray start --head`, check the address, or use auto"
) -> None:
    """ClusterError (one line, ending in ``hint``) when nothing accepts a connection at ``address``
    within CONNECT_TIMEOUT_S."""
    target = host_port(address)
    if target is None:
        return
    try:
        with socket.create_connection(target, timeout=CONNECT_TIMEOUT_S):
            pass
    except OSError as exc:
        why = exc.strerror or ("timed out" if isinstance(exc, TimeoutError) else type(exc).__name__)
        raise ClusterError(
            f"nothing answers at the Ray cluster address {address!r} ({one_line(why, 80)}); {hint}"
        ) from None


def gpu_count() -> int:
    """GPUs in the connected cluster, all nodes together."""
    import ray

    return int(ray.cluster_resources().get("GPU", 0))


def cpu_count() -> int:
    """CPUs in the connected cluster, all nodes together."""
    import ray

    return int(ray.cluster_resources().get("CPU", 0))
