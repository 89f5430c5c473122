import pytest
import torch as th


@pytest.fixture(autouse=True)
def _one_torch_thread():
    # The tests use tiny networks: more threads only add overhead and contend with other jobs
    th.set_num_threads(1)
