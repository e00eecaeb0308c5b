"""dtfel.dask.study on a LocalCluster with 2 worker processes equals the
single-process dtfel.study, whatever the number of shards."""

import numpy as np
import pytest

import dtfel

from conftest import SCENARIOS

distributed = pytest.importorskip("distributed")


def equal(a, b):
    assert list(a) == list(b)
    for k in a:
        if k == "outcome":
            assert list(a[k]) == list(b[k])
        else:
            assert np.array_equal(a[k], b[k], equal_nan=True), k
            assert a[k].dtype == b[k].dtype, k


@pytest.fixture(scope="module")
def client():
    import dtfel.dask  # noqa: F401

    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as c:
        yield c


def test_dask_study_equals_the_single_process_study(client):
    import dtfel.dask

    s1 = [p for p in SCENARIOS if p.stem == "s1"][0]
    text = s1.read_text()
    vary = {"controller.gamma": "U(0.01,3)", "plant.theta[0]": "N(0.1,0.2)"}
    one = dtfel.study(text, vary, samples=101, seed=9)
    assert len(one["outcome"]) == 101
    for shards in (1, 2, 7):
        equal(dtfel.dask.study(text, vary, samples=101, seed=9, client=client, shards=shards), one)
    grid = {"plant.theta[0]": "0.05:0.6:3", "controller.gains[1]": "0.2:2.2:4"}
    equal(dtfel.dask.study(text, grid, client=client), dtfel.study(text, grid))


def test_dask_study_raises_config_errors(client):
    import dtfel.dask

    with pytest.raises(dtfel.ConfigError, match="plant.thetaa"):
        dtfel.dask.study(SCENARIOS[0].read_text(), {"plant.thetaa[0]": "0:1:3"}, client=client, shards=2)
