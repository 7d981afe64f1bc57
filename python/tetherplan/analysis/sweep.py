"""Sweeps of independent trials: run in this process one after the other,
or as Ray tasks (extra `[cluster]`) on a local Ray started for the sweep or
on a running cluster given by its address. Either way the results come back
in the trials' order, so a sweep's numbers do not depend on where it ran.

A trial is a module-level function and picklable arguments (Ray sends both
to its workers); each trial plans or solves from its own seed, so running
it elsewhere gives the same numbers."""

from __future__ import annotations

from typing import Callable, Iterable, Sequence

LOCAL = "local"      # `--ray` without an address: a Ray started on this machine for the sweep


def run_trials(trial: Callable, arguments: Iterable[Sequence], *, ray: str | None = None,
               progress: Callable[[int], None] | None = None) -> list:
    """[trial(*a) for a in arguments], serially (ray None) or as Ray tasks
    (ray "local", or a cluster address such as "ray://head:10001" or
    "auto"); `progress(1)` after each finished trial."""
    arguments = [tuple(a) for a in arguments]
    if ray is None:
        out = []
        for a in arguments:
            out.append(trial(*a))
            if progress:
                progress(1)
        return out
    return _run_on_ray(trial, arguments, ray, progress)


def _run_on_ray(trial, arguments, address, progress) -> list:
    try:
        import ray
    except ImportError as exc:
        raise ImportError("--ray needs Ray: pip install 'tetherplan[cluster]'") from exc
    started_here = not ray.is_initialized()
    if started_here:
        ray.init(address=None if address == LOCAL else address, include_dashboard=False, log_to_driver=False,
                 configure_logging=False)
    try:
        remote = ray.remote(trial)
        pending = [remote.remote(*a) for a in arguments]
        order = {ref: k for k, ref in enumerate(pending)}
        out = [None] * len(pending)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                out[order[ref]] = ray.get(ref)
                if progress:
                    progress(1)
        return out
    finally:
        if started_here:
            ray.shutdown()
