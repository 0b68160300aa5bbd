"""URDF import: URDFs nobody here wrote (pybullet_data's) against Pinocchio and pybullet, the fixed-
joint merge, every error case, extras, and the round trip of every library robot."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest

from armgym import dynamics as D
from armgym.dynamics.urdf_import import URDFError, axis_frame
from tests.conftest import ROBOTS, random_arm, random_state

pin = pytest.importorskip("pinocchio")
pybullet_data = pytest.importorskip("pybullet_data")
DATA = Path(pybullet_data.getDataPath())

# (file, tip, joints Pinocchio must lock at 0 to match, check_inertia)
THIRD_PARTY = {
    "kuka_iiwa": ("kuka_iiwa/model.urdf", None, (), True),
    "panda": ("franka_panda/panda.urdf", "panda_hand", ("panda_finger_joint1", "panda_finger_joint2"), True),
    # xarm6's link2 and link3 inertias break the triangle inequality (by 1 % and 9 %)
    "xarm6": ("xarm/xarm6_robot.urdf", None, (), False),
}


def pinocchio_model(path: Path, lock: tuple[str, ...] = ()):
    model = pin.buildModelFromUrdf(str(path))
    if lock:
        model = pin.buildReducedModel(model, [model.getJointId(j) for j in lock], pin.neutral(model))
    return model


def close(a, b, rtol=1e-9):
    a, b = np.asarray(a), np.asarray(b)
    assert np.abs(a - b).max() <= rtol * max(1.0, np.abs(b).max()), np.abs(a - b).max()


def compare_with_pinocchio(model: D.RobotModel, pm, tip: str, rng, states: int = 6) -> None:
    """Tip pose, Jacobian, B, g, inverse and forward dynamics at random states, to 1e-9 relative."""
    pd = pm.createData()
    fid = pm.getFrameId(tip)
    q, qd, qdd = random_state(model, rng, (states,))
    T, J = D.forward_kinematics(model, q), D.geometric_jacobian(model, q)
    B, g = D.inertia_matrix(model, q), D.gravity_torque(model, q)
    tau = D.inverse_dynamics(model, q, qd, qdd)
    tau_fd = tau + rng.normal(size=tau.shape)
    fd = D.forward_dynamics(model, q, qd, tau_fd)
    for s in range(states):
        pin.forwardKinematics(pm, pd, q[s])
        pin.updateFramePlacements(pm, pd)
        close(T[s], pd.oMf[fid].homogeneous)
        pin.computeJointJacobians(pm, pd, q[s])
        close(J[s], pin.getFrameJacobian(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED))
        Bp = pin.crba(pm, pd, q[s])
        close(B[s], np.triu(Bp) + np.triu(Bp, 1).T)
        close(g[s], pin.computeGeneralizedGravity(pm, pd, q[s]))
        close(tau[s], pin.rnea(pm, pd, q[s], qd[s], qdd[s]))
        close(fd[s], pin.aba(pm, pd, q[s], qd[s], tau_fd[s]))


@pytest.mark.parametrize("name", THIRD_PARTY)
def test_third_party_urdfs_agree_with_pinocchio(name, rng):
    file, tip, lock, check = THIRD_PARTY[name]
    model = D.load_robot(DATA / file, tip=tip, check_inertia=check).without_friction()
    pm = pinocchio_model(DATA / file, lock)
    assert model.n == pm.nv
    compare_with_pinocchio(model, pm, tip or model.links[-1].name, rng)


def inertial(mass: float, xyz="0 0 0", rpy="0 0 0", diag=(0.01, 0.02, 0.025), off=(0.0, 0.0, 0.0)) -> str:
    ixx, iyy, izz = diag
    ixy, ixz, iyz = off
    return (
        f'<inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{mass}"/>'
        f'<inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="{ixy}" ixz="{ixz}" iyz="{iyz}"/></inertial>'
    )


def joint(name, kind, parent, child, xyz="0 0 0", rpy="0 0 0", axis="0 0 1", extra="") -> str:
    limit = (
        '<limit lower="-2" upper="2" effort="50" velocity="3"/>' if kind in ("revolute", "prismatic") else ""
    )
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{limit}{extra}</joint>'
    )


def write_urdf(tmp_path: Path, links: dict[str, str], joints: list[str], name="test_arm") -> Path:
    body = "".join(f'<link name="{k}">{v}</link>' for k, v in links.items()) + "".join(joints)
    path = tmp_path / f"{name}.urdf"
    path.write_text(f'<?xml version="1.0"?><robot name="{name}">{body}</robot>')
    return path


def merge_arm(tmp_path: Path) -> Path:
    """Five moving joints (axes z, y, a slanted prismatic, -x, -z), fixed joints on the chain, a
    fixed side branch with mass, a world-fixed side link, and a locked finger below the tip."""
    links = {
        "base": inertial(3.0),
        "pedestal_sensor": inertial(0.5),
        "mount": inertial(1.0),
        "l1": inertial(2.0, "0.01 0.02 0.1", "0.3 -0.2 0.5", off=(0.001, -0.002, 0.0005)),
        "l1b": inertial(0.7, "0.05 0 0", "0 0.4 0"),
        "camera": inertial(0.2, "0 0.03 0", "0.1 0.2 0.3"),
        "l2": inertial(1.5, "0 0 0.2", "0.2 0 0.1", off=(0.0, 0.001, 0.0)),
        "l3": inertial(1.0, "0.02 0 0.05"),
        "l4": inertial(0.8, "0 0.05 0", "0 0 0.7"),
        "l5": inertial(0.4, "0 0 0.03"),
        "tool_link": inertial(0.3, "0 0 0.02"),
        "finger": inertial(0.1, "0 0.01 0.02"),
    }
    joints = [
        joint("sensor_fix", "fixed", "base", "pedestal_sensor", "0.2 0 0"),
        joint("mount_fix", "fixed", "base", "mount", "0 0 0.2", "0.1 0 0"),
        joint("j1", "revolute", "mount", "l1", "0 0 0.1"),
        joint("l1_fix", "fixed", "l1", "l1b", "0.1 0 0.3", "0 0.3 0.2"),
        joint("camera_fix", "fixed", "l1", "camera", "0 0.1 0.1", "0.5 0 0"),
        joint("j2", "revolute", "l1b", "l2", "0 0.05 0", axis="0 1 0"),
        joint("j3", "prismatic", "l2", "l3", "0 0 0.4", "0 -0.3 0", axis="0.6 0 0.8"),
        joint("j4", "revolute", "l3", "l4", "0.1 0 0", "1.2 0 0", axis="-1 0 0"),
        joint("j5", "revolute", "l4", "l5", "0 0.2 0", axis="0 0 -1"),
        joint("tool_fix", "fixed", "l5", "tool_link", "0 0 0.1", "0 0 0.785"),
        joint("finger_joint", "prismatic", "tool_link", "finger", "0 0 0.05", axis="0 1 0"),
    ]
    return write_urdf(tmp_path, links, joints)


def test_fixed_joint_merge_and_general_axes_agree_with_pinocchio(tmp_path, rng):
    path = merge_arm(tmp_path)
    model = D.load_robot(path, tip="tool_link")
    assert model.n == 5 and list(model.revolute) == [True, True, False, True, True]
    assert any("finger_joint" in note for note in model.notes)
    assert any("sensor_fix" in note for note in model.notes)
    compare_with_pinocchio(model, pinocchio_model(path, ("finger_joint",)), "tool_link", rng)
    # the merged masses: every link but the base, the world-fixed sensor and the mount
    assert sum(lk.mass for lk in model.links) == pytest.approx(
        2.0 + 0.7 + 0.2 + 1.5 + 1.0 + 0.8 + 0.4 + 0.3 + 0.1
    )


def test_merge_is_needed_to_agree(tmp_path, rng):
    """The same arm with the side camera's mass dropped from armgym's copy disagrees: the
    comparison above sees the merge."""
    path = merge_arm(tmp_path)
    text = path.read_text().replace(
        '<link name="camera">' + inertial(0.2, "0 0.03 0", "0.1 0.2 0.3"), '<link name="camera">'
    )
    light = tmp_path / "light.urdf"
    light.write_text(text)
    model = D.load_robot(light, tip="tool_link")
    with pytest.raises(AssertionError):
        compare_with_pinocchio(model, pinocchio_model(path, ("finger_joint",)), "tool_link", rng)


@pytest.mark.parametrize(
    "axis", [(0, 0, 1), (0, 0, -1), (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0.6, 0, 0.8), (1, 2, -2)]
)
def test_axis_frame_is_a_rotation_onto_the_axis(axis):
    a = np.asarray(axis, float)
    R = axis_frame(a)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-15)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(R[:, 2], a / np.linalg.norm(a), atol=1e-15)
    if axis == (0, 0, 1):
        np.testing.assert_array_equal(R, np.eye(3))


def test_frames_are_the_urdf_link_frames_for_z_axes():
    """The iiwa's axes are all +z: its model frames are its URDF link frames and the tool is I."""
    model = D.load_robot(DATA / "kuka_iiwa/model.urdf")
    np.testing.assert_array_equal(model.tool, np.eye(4))


