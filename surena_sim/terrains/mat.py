"""A soft mat: a 1 m x 1 m, 4 cm foam mat on the floor, with a soft, damped contact (solref 0.05 s).

Shows how a terrain is added: this module and one registry entry (plus ``models/terrain/mat.xml``). The
feet stand on it with the whole sole, as on the floor; the mat sinks a few millimetres under the robot.
"""

from __future__ import annotations

from surena_sim.terrains.floor import Floor


class Mat(Floor):
    """Soft foam mat (``models/terrain/mat.xml``): area contact, soft; the floor's stances (it is wide)."""

    name = "mat"
    supports = ("both", "left", "right")
    support_geom = "mat"
    description = "soft 4 cm foam mat (solref 0.05 s), area contact (both feet or one)"
