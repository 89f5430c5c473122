import pytest
import torch as th

# The modules whose tests train for a minute or so, longest first: they start first (the Makefile hands each
# pytest-xdist worker one test at a time), so that no worker is left with one of them at the end
LONG_MODULES = ("test_learning.py", "test_bench_command.py")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    def rank(item: pytest.Item) -> int:
        return LONG_MODULES.index(item.path.name) if item.path.name in LONG_MODULES else len(LONG_MODULES)

    items.sort(key=rank)


@pytest.fixture(autouse=True)
def _one_torch_thread():
    # The tests use tiny networks: more threads only add overhead and contend with other jobs
    th.set_num_threads(1)