def test_kuka_agrees_with_pybullet_from_its_own_file(rng):
    pb = pytest.importorskip("pybullet")
    model = D.load_robot(DATA / "kuka_iiwa/model.urdf").without_friction()
    client = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(
            str(DATA / "kuka_iiwa/model.urdf"),
            useFixedBase=True,
            flags=pb.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=client,
        )
        pb.setGravity(*model.gravity, physicsClientId=client)
        q, qd, qdd = random_state(model, rng, (4,))
        B, tau = D.inertia_matrix(model, q), D.inverse_dynamics(model, q, qd, qdd)
        T = D.forward_kinematics(model, q)
        for s in range(4):
            qs, qds, qdds = (x[s].tolist() for x in (q, qd, qdd))  # pybullet 3.2.7 wants lists
            close(B[s], np.array(pb.calculateMassMatrix(body, qs, physicsClientId=client)))
            close(tau[s], pb.calculateInverseDynamics(body, qs, qds, qdds, physicsClientId=client))
            for j, v in enumerate(qs):
                pb.resetJointState(body, j, v, physicsClientId=client)
            state = pb.getLinkState(body, 6, computeForwardKinematics=True, physicsClientId=client)
            # pybullet composes link poses through float32-rounded quaternions: 1e-6, not 1e-9
            close(T[s][:3, 3], state[4], rtol=1e-6)
            R = np.array(pb.getMatrixFromQuaternion(state[5])).reshape(3, 3)
            close(T[s][:3, :3], R, rtol=1e-6)
    finally:
        pb.disconnect(client)


