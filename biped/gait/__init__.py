"""The gait engine: gait parameters in, a balanced joint trajectory for a robot body out;
a mood in, its walk on the robot; a schedule of moods in, a playable track out.

    from biped.gait import GaitParams, GaitTrack, load_body, plan_gait, plan_walk, gait_params

    body = load_body("op3.xml")                 # biped's own MJCF reader, no MuJoCo needed
    gait = plan_gait(body, GaitParams(period_s=1.2, stride_m=0.08))
    frames = gait.sample(times_s)               # periodic: t = 0 at the right foot's strike
    run = plan_walk(gait, 10)                   # from standing still back to standing still
    frames.angles_deg                           # (N, J) in body.joint_names order
    frames.zmp, frames.support, frames.zmp_margin_m   # for plots and checks
    run.sample(t, servo=ServoModel.from_body(body)).command_deg  # sag/lag compensated

    params = gait_params("tired", body, config) # the mood on this robot (moodgait)
    track = GaitTrack(body, [("normal", 3), ("tired:0.5", None)], config=config)
    fr = track.sample(times_s)                  # tabulated: microseconds a frame
    fr.command_deg, fr.cycles, track.label(fr.entry[0], fr.weight[0])
    stopped = track.with_stop(t)                # a new plan: to the end of its step, then stands

Modules: :mod:`~biped.gait.mjcf` (reader), :mod:`~biped.gait.body` (mass and kinematic
model), :mod:`~biped.gait.ik` (leg IK), :mod:`~biped.gait.lipm` (cart-table model),
:mod:`~biped.gait.zmp` (multi-body ZMP), :mod:`~biped.gait.footsteps`,
:mod:`~biped.gait.curves` (arm and head curves of the phase), :mod:`~biped.gait.rig`
(the posture, and the torso under the planned COM), :mod:`~biped.gait.planner` (the
periodic walk), :mod:`~biped.gait.transitions` (start, stop, and the change from one walk
to another), :mod:`~biped.gait.servo` (joint torques and servo commands),
:mod:`~biped.gait.frames` (what a sample holds), :mod:`~biped.gait.moodgait` (a mood's
paper walk as gait parameters for a body: the shared spatial, lift and tempo factors),
:mod:`~biped.gait.table` and :mod:`~biped.gait.track` (the tabulated, playable walk),
:mod:`~biped.gait.cache` (what is derived once, in this process and on disk),
:mod:`~biped.gait.tempo` (the playback speed at which a paper walk stays within every
servo's speed limit).
"""

from biped.gait.body import Body, Side, load_body
from biped.gait.curves import JointCurves
from biped.gait.errors import GaitParamError, GaitPlanError, ModelFileError
from biped.gait.frames import GaitChecks, GaitFrames, JointCheck
from biped.gait.moodgait import RobotFactors, gait_params, robot_factors
from biped.gait.params import GaitParams, SwingShape
from biped.gait.planner import RobotGait, plan_gait
from biped.gait.servo import ServoModel
from biped.gait.track import GaitTrack, TrackChecks, TrackEntry, TrackFrames
from biped.gait.transitions import WalkRun, plan_walk

__all__ = ["Body", "Side", "load_body", "GaitParams", "SwingShape", "RobotGait", "WalkRun",
           "plan_gait", "plan_walk", "GaitFrames", "GaitChecks", "JointCheck", "ServoModel",
           "ModelFileError", "GaitParamError", "GaitPlanError", "JointCurves",
           "gait_params", "robot_factors", "RobotFactors", "GaitTrack", "TrackEntry",
           "TrackFrames", "TrackChecks"]
