"""biped.gait.body / mjcf: the robot's model read by biped's own MJCF parser, checked
against MuJoCo itself on biped's OP3 and on the MuJoCo Menagerie's, and the parser's
refusals."""

import numpy as np
import pytest

from biped.errors import ConfigError
from biped.gait.body import Side, convex_hull, load_body
from biped.gait.errors import ModelFileError
from biped.gait.rotation import quat_to_matrix
from biped.gait.servo import ServoModel

from conftest import OP3_XML, reference_xml


@pytest.fixture(scope="module", params=["own", "reference"])
def op3_file(request):
    """biped's OP3, and the Menagerie's file as published (the parser on a third party's
    MJCF, with its meshes and classes)."""
    if request.param == "own":
        return OP3_XML
    return reference_xml("to check the parser on a third party's MJCF")


@pytest.fixture(scope="module")
def op3(op3_file):
    return load_body(op3_file)


@pytest.fixture(scope="module")
def mj(op3_file):
    mujoco = pytest.importorskip("mujoco", reason="the check against MuJoCo needs the sim "
                                 "extra (mujoco)")
    return mujoco, mujoco.MjModel.from_xml_path(str(op3_file))


def _random_states(body, rng, n):
    for _ in range(n):
        q = rng.uniform(-1.2, 1.2, body.n_joints)
        pos = rng.normal(scale=0.3, size=3)
        quat = rng.normal(size=4)
        yield q, pos, quat / np.linalg.norm(quat)


def _mujoco_pose(mujoco, m, body, q, pos, quat):
    d = mujoco.MjData(m)
    d.qpos[:3], d.qpos[3:7] = pos, quat
    for j, name in enumerate(body.joint_names):
        d.qpos[m.jnt_qposadr[m.joint(name).id]] = q[j]
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    return d


def test_joints_tree_and_mass_match_mujoco(op3, mj):
    mujoco, m = mj
    hinges = tuple(m.joint(i).name for i in range(m.njnt) if m.jnt_type[i] == 3)
    assert op3.joint_names == hinges
    assert op3.total_mass == pytest.approx(float(m.body_subtreemass[1]), abs=1e-12)
    for i, name in enumerate(op3.link_names):
        b = m.body(name)
        parent = op3.parent[i]
        assert (b.parentid[0] - 1) == parent  # mujoco's body 0 is the world
        assert float(m.body_mass[b.id]) == pytest.approx(op3.mass[i], abs=1e-12)


def test_link_frames_sole_corners_and_com_match_mujoco_at_50_random_poses(op3, mj):
    mujoco, m = mj
    rng = np.random.default_rng(3)
    for q, pos, quat in _random_states(op3, rng, 50):
        d = _mujoco_pose(mujoco, m, op3, q, pos, quat)
        fr = op3.forward(q[None], pos[None], quat_to_matrix(quat)[None])
        for i, name in enumerate(op3.link_names):
            bid = m.body(name).id
            assert np.abs(fr.pos[0, i] - d.xpos[bid]).max() < 1e-6
            assert np.abs(fr.rot[0, i] - d.xmat[bid].reshape(3, 3)).max() < 1e-6
        assert np.abs(op3.com(fr)[0] - d.subtree_com[1]).max() < 1e-6
        axes, anchors = op3.joint_axes(fr)
        for j, name in enumerate(op3.joint_names):
            jid = m.joint(name).id
            assert np.abs(axes[0, j] - d.xaxis[jid]).max() < 1e-6
            assert np.abs(anchors[0, j] - d.xanchor[jid]).max() < 1e-6
        for leg in op3.legs.values():
            ours = op3.sole_corners_world(fr, leg.sole)[0]
            theirs = []
            for g in range(m.ngeom):
                if m.geom_bodyid[g] == m.body(op3.link_names[leg.sole.link]).id and \
                        m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
                    r = d.geom_xmat[g].reshape(3, 3)
                    h = m.geom_size[g]
                    for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                        theirs.append(d.geom_xpos[g] + r @ (np.array([sx, sy, -1.0]) * h))
            theirs = np.array(theirs)
            # same set of points (each of ours has a MuJoCo corner within 1e-6 m)
            dist = np.linalg.norm(ours[:, None] - theirs[None], axis=2)
            assert dist.min(axis=1).max() < 1e-6 and dist.min(axis=0).max() < 1e-6


