"""The factor kinds of the HAIF controller that its fused Gauss-Newton plan packs, registered in
this one place (fg_engine.lowering; the plan: fg_engine.continuous.fused_flow).

`haif_lowerings()` returns a fresh registry: g_e pose factors (OffsetJoint, FixedOffset), the
base pose from the wheels (DiffDrive) and the arm root through it (Composite(BaseToRoot,
DiffDrive)), dynamics factors whose forces are attractors (with coupling and saturation),
joint-limit repulsors, rest priors, the base goal or obstacle repulsors, velocity-control
proprioception (beliefs and the action's Newton step), and the energy-free observation factors
(clamps, the obstacle port). A controller level adds it to its scheduler's registry
(models.haif.schedule); any other factor on the level runs on the general rules in the same system.
"""
from __future__ import annotations

from fg_engine.continuous import Clamp, DynamicsFactor, Proprioception
from fg_engine.continuous.fused_flow import GaussNewtonLowering, TermGroup
from fg_engine.lowering import Lowerings
from fg_engine.continuous.functions import Composite
from models.haif.base import BasePoseFactor, DiffDrive
from models.haif.beliefs import PoseFactor
from models.haif.kinematic_functions import FixedOffset, OffsetJoint
from models.haif.lowering_dynamics import DynamicsLowering
from models.haif.lowering_kinematics import DriveLowering, PoseLowering
from models.haif.lowering_proprio import ProprioLowering
from models.haif.obstacle_force import ObstaclePort


class NoTermGroup(TermGroup):
    """Factors without energy (clamps, the obstacle port): nothing to write."""

    writes = False

    def columns(self, factor):
        return []

    def finish(self, slots):
        return []

    def refresh(self):
        return None

    def assemble(self, H, g):
        return None


class NoTerm(GaussNewtonLowering):
    def new_group(self, layout):
        return NoTermGroup(layout)


def haif_lowerings() -> Lowerings:
    pose, drive, silent = PoseLowering(), DriveLowering(), NoTerm()
    return (Lowerings()
            .register(PoseFactor, pose, parts=(OffsetJoint,))
            .register(PoseFactor, pose, parts=(FixedOffset,))
            .register(BasePoseFactor, drive, parts=(DiffDrive,))
            .register(PoseFactor, drive, parts=(Composite,))
            .register(DynamicsFactor, DynamicsLowering())
            .register(Proprioception, ProprioLowering())
            .register(Clamp, silent)
            .register(ObstaclePort, silent))
