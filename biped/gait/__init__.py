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

The modules read in this order, each importing only those before it (:data:`READING_ORDER`,
which tests/test_seams.py holds the imports to), but for one seam: the track takes moods
by name and asks moodgait for their parameters (moodgait imports nothing of the track).

1. the body and its model: errors, rotation, mjcf (the robot file), body (masses and
   kinematics), ik (leg IK), limits (the joints' limits, one rule);
2. the pendulum and the ZMP: lipm (the cart-table model, solved exactly), zmp (the
   multi-body ZMP), support (the support polygon and the ZMP's margin in it);
3. the planner: curves (arm and head curves of the phase), params, footsteps, rig (the
   posture, the torso under the planned COM), servo (joint torques and servo commands),
   frames (what a sample holds), sources (a gait's inputs over time), planner (the
   balanced periodic walk);
4. the windows: transitions (start, stop, and the change from one walk to another), table
   (a stretch tabulated, read back by interpolation), cache (what is derived once, here and
   on disk), parts (the tabulated windows and cycles);
5. the track: steer (turning a tabulated walk), track (the playable schedule of walks);
6. the mood's parameters on a body: moodgait (a mood's paper walk as gait parameters: the
   shared spatial, lift, tempo and arm factors), tempo (the playback speed at which a
   paper walk stays within every servo's speed limit).

The design and its figures: docs/gait.md.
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

#: the modules in reading order (see above)
READING_ORDER = ("errors", "rotation", "mjcf", "body", "ik", "limits",
                 "lipm", "zmp", "support",
                 "curves", "params", "footsteps", "rig", "servo", "frames", "sources", "planner",
                 "transitions", "table", "cache", "parts",
                 "steer", "track",
                 "moodgait", "tempo")
