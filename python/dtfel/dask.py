"""Studies on a Dask cluster (extra ``dtfel[dask]``): the study is split into
shards (points ``i`` mod ``N``), each run as one Dask task through the
native package, and merged by point index. The result equals
:func:`dtfel.study` whatever the number of shards or workers.

>>> from distributed import Client, LocalCluster          # doctest: +SKIP
>>> client = Client(LocalCluster(n_workers=2))            # doctest: +SKIP
>>> s = dtfel.dask.study("s1.toml", {"controller.gamma": "U(0.05,0.5)"},
...                      samples=10000, client=client)    # doctest: +SKIP
"""

from __future__ import annotations

from typing import Any, Dict, Mapping, Optional

import numpy as np

from . import ConfigError, _source, _study_columns

__all__ = ["study"]


def _shard_task(kind, value, vary, samples, seed, tol, index, count):
    # Runs on a worker: the scenario travels as its (kind, value) pair; a path
    # must be readable on the worker.
    from . import _dtfel

    return _dtfel.study(kind, value, vary, samples, seed, tol, index, count)


def study(
    scenario: Any,
    vary: Mapping[str, str],
    samples: Optional[int] = None,
    seed: int = 0,
    tol: float = 1e-2,
    client=None,
    shards: Optional[int] = None,
) -> Dict[str, np.ndarray]:
    """:func:`dtfel.study` split into ``shards`` Dask tasks on ``client``
    (default: the current client; shards default to 2 per worker thread) and
    merged. Equal to :func:`dtfel.study` on the same arguments."""
    try:
        from distributed import get_client
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("dtfel.dask needs distributed: pip install 'dtfel[dask]'") from e
    from . import _vary_list

    if client is None:
        client = get_client()
    if shards is None:
        threads = sum(client.nthreads().values()) or 1
        shards = 2 * threads
    shards = int(shards)
    if shards < 1:
        raise ConfigError("shards: must be at least 1")
    kind, value = _source(scenario)
    vl = _vary_list(vary)
    samples = None if samples is None else int(samples)
    futures = [
        client.submit(_shard_task, kind, value, vl, samples, int(seed), float(tol), i, shards, pure=False)
        for i in range(shards)
    ]
    parts = client.gather(futures)
    keys = [k for k in parts[0] if k != "points"]
    index = np.concatenate([p["index"] for p in parts])
    order = np.argsort(index, kind="stable")
    merged: Dict[str, Any] = {}
    for k in keys:
        if k == "outcome":
            col = np.array([o for p in parts for o in p[k]], dtype=object)
        else:
            col = np.concatenate([np.asarray(p[k]) for p in parts])
        merged[k] = col[order]
    if not np.array_equal(merged["index"], np.arange(parts[0]["points"])):
        raise RuntimeError("internal: the shards do not cover the study")
    merged["outcome"] = list(merged["outcome"])
    return _study_columns(merged)