def test_crosscheck_runs_on_an_imported_robot():
    pytest.importorskip("pybullet")
    from armgym.benchmarks.crosscheck import crosscheck

    rows = crosscheck(D.load_robot(DATA / "kuka_iiwa/model.urdf"), states=4, seed=1, steps=80)
    for r in rows:
        assert r.passed, r


@pytest.mark.parametrize("name", ROBOTS)
def test_library_robots_round_trip_through_urdf(name, tmp_path, rng):
    model = D.load_robot(name)
    path = tmp_path / f"{name}.urdf"
    path.write_text(D.to_urdf(model))
    back = D.load_robot(path).replace(gravity=model.gravity)  # URDF has no gravity
    ref = model.without_rotor_inertia()  # nor rotor spin inertia; rotor masses go into the links
    q, qd, qdd = random_state(model, rng, (6,))
    close(D.forward_kinematics(back, q), D.forward_kinematics(ref, q))
    close(D.geometric_jacobian(back, q), D.geometric_jacobian(ref, q))
    close(D.inertia_matrix(back, q), D.inertia_matrix(ref, q))
    close(D.inverse_dynamics(back, q, qd, qdd), D.inverse_dynamics(ref.without_friction(), q, qd, qdd))
    tau = D.inverse_dynamics(ref.without_friction(), q, qd, qdd)
    close(D.forward_dynamics(back, q, qd, tau), qdd, rtol=1e-7)  # B is ill-conditioned without rotors
    np.testing.assert_array_equal(back.position_limits, model.position_limits)
    np.testing.assert_array_equal(back.torque_limits, model.torque_limits)
    np.testing.assert_array_equal(back.velocity_limits, model.velocity_limits)
    np.testing.assert_array_equal(back.revolute, model.revolute)


