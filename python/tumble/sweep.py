"""Sweeps over many independent plans: on this machine's cores (threads: a plan runs in the core
without Python's lock) or as Ray tasks on a Ray cluster (``ray=ADDRESS``, or ``"auto"`` for the
cluster this machine belongs to; the optional extra ``tumble[ray]``).

Every sweep of tumble goes through here: ``tumble plan --seeds``, ``tumble reproduce``,
``tumble arena``, ``tumble learn`` and ``tumble track-sweep``. A job is a pure function of its
arguments (a plan is a pure function of task, seed and budget), so the results, and the files
written from them, are the same whichever way the jobs ran; only wall times differ.

>>> from tumble.sweep import pmap
>>> pmap(lambda x: x * x, [1, 2, 3], workers=2)
[1, 4, 9]
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor, as_completed
from typing import Any, Callable, Iterable, Iterator, TypeVar

from tumble.errors import InputError

T = TypeVar("T")
R = TypeVar("R")


def default_workers() -> int:
    """The cores this process may run on: the default of every ``workers`` argument."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _ray():
    try:
        import ray
    except ImportError:
        raise InputError("--ray needs Ray: pip install 'tumble[ray]'") from None
    return ray


def connect(address: str) -> Any:
    """Joins the Ray cluster at `address` ("auto": the one this machine belongs to, as
    `ray start` left it; "host:port" of its head). Returns the ray module. Joining once is
    enough: a second call with the same address does nothing."""
    if not isinstance(address, str) or not address.strip():
        raise InputError(f"--ray needs a cluster's address (host:port, or auto), got {address!r}")
    # Ray's own C++ warnings would go to stderr between tumble's lines
    os.environ.setdefault("RAY_BACKEND_LOG_LEVEL", "error")
    ray = _ray()
    if address != "auto" and not ray.is_initialized():
        _probe(address)
    if not ray.is_initialized():
        try:
            ray.init(address=address, logging_level="ERROR", log_to_driver=False, configure_logging=False)
        except (ConnectionError, RuntimeError, ValueError) as e:
            first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise InputError(f"--ray {address}: cannot join a Ray cluster there: {first}") from None
    return ray


def _probe(address: str, timeout: float = 5.0) -> None:
    """An InputError at once when nothing listens at host:port (Ray itself would retry for
    minutes)."""
    import socket

    host, _, port = address.rpartition(":")
    if not host or not port.isdigit():
        raise InputError(f"--ray {address}: a cluster's address is host:port (its head's GCS port), or auto")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout).close()
    except OSError as e:
        raise InputError(f"--ray {address}: no Ray cluster answers there ({e.strerror or e})") from None


def _call(f: Callable, x: Any) -> Any:
    return f(x)


def completed(f: Callable[[T], R], items: Iterable[T], *, workers: int | None = None,
              ray: str | None = None) -> Iterator[tuple[int, R]]:
    """`f` over `items`; yields (index, result) as each job finishes. With `ray`, each job is
    a Ray task of one CPU on that cluster (`f` and the items travel by pickle, the results
    back); else `workers` threads here (default: every core)."""
    items = list(items)
    if not items:
        return
    if ray is not None:
        r = connect(ray)
        remote = r.remote(num_cpus=1, max_retries=0)(_call)
        ref_f = r.put(f)
        refs = {remote.remote(ref_f, x): k for k, x in enumerate(items)}
        pending = list(refs)
        try:
            while pending:
                ready, pending = r.wait(pending, num_returns=1)
                for ref in ready:
                    yield refs[ref], r.get(ref)
        finally:
            for ref in pending:
                r.cancel(ref)
        return
    workers = workers or default_workers()
    if workers <= 1 or len(items) == 1:
        for k, x in enumerate(items):
            yield k, f(x)
        return
    with ThreadPoolExecutor(max_workers=min(workers, len(items))) as pool:
        futures = {pool.submit(f, x): k for k, x in enumerate(items)}
        try:
            for fut in as_completed(futures):
                yield futures[fut], fut.result()
        finally:
            for fut in futures:
                fut.cancel()


def pmap(f: Callable[[T], R], items: Iterable[T], *, workers: int | None = None, ray: str | None = None) -> list[R]:
    """`f` over `items`, the results in the order of `items` (see :func:`completed`)."""
    items = list(items)
    out: list = [None] * len(items)
    for k, r in completed(f, items, workers=workers, ray=ray):
        out[k] = r
    return out
