"""Joining a Ray cluster, for the batch command's tasks and the web app's worker pool.

``auto`` joins the cluster this machine already belongs to (``$RAY_ADDRESS``, or the last one
``ray start`` made) and otherwise starts a local one on this machine, which needs no set-up. Any
other value is a cluster address: ``HEAD:6379`` from a node of the cluster, or
``ray://HEAD:10001`` through Ray Client from outside it. Ray is imported only here, when a
cluster is actually asked for.
"""

from __future__ import annotations

from livesketch.errors import LiveSketchError, one_line

#: why ``--ray`` cannot work in an install without Ray (an optional extra)
RAY_MISSING = "Ray is not installed (needed for --ray): pip install livesketch[ray]"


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
    try:
        ray.init(address=None if address == "auto" else address, logging_level="WARNING", log_to_driver=False)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        raise ClusterError(
            f"cannot reach the Ray cluster at {address!r} ({one_line(str(exc), 160)}); "
            "start one with `ray start --head` or use auto"
        ) from None


def gpu_count() -> int:
    """GPUs in the connected cluster, all nodes together."""
    import ray

    return int(ray.cluster_resources().get("GPU", 0))


def cpu_count() -> int:
    """CPUs in the connected cluster, all nodes together."""
    import ray

    return int(ray.cluster_resources().get("CPU", 0))