def test_extras_add_rotors_friction_and_limits(tmp_path):
    path = DATA / "kuka_iiwa/model.urdf"
    extras = tmp_path / "extras.yaml"
    extras.write_text(
        textwrap.dedent(
            """
            lbr_iiwa_joint_1:
              motor: {inertia: 0.0002, gear_ratio: 100.0}
              friction: {viscous: 2.0, coulomb: 0.5}
              limits: {torque: 120.0}
            """
        )
    )
    plain, with_extras = D.load_robot(path), D.load_robot(path, extras=extras)
    q = np.linspace(-1, 1, 7)
    dB = D.inertia_matrix(with_extras, q) - D.inertia_matrix(plain, q)
    expected = np.zeros((7, 7))
    expected[0, 0] = 100.0**2 * 0.0002  # rotor 1 rides on the fixed base: only k_r^2 I_m on B_11
    np.testing.assert_allclose(dB, expected, atol=1e-12)
    assert with_extras.viscous[0] == 2.0 and with_extras.coulomb[0] == 0.5
    assert plain.viscous[0] == 0.5  # the URDF's <dynamics damping="0.5">
    assert with_extras.torque_limits[0] == 120.0 and plain.torque_limits[0] == 300.0
    assert with_extras.velocity_limits[0] == plain.velocity_limits[0] == 10.0
    assert not any("lbr_iiwa_joint_1'" in note and "rotor" in note for note in with_extras.notes[-1:])
    assert "lbr_iiwa_joint_1" in plain.notes[-1] and "lbr_iiwa_joint_1" not in with_extras.notes[-1]


def test_continuous_joints_have_no_position_limit(tmp_path):
    path = write_urdf(
        tmp_path,
        {"base": "", "l1": inertial(1.0, "0.1 0 0")},
        [joint("spin", "continuous", "base", "l1", extra='<limit effort="10" velocity="5"/>')],
    )
    model = D.load_robot(path)
    assert model.position_limits[0].tolist() == [-np.inf, np.inf]
    assert model.torque_limits[0] == 10.0