def test_soles_are_flat_plates_centred_under_the_ankle_and_outward(op3):
    zero = op3.forward(np.zeros((1, op3.n_joints)))
    for side, leg in op3.legs.items():
        assert leg.side is side
        p, r = op3.sole_pose(zero, leg.sole)
        assert np.allclose(r[0], np.eye(3))  # level, facing forward in the zero pose
        assert p[0, 2] == pytest.approx(-0.27915, abs=1e-9)  # ankle to sole 0.0305 m
        poly = leg.sole.polygon
        assert np.ptp(poly[:, 0]) == pytest.approx(0.127, abs=1e-9)  # 0.127 m long
        assert np.ptp(poly[:, 1]) == pytest.approx(0.078, abs=1e-9)  # wide box 0.078 m
        # the hull's centroid is the sole frame's origin; the ankle roll axis is inward
        assert np.abs(poly.mean(axis=0)[0]) < 1e-12
        ankle = zero.pos[0, leg.links[-1]]
        outward = side.sign * (p[0, 1] - ankle[1])
        assert 0.010 < outward < 0.016
        world = op3.sole_polygon_world(zero, leg.sole)[0]
        assert np.allclose(world[:, 2], p[0, 2])
        assert np.allclose(world[:, :2], poly + p[0, :2])


def test_chains_come_from_the_tree(op3):
    name = op3.joint_names
    for side, pre in ((Side.LEFT, "l_"), (Side.RIGHT, "r_")):
        leg = op3.legs[side]
        assert [name[j] for j in leg.joints] == [pre + n for n in (
            "hip_yaw", "hip_roll", "hip_pitch", "knee", "ank_pitch", "ank_roll")]
        assert leg.pitch == (2, 3, 4)
        arm = op3.arms[side]
        assert [name[j] for j in arm.joints] == [pre + n for n in ("sho_pitch", "sho_roll", "el")]
        assert (arm.pitch, arm.roll, arm.elbow) == (0, 1, 2)
    assert [name[j] for j in op3.head.joints] == ["head_pan", "head_tilt"]
    assert (op3.head.pan, op3.head.tilt) == (0, 1)


