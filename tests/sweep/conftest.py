"""Fixtures of the sweep tests: the demo FMUs built once, a real Dask cluster on 127.0.0.1."""

import pytest
from dask_helpers import dask_cluster as start_cluster


@pytest.fixture(scope="session")
def demo_fmus(project_fmu):
    """Build the demo FMUs once, before any sweep process needs them."""
    return project_fmu("OscillatorMass"), project_fmu("OscillatorCoupling")


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory, demo_fmus):
    """A real Dask scheduler and a worker (2 worker processes, 1 thread each) on 127.0.0.1."""
    with start_cluster(tmp_path_factory.mktemp("dask")) as cluster:
        yield cluster