def error_cases(tmp_path: Path) -> dict[str, tuple[Path, dict, str]]:
    """name -> (URDF, load_robot kwargs, text the error must contain)."""
    good = {"base": "", "l1": inertial(1.0), "l2": inertial(1.0)}
    j1 = joint("j1", "revolute", "base", "l1")
    cases = {
        "floating": (
            [joint("free", "floating", "base", "l1"), joint("j2", "revolute", "l1", "l2")],
            good,
            {},
            "free",
        ),
        "planar": (
            [joint("slide", "planar", "base", "l1"), joint("j2", "revolute", "l1", "l2")],
            good,
            {},
            "slide",
        ),
        "mimic": ([j1, joint("j2", "revolute", "l1", "l2", extra='<mimic joint="j1"/>')], good, {}, "j2"),
        "no inertial": ([j1, joint("j2", "revolute", "l1", "l2")], {**good, "l2": ""}, {}, "'l2'"),
        "negative inertia": (
            [j1, joint("j2", "revolute", "l1", "l2")],
            {**good, "l2": inertial(1.0, diag=(0.01, -0.02, 0.01))},
            {},
            "'l2'",
        ),
        "triangle": (
            [j1, joint("j2", "revolute", "l1", "l2")],
            {**good, "l2": inertial(1.0, diag=(0.01, 0.01, 0.05))},
            {},
            "'l2'",
        ),
        "negative mass": (
            [j1, joint("j2", "revolute", "l1", "l2")],
            {**good, "l2": inertial(-1.0)},
            {},
            "'l2'",
        ),
        "disconnected": ([j1], {**good, "l2": inertial(1.0)}, {}, "l2"),
        "several leaves": (
            [j1, joint("j2", "revolute", "base", "l2")],
            good,
            {},
            "['l1', 'l2']",
        ),
        "unknown tip": ([j1, joint("j2", "revolute", "l1", "l2")], good, {"tip": "hand"}, "'hand'"),
        "branch before tip": (
            [j1, joint("j2", "revolute", "l1", "l2"), joint("side", "revolute", "l1", "l3")],
            {**good, "l3": inertial(1.0)},
            {"tip": "l2"},
            "side",
        ),
        "no effort": (
            [j1, joint("j2", "continuous", "l1", "l2", extra='<limit velocity="2"/>')],
            good,
            {},
            "j2",
        ),
        "extras unknown joint": (
            [j1, joint("j2", "revolute", "l1", "l2")],
            good,
            {"extras": {"j9": {}}},
            "j9",
        ),
        "extras bad field": (
            [j1, joint("j2", "revolute", "l1", "l2")],
            good,
            {"extras": {"j2": {"motor": {"gear_ratio": -1.0}}}},
            "motor.gear_ratio",
        ),
        "no moving joint": (
            [joint("weld", "fixed", "base", "l1")],
            {"base": "", "l1": inertial(1.0)},
            {},
            "no moving",
        ),
    }
    out = {}
    for k, (joints, links, kwargs, text) in cases.items():
        out[k] = (write_urdf(tmp_path, links, joints, name=k.replace(" ", "_")), kwargs, text)
    return out


def test_every_error_names_its_joint_or_link(tmp_path):
    for name, (path, kwargs, text) in error_cases(tmp_path).items():
        with pytest.raises(URDFError) as err:
            D.load_robot(path, **kwargs)
        assert text in str(err.value), (name, str(err.value))


def test_the_cases_are_good_once_fixed(tmp_path):
    """The error cases' base arm loads: the errors come from what each case breaks."""
    links = {"base": "", "l1": inertial(1.0), "l2": inertial(1.0)}
    path = write_urdf(
        tmp_path, links, [joint("j1", "revolute", "base", "l1"), joint("j2", "revolute", "l1", "l2")]
    )
    assert D.load_robot(path).n == 2
    model = D.load_robot(DATA / "xarm/xarm6_robot.urdf", check_inertia=False)
    assert any("link2" in note and "triangle" in note for note in model.notes)
    with pytest.raises(URDFError, match="link2"):
        D.load_robot(DATA / "xarm/xarm6_robot.urdf")


def test_urdf_keywords_are_refused_for_yaml_robots():
    with pytest.raises(ValueError, match="URDF"):
        D.load_robot("puma560", tip="link6")


def test_numerical_ik_and_clik_on_an_imported_robot(rng):
    model = D.load_robot(DATA / "kuka_iiwa/model.urdf")
    q_goal = random_state(model, rng)[0]
    T_goal = D.forward_kinematics(model, q_goal)
    sol = D.numerical_ik(model, T_goal)
    assert sol.success
    np.testing.assert_allclose(D.forward_kinematics(model, sol.q), T_goal, atol=1e-7)
    q0 = q_goal + 0.2
    res = D.clik(model, q0, lambda t: (T_goal[:3, 3], T_goal[:3, :3]), duration=3.0)
    assert res.converged
    np.testing.assert_allclose(D.forward_kinematics(model, res.q[-1])[:3, 3], T_goal[:3, 3], atol=1e-4)


