"""The gait engine: gait parameters in, a balanced joint trajectory for a robot body out.

    from biped.gait import GaitParams, load_body, plan_gait, ServoModel

    body = load_body("op3.xml")                 # biped's own MJCF reader, no MuJoCo needed
    gait = plan_gait(body, GaitParams(period_s=1.2, stride_m=0.08))
    frames = gait.sample(times_s)               # periodic: t = 0 at the right foot's strike
    run = gait.walk(cycles=10)                  # from standing still back to standing still
    frames = run.sample(np.arange(0, run.duration_s, 1 / 125))
    frames.angles_deg                           # (N, J) in body.joint_names order
    frames.zmp, frames.support, frames.zmp_margin_m   # for plots and checks
    run.sample(t, servo=ServoModel(21.1, 1.084, 0.045)).command_deg  # sag/lag compensated

Modules: :mod:`~biped.gait.mjcf` (reader), :mod:`~biped.gait.body` (mass and kinematic
model), :mod:`~biped.gait.ik` (leg IK), :mod:`~biped.gait.lipm` (cart-table model),
:mod:`~biped.gait.zmp` (multi-body ZMP), :mod:`~biped.gait.footsteps`,
:mod:`~biped.gait.rig` (torso under the planned COM), :mod:`~biped.gait.planner` (the
periodic walk), :mod:`~biped.gait.transitions` (start and stop), :mod:`~biped.gait.servo`
(joint torques and servo commands), :mod:`~biped.gait.frames` (what a sample holds),
:mod:`~biped.gait.tempo` (the playback speed at which a walk stays within every servo's
speed limit).
"""

from biped.gait.body import Body, Side, load_body
from biped.gait.errors import GaitParamError, GaitPlanError, ModelFileError
from biped.gait.frames import GaitChecks, GaitFrames, JointCheck
from biped.gait.params import GaitParams, SwingShape
from biped.gait.planner import RobotGait, plan_gait
from biped.gait.servo import ServoModel
from biped.gait.transitions import WalkRun

__all__ = ["Body", "Side", "load_body", "GaitParams", "SwingShape", "RobotGait", "WalkRun",
           "plan_gait", "GaitFrames", "GaitChecks", "JointCheck", "ServoModel",
           "ModelFileError", "GaitParamError", "GaitPlanError"]
