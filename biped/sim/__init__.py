"""A simulated ROBOTIS OP3 in MuJoCo: the robot file is data, the world a thin loop of mj_step.

MuJoCo is an optional dependency (``pip install 'biped[sim]'``).  Importing this package
imports nothing heavy; :func:`require_mujoco` imports MuJoCo when a world is built and turns
its absence into :class:`SimUnavailable`, one line on the command line (exit 2).

    from biped.sim.world import SimWorld
    world = SimWorld(pose={"l_knee": 0.5, ...})
    world.set_targets(q)            # radians, in world.joint_names order
    world.step_to(world.time + 0.008)
"""

from __future__ import annotations

from pathlib import Path
from types import ModuleType

from biped.errors import UsageError

__all__ = ["OP3_XML", "SimUnavailable", "require_mujoco"]

#: biped's MJCF of the ROBOTIS OP3 (body only: no floor, light or camera).
OP3_XML: Path = Path(__file__).resolve().parents[1] / "robots" / "op3.xml"

INSTALL_HINT = "pip install 'biped[sim]'"


class SimUnavailable(UsageError):
    """Something the simulation needs is not installed (MuJoCo, off-screen GL, a video writer)."""


def require_mujoco() -> ModuleType:
    """The ``mujoco`` module, or :class:`SimUnavailable` saying how to install it."""
    try:
        import mujoco
    except ImportError as err:
        raise SimUnavailable(
            f"the simulation needs MuJoCo, which is not installed ({err}); {INSTALL_HINT}"
        ) from None
    return mujoco