@pytest.mark.parametrize("env_id", ["armgym/Reach-v0", "armgym/Track-v0"])
def test_envs_take_an_imported_robot_and_pass_the_checkers(env_id):
    import warnings

    import gymnasium as gym
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    import armgym.envs  # noqa: F401

    panda = D.load_robot(DATA / "franka_panda/panda.urdf", tip="panda_hand")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # the iiwa's joint damping against its light wrist needs a shorter step (the env says so)
        with pytest.raises(ValueError, match=r"sim_dt < 0\.00178"):
            gym.make(env_id, robot=str(DATA / "kuka_iiwa/model.urdf"))
        kuka = {"robot": str(DATA / "kuka_iiwa/model.urdf"), "sim_dt": 0.001, "frame_skip": 20}
        for kwargs in (kuka, {"robot": panda}):
            env = gym.make(env_id, **kwargs)
            check_env(env.unwrapped)
            sb3_check_env(gym.make(env_id, **kwargs).unwrapped, warn=True)
            obs, _ = env.reset(seed=0)
            for _ in range(20):
                obs, reward, *_ = env.step(env.action_space.sample())
                assert env.observation_space.contains(obs) and np.isfinite(reward)


def dh_params(model: D.RobotModel) -> np.ndarray:
    return np.array([[lk.a, lk.alpha, lk.d, lk.theta] for lk in model.links])


@pytest.mark.parametrize("name", [*ROBOTS, *THIRD_PARTY])
def test_to_dh_keeps_kinematics_and_dynamics(name, rng):
    if name in THIRD_PARTY:
        file, tip, _, check = THIRD_PARTY[name]
        model = D.load_robot(DATA / file, tip=tip, check_inertia=check)
    else:
        model = D.load_robot(name)
    dh = D.to_dh(model)
    assert dh.convention == "standard"
    np.testing.assert_allclose(dh.base, model.base, atol=1e-12)  # every arm here has joint 1 on z0
    q, qd, qdd = random_state(model, rng, (6,))
    close(D.forward_kinematics(dh, q), D.forward_kinematics(model, q))
    close(D.geometric_jacobian(dh, q), D.geometric_jacobian(model, q))
    close(D.inertia_matrix(dh, q), D.inertia_matrix(model, q))
    close(D.inverse_dynamics(dh, q, qd, qdd), D.inverse_dynamics(model, q, qd, qdd))
    close(D.gravity_torque(dh, q), D.gravity_torque(model, q))


TEXTBOOK_DH = [
    r
    for r in ROBOTS
    if D.load_robot(r).convention == "standard" and all(lk.a >= 0 for lk in D.load_robot(r).links)
]


@pytest.mark.parametrize("name", TEXTBOOK_DH)
def test_to_dh_recovers_the_library_parameters_from_a_urdf(name, tmp_path):
    """Through URDF (which keeps no DH) and back, the textbook's rules give the file's a, alpha, d,
    theta: so the closed-form inverse kinematics apply to an imported arm of that structure. (to_dh
    takes a_i >= 0, x_i pointing from axis i to axis i+1; the UR5e's table, with UR's negative a2
    and a3, is the same arm with x_2 and x_3 reversed.)"""
    model = D.load_robot(name)
    path = tmp_path / f"{name}.urdf"
    path.write_text(D.to_urdf(model))
    dh = D.to_dh(D.load_robot(path))
    np.testing.assert_allclose(dh_params(dh), dh_params(model), atol=1e-12)
    np.testing.assert_allclose(dh.tool, model.tool, atol=1e-12)