def test_convex_hull_is_counter_clockwise_and_drops_inner_points():
    pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [0.5, 0.0]])
    hull = convex_hull(pts)
    assert len(hull) == 4
    x, y = hull[:, 0], hull[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(1.0)


# ------------------------------------------------------------------ the parser's rules

ROBOT = """<mujoco model="tiny">
  {compiler}
  <default>
    <joint damping="1"/>
    <default class="sole"><geom type="box"/></default>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="torso" pos="0 0 0.3">
      <freejoint/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      {legs}
    </body>
  </worldbody>
</mujoco>
"""
LEG = """<body name="{s}hip" pos="0 {y} 0">
        <joint name="{s}yaw" axis="0 0 1" {range}/>
        <inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
        <body name="{s}roll"><joint name="{s}roll" axis="1 0 0"/>
          <inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
          <body name="{s}pitch"><joint name="{s}pitch" axis="0 1 0"/>
            <inertial pos="0 0 -0.05" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
            <body name="{s}knee" pos="0 0 -0.1"><joint name="{s}knee" axis="0 1 0"/>
              <inertial pos="0 0 -0.05" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
              <body name="{s}ankle" pos="0 0 -0.1"><joint name="{s}ank_pitch" axis="0 1 0"/>
                <inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
                <body name="{s}foot"><joint name="{s}ank_roll" axis="1 0 0"/>
                  <inertial pos="0 0 -0.02" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
                  <geom class="sole" {geom}/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>"""


def _robot(tmp_path, compiler='<compiler angle="radian"/>', range_="", geom=None,
           replace=None, name="robot.xml"):
    geom = geom or 'pos="0.01 0 -0.03" size="0.05 0.03 0.004"'
    legs = LEG.format(s="l_", y=0.04, range=range_, geom=geom) + "\n" + \
        LEG.format(s="r_", y=-0.04, range="", geom=geom)
    text = ROBOT.format(compiler=compiler, legs=legs)
    for old, new in (replace or {}).items():
        assert old in text
        text = text.replace(old, new, 1)
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_small_robot_is_read_with_degrees_converted(tmp_path):
    body = load_body(_robot(tmp_path, compiler='<compiler angle="degree"/>',
                            range_='range="-30 45"'))
    j = body.joint_index["l_yaw"]
    assert body.range_rad[j] == pytest.approx((np.radians(-30), np.radians(45)))
    assert body.range_rad[body.joint_index["r_yaw"]] is None
    assert body.total_mass == pytest.approx(2.2)
    # MJCF's default is degree too
    body = load_body(_robot(tmp_path, compiler="", range_='range="-30 45"'))
    assert body.range_rad[j] == pytest.approx((np.radians(-30), np.radians(45)))
    assert set(body.legs) == {Side.LEFT, Side.RIGHT}
    assert body.arms == {} and body.head is None


@pytest.mark.parametrize("change,rule", [
    ({'<body name="l_knee" pos="0 0 -0.1">': '<body name="l_knee" pos="0 0 -0.1" euler="0 0 1">'},
     '<body name="l_knee">: orientation by \'euler\' is not supported; give quat'),
    ({'<joint name="l_knee" axis="0 1 0"/>\n'
      '              <inertial pos="0 0 -0.05" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>':
      '<joint name="l_knee" axis="0 1 0"/>'},
     '<body name="l_knee">: no <inertial>; biped takes masses only from <inertial>'),
    ({'<joint name="l_knee" axis="0 1 0"/>': '<joint name="l_knee" type="slide" axis="0 1 0"/>'},
     '<joint name="l_knee">: type="slide" is not supported; valid: hinge'),
    ({'<freejoint/>': ''}, '<body name="torso">: the root body needs <freejoint/>'),
    ({'<geom class="sole" ': '<geom class="soles" '}, 'class="soles" is not defined'),
    ({'<geom type="box"/>': '<geom type="capsule"/>'}, 'must be a box, not capsule'),
    ({'axis="0 1 0"/>': 'axis="0 1"/>'}, 'axis="0 1": must be 3 finite numbers'),
    ({'mass="1"': 'mass="heavy"'}, 'mass="heavy": not 1 numbers'),
    ({'</worldbody>': '<body name="extra"/></worldbody>'}, '2 bodies directly under <worldbody>'),
    ({'<default>': '<default><include file="x.xml"/>'}, '<include> is not supported'),
    ({'</mujoco>': ''}, 'not well-formed XML'),
])
def test_unsupported_input_is_one_line_naming_file_element_and_rule(tmp_path, change, rule):
    path = _robot(tmp_path, replace=change)
    with pytest.raises(ModelFileError) as e:
        load_body(path)
    msg = str(e.value)
    assert isinstance(e.value, ConfigError)
    assert "\n" not in msg and msg.startswith(str(path) + ":")
    assert rule in msg


def test_inertiafromgeom_true_is_refused(tmp_path):
    path = _robot(tmp_path, compiler='<compiler angle="radian" inertiafromgeom="true"/>')
    with pytest.raises(ModelFileError, match="inertiafromgeom"):
        load_body(path)


def test_a_robot_without_soles_or_with_a_short_leg_is_refused(tmp_path):
    with pytest.raises(ModelFileError, match="a left and a right sole are needed"):
        load_body(_robot(tmp_path, replace={'<geom class="sole" ': '<geom '}))
    short = _robot(tmp_path, replace={'<joint name="l_ank_pitch" axis="0 1 0"/>': ''})
    with pytest.raises(ModelFileError, match="left leg has 5 joints"):
        load_body(short)


def test_a_missing_file_is_one_line(tmp_path):
    with pytest.raises(ModelFileError, match="cannot read the model file"):
        load_body(tmp_path / "nothing.xml")


ACTUATORS = """  <actuator>
    {items}
  </actuator>
</mujoco>"""


def _with_servos(tmp_path, items: str):
    path = _robot(tmp_path, replace={
        "</mujoco>": ACTUATORS.format(items=items),
        '<joint damping="1"/>': '<joint damping="1" armature="0.02" frictionloss="0.01"/>'
                                '<position kp="7"/>'})
    return load_body(path)


def test_the_servos_are_read_from_the_actuators_and_joints(tmp_path):
    names = [f"{s}{j}" for s in ("l_", "r_")
             for j in ("yaw", "roll", "pitch", "knee", "ank_pitch", "ank_roll")]
    items = "\n    ".join(f'<position joint="{n}"' + (' kp="30" kv="0.5"' if n == "l_knee" else "")
                          + ' forcerange="-3 3"/>' for n in names)
    body = _with_servos(tmp_path, items)
    s = ServoModel.from_body(body)
    k = body.joint_index["l_knee"]
    assert s.stiffness_nm_per_rad[k] == 30.0 and s.damping_nms_per_rad[k] == pytest.approx(1.5)
    assert s.stiffness_nm_per_rad[body.joint_index["r_knee"]] == 7.0  # the default class
    assert s.armature_kgm2 == pytest.approx((0.02,) * body.n_joints)
    assert body.frictionloss == pytest.approx([0.01] * body.n_joints)
    assert body.actuators["l_knee"].forcerange == (-3.0, 3.0)


@pytest.mark.parametrize("items,rule", [
    ('<motor joint="l_knee"/>', "<motor> on joint 'l_knee': the gait's servo model needs a "
                                "<position> actuator"),
    ('<position joint="l_knee"/><position joint="l_knee"/>', "has a second actuator"),
    ('<position joint="l_knee" kp="-2"/>', 'kp="-2" must be > 0'),
])
def test_bad_servos_are_one_line(tmp_path, items, rule):
    with pytest.raises(ModelFileError) as e:
        _with_servos(tmp_path, items)
    assert rule in str(e.value) and "\n" not in str(e.value)


def test_a_joint_without_a_servo_is_named(tmp_path):
    body = _with_servos(tmp_path, '<position joint="l_knee"/>')
    with pytest.raises(ModelFileError, match="no <position> actuator for joint.*l_yaw"):
        ServoModel.from_body(body)
