"""Test-session set-up: headless rendering must be chosen before anything imports mujoco."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")


def pytest_collection_modifyitems(config, items):
    """Run the tests marked ``slow`` first (stable order otherwise).

    With ``make test``'s two xdist workers a long closed-loop test collected late runs alone at the end while
    the other worker idles; started first, the short tests fill in around the long ones.
    """
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