def test_closed_form_ik_applies_to_an_imported_puma(tmp_path):
    model = D.load_robot("puma560")
    path = tmp_path / "puma.urdf"
    path.write_text(D.to_urdf(model))
    dh = D.to_dh(D.load_robot(path))
    q = np.array([0.3, 0.5, -0.7, 0.2, 0.4, 0.1])
    T = D.forward_kinematics(model, q)
    solutions, valid = D.ik_decoupled(dh, T)
    assert valid.any()
    for s in solutions[valid]:
        close(D.forward_kinematics(dh, s), T)


def test_kuka_dh_offsets_are_the_sums_of_its_urdf_origins():
    """The iiwa's DH d1, d3, d5 (0.36, 0.42, 0.4 m in KUKA's data sheet) from the URDF's origins."""
    dh = D.to_dh(D.load_robot(DATA / "kuka_iiwa/model.urdf"))
    d = [lk.d for lk in dh.links]
    np.testing.assert_allclose(
        [d[0], d[2], d[4]], [0.1575 + 0.2025, 0.2045 + 0.2155, 0.1845 + 0.2155], atol=1e-12
    )
    np.testing.assert_allclose([lk.a for lk in dh.links], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.abs([lk.alpha for lk in dh.links][:6]), np.pi / 2, atol=1e-9)


def test_to_dh_refuses_a_tilted_first_axis_only_when_the_base_is_kept(tmp_path, rng):
    model = D.load_robot(merge_arm(tmp_path), tip="tool_link")  # its mount tilts joint 1 by 0.1 rad
    with pytest.raises(D.NotDHError, match="joint 1"):
        D.to_dh(model, keep_base=True)
    dh = D.to_dh(model)
    assert not np.allclose(dh.base, model.base)
    q, qd, qdd = random_state(model, rng, (4,))
    close(D.forward_kinematics(dh, q), D.forward_kinematics(model, q))
    close(D.inverse_dynamics(dh, q, qd, qdd), D.inverse_dynamics(model, q, qd, qdd))


def test_library_iiwa14_is_the_pybullet_urdf_in_dh(rng):
    """configs/robots/iiwa14.yaml came from to_dh of pybullet_data's iiwa (rounded to 1e-10 m and
    to exact right angles) with the file's chosen rotors; its dynamics are that URDF's with the
    same rotors given as extras, its tool 0.045 m beyond link 7."""
    lib = D.load_robot("iiwa14")
    rotors = {f"lbr_iiwa_joint_{j}": {"motor": {"inertia": 1e-5, "gear_ratio": 100.0}} for j in range(1, 8)}
    urdf = D.load_robot(DATA / "kuka_iiwa/model.urdf", extras=rotors).without_friction()
    flange = np.eye(4)
    flange[2, 3] = 0.045
    q, qd, qdd = random_state(lib, rng, (6,))
    close(D.forward_kinematics(lib, q), D.forward_kinematics(urdf, q) @ flange, rtol=1e-9)
    close(D.inertia_matrix(lib, q), D.inertia_matrix(urdf, q), rtol=1e-9)
    close(D.inverse_dynamics(lib, q, qd, qdd), D.inverse_dynamics(urdf, q, qd, qdd), rtol=1e-9)


def test_library_ur5e_zero_pose_is_its_dh_table():
    """At q = 0 the UR5e's standard DH chain puts the tool at (a2 + a3, -(d4 + d6), d1 - d5)."""
    m = D.load_robot("ur5e")
    a = [lk.a for lk in m.links]
    d = [lk.d for lk in m.links]
    expected = [a[1] + a[2], -(d[3] + d[5]), d[0] - d[4]]
    np.testing.assert_allclose(D.forward_kinematics(m, np.zeros(6))[:3, 3], expected, atol=1e-15)
    assert (a[1], a[2], d[0], d[3], d[4], d[5]) == (-0.425, -0.3922, 0.1625, 0.1333, 0.0997, 0.0996)


