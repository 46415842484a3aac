"""Test-session set-up: headless rendering must be chosen before anything imports mujoco."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")


def pytest_collection_modifyitems(config, items):
    """Start the tests marked ``slow`` first, shared out between the xdist workers (stable order otherwise).

    ``--dist worksteal`` (``make test``) gives each of its ``n`` workers one contiguous ``n``-th of this
    list and lets an idle worker take the back half of another's queue. With every slow test at the front of
    the list they all fell to the first worker, the others stole only short tests and the first worker ran
    long tests alone at the end; so each worker's share starts with every ``n``-th slow test and the short
    ones fill in behind (and are what gets stolen). One process (no xdist): the slow tests first.
    """
    slow = [item for item in items if item.get_closest_marker("slow") is not None]
    fast = [item for item in items if item.get_closest_marker("slow") is None]
    workers = max(1, int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")))
    ordered, start = [], 0
    for k in range(workers):
        share = (len(items) - len(ordered)) // (workers - k)  # the scheduler's own split
        mine = slow[k::workers]
        take = max(0, share - len(mine)) if k < workers - 1 else len(fast)
        ordered += mine + fast[start : start + take]
        start += take
    assert len(ordered) == len(items)
    items[:] = ordered
