"""A real Dask cluster for `flapcosim life --scheduler`, its workers in a folder of their own."""

import pytest
from dask_helpers import dask_cluster as start_cluster


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory, project_fmu):
    """A scheduler and 2 worker processes (1 thread each) on 127.0.0.1, whose working directory is
    neither the study's nor the tests': a path that reached them relative would not be found."""
    project_fmu("Linkage")
    tmp = tmp_path_factory.mktemp("dask")
    cwd = tmp / "worker-cwd"
    cwd.mkdir()
    with start_cluster(tmp, 2, cwd) as cluster:
        yield {**cluster, "worker_cwd": cwd}