def test_regressor_holds_on_an_imported_robot(tmp_path, rng):
    """tau = Y(q, qd, qdd) pi on the general-form model, friction and rotors from extras included."""
    extras = {
        "j1": {"motor": {"inertia": 3e-4, "gear_ratio": 50.0, "mass": 0.4}},
        "j2": {"friction": {"viscous": 0.3}},
    }
    model = D.load_robot(merge_arm(tmp_path), tip="tool_link", extras=extras)
    q, qd, qdd = random_state(model, rng, (5,))
    Y = D.regressor(model, q, qd, qdd)
    close(Y @ D.dynamic_parameters(model), D.inverse_dynamics(model, q, qd, qdd))


@pytest.mark.parametrize("convention", ["standard", "modified"])
@pytest.mark.parametrize("seed", range(4))
def test_general_kernel_path_equals_the_dh_paths_on_random_arms(convention, seed, tmp_path):
    """The general link transform (URDF joints) against standard and modified DH: the same random
    arm exported and imported, rotors and friction restored from extras, gives the same FK,
    Jacobian, B, inverse dynamics with a wrench, forward dynamics with a wrench, Euler and RK4
    steps, and the simulation kernel against a contact plane (torque and PD control), to
    round-off."""
    rng = np.random.default_rng(seed)
    model = random_arm(rng, convention)
    path = tmp_path / "arm.urdf"
    path.write_text(D.to_urdf(model))
    extras = {
        f"joint{i + 1}": {
            "motor": {"inertia": lk.motor_inertia, "gear_ratio": lk.gear_ratio},
            "friction": {"viscous": lk.viscous, "coulomb": lk.coulomb},
        }
        for i, lk in enumerate(model.links)
    }
    general = D.load_robot(path, extras=extras).replace(gravity=model.gravity)
    assert general.convention == "general"
    q, qd, qdd = random_state(model, rng, (8,))
    h = rng.normal(size=(8, 6))
    close(D.forward_kinematics(general, q), D.forward_kinematics(model, q))
    close(D.geometric_jacobian(general, q), D.geometric_jacobian(model, q))
    close(D.inertia_matrix(general, q), D.inertia_matrix(model, q))
    tau = D.inverse_dynamics(model, q, qd, qdd, h)
    close(D.inverse_dynamics(general, q, qd, qdd, h), tau)
    close(D.forward_dynamics(general, q, qd, tau, h), qdd, rtol=1e-8)
    for method in ("semi_implicit_euler", "rk4"):
        a = D.step(general, q, qd, tau, 1e-3, method=method)
        b = D.step(model, q, qd, tau, 1e-3, method=method)
        close(a.q, b.q)
        close(a.qd, b.qd, rtol=1e-8)
    # the simulation kernel with the contact plane on: a plane 3 cm into each tool, torque and PD
    # position control, both integrators; same states, same contact wrenches
    from armgym.dynamics.simulator import Simulator

    normals = rng.normal(size=(8, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    tips = D.forward_kinematics(model, q)[:, :3, 3]
    for method in ("semi_implicit_euler", "rk4"):
        for control, u in (("torque", tau), ("position", q + 0.1)):
            out = []
            for m in (general, model):
                sim = Simulator(m, 8, 1e-3, substeps=2, integrator=method, control=control, kp=50.0, kd=5.0)
                sim.q[:], sim.qd[:] = q, 0.1 * qd  # slow enough to stay in contact over the step
                for i in range(8):
                    sim.set_surface(i, normals[i], tips[i] + 0.03 * normals[i], 2e3, 20.0, 0.3)
                assert sim.step(np.ascontiguousarray(u))
                out.append((sim.q.copy(), sim.qd.copy(), sim.wrench.copy()))
            assert (np.abs(out[1][2]).sum(axis=1) > 0).sum() >= 6  # most tools still touch the plane
            for x, y in zip(*out, strict=True):
                close(x, y, rtol=1e-8)
