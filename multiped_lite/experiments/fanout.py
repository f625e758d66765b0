"""The one way runs are fanned out: a `concurrent.futures.Executor`.

* ``workers=1`` (or one job): in this process, one run after the other;
* otherwise local processes (`ProcessPoolExecutor`, ``workers`` of them, default one per CPU);
* ``cluster="tcp://host:8786"``: the scheduler of an existing Dask cluster
  (``dask.distributed.Client(address).get_executor()``; the optional extra
  ``pip install 'multiped-lite[cluster]'``, and multiped-lite installed on its workers).

Every run is seeded and independent of the others, so the results are the same whichever
executor runs them (``tests/test_experiments_cluster.py`` checks it against a LocalCluster).

>>> with executor(workers=1) as ex:
...     list(ex.map(abs, [-1, 2]))
[1, 2]
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor

from multiped_lite.limits import check_int

__all__ = ["CLUSTER_EXTRA", "InProcess", "executor", "require_distributed"]

CLUSTER_EXTRA = "pip install 'multiped-lite[cluster]'"
"""How to install what ``cluster=`` needs (dask.distributed)."""

CONNECT_TIMEOUT_S = 30
"""How long to try to reach a cluster's scheduler before giving up (an OSError)."""


class InProcess(Executor):
    """An executor that runs each call at once, in this process (no pickling)."""

    def submit(self, fn, /, *args, **kwargs) -> Future:
        fut: Future = Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as e:  # noqa: BLE001 (the future holds it, as a pool's would)
            fut.set_exception(e)
        return fut


def require_distributed(what: str = "cluster"):
    """The `distributed` module, or an ImportError naming the extra that installs it."""
    try:
        import distributed
    except ImportError:
        raise ImportError(
            f"{what} needs dask.distributed, which is not installed: {CLUSTER_EXTRA}"
        ) from None
    return distributed


def _client(address: str):
    """A dask.distributed Client of the scheduler at `address`."""
    if not isinstance(address, str) or not address.strip():
        raise ValueError(f"cluster={address!r} must be a scheduler address, e.g. tcp://host:8786")
    distributed = require_distributed(f"cluster={address!r}")
    return distributed.Client(address, timeout=CONNECT_TIMEOUT_S)


@contextlib.contextmanager
def executor(
    workers: int | None = None, cluster: str | None = None, jobs: int | None = None
) -> Iterator[Executor]:
    """The executor of `workers` local processes or of the Dask scheduler at `cluster` (not
    both); `jobs`: how many runs it will get (no more processes than that)."""
    workers = check_int(workers, "workers", 1, none_ok=True)
    if cluster is not None:
        if workers is not None:
            raise ValueError(f"workers={workers} and cluster={cluster!r}: give one of them")
        client = _client(cluster)
        try:
            with client.get_executor(pure=False) as ex:
                yield ex
        finally:
            client.close()
        return
    n = min(workers or os.cpu_count() or 1, jobs or 1 << 30)
    if n <= 1:
        yield InProcess()
        return
    with ProcessPoolExecutor(max_workers=n) as ex:
        yield ex
