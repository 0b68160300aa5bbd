"""Gymnasium contract of every env id on every library robot, and the env semantics."""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import armgym.envs  # noqa: F401  (registers the ids)
from armgym.dynamics import library_robots
from armgym.envs import ENV_IDS

IDS = sorted(ENV_IDS)


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("robot", library_robots())
def test_gymnasium_check_env_without_warnings(env_id, robot):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id, robot=robot)
        check_env(env.unwrapped)
        obs, _ = env.reset(seed=3)
        env.action_space.seed(3)
        for _ in range(30):
            obs, r, te, tr, info = env.step(env.action_space.sample() * 1.5)
            assert env.observation_space.contains(obs)
            assert np.isfinite(r)
            if te or tr:
                obs, _ = env.reset()


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("robot", library_robots())
def test_sb3_check_env(env_id, robot):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(gym.make(env_id, robot=robot).unwrapped, warn=True)


@pytest.mark.parametrize("env_id", IDS)
def test_reward_is_the_sum_of_its_terms(env_id):
    env = gym.make(env_id, robot="puma560")
    env.reset(seed=0)
    for _ in range(20):
        _, r, _, _, info = env.step(env.action_space.sample())
        terms = [v for k, v in info.items() if k.startswith("reward_")]
        assert len(terms) >= 2
        assert r == pytest.approx(sum(terms), abs=1e-12)


def test_sparse_reward():
    env = gym.make("armgym/Reach-v0", reward_type="sparse")
    env.reset(seed=0)
    _, r, _, _, info = env.step(np.zeros(2, np.float32))
    assert r in (-1.0, 0.0) and (r == 0.0) == info["is_success"]
    assert set(k for k in info if k.startswith("reward_")) == {"reward_sparse"}


@pytest.mark.parametrize("env_id", IDS)
def test_seeded_runs_are_bitwise_reproducible(env_id):
    def run():
        env = gym.make(env_id, robot="stanford", disturbance_std=(1.0, 0.1), randomize={"mass": 0.2})
        obs, _ = env.reset(seed=42)
        out = [obs]
        rng = np.random.default_rng(0)
        for _ in range(60):
            obs, r, te, tr, _ = env.step(rng.uniform(-1, 1, 6).astype(np.float32))
            out.append(np.append(obs, r))
        return np.concatenate(out)

    np.testing.assert_array_equal(run(), run())


def test_truncation_at_the_time_limit():
    env = gym.make("armgym/Reach-v0", max_episode_steps=7)
    env.reset(seed=0)
    flags = [env.step(np.zeros(2, np.float32))[3] for _ in range(7)]
    assert flags == [False] * 6 + [True]


def test_reset_options_give_exact_starts():
    env = gym.make("armgym/Reach-v0", robot="puma560").unwrapped
    q0 = np.array([0.1, -0.2, 0.3, 0.0, 0.5, 0.2])
    obs, _ = env.reset(seed=0, options={"q0": q0, "goal": [0.3, 0.2, 0.4]})
    np.testing.assert_array_equal(env.task.physics.q[0], q0)
    np.testing.assert_allclose(obs[-3:] + obs[-6:-3], [0.3, 0.2, 0.4], atol=1e-6)
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"q_start": q0})
    with pytest.raises(ValueError, match="'q0' must have shape"):
        env.reset(options={"q0": q0[:3]})


@pytest.mark.parametrize("robot", ["two_link_planar", "stanford", "panda"])
def test_a_reset_draws_the_start_then_the_goal_from_the_envs_generator(robot):
    """Reach's reset, by hand: from the env's seeded generator, n numbers give the start q and the
    next n the goal's joint positions (both uniform inside the capped limits), and the goal is
    their tool position; the reset without options draws them in one call."""
    from gymnasium.utils import seeding

    from armgym.dynamics import forward_kinematics, load_robot

    env = gym.make("armgym/Reach-v0", robot=robot).unwrapped
    ph, m = env.task.physics, load_robot(robot)
    for seed in (0, 7):
        env.reset(seed=seed)
        unit = seeding.np_random(seed)[0].random(2 * m.n)
        span = ph.q_high - ph.q_low
        np.testing.assert_array_equal(env.task.physics.q[0], ph.q_low + span * unit[: m.n])
        np.testing.assert_array_equal(env.task.physics.qd[0], 0.0)
        goal = forward_kinematics(m, ph.q_low + span * unit[m.n :])[:3, 3]
        np.testing.assert_allclose(env.task.goal_pos[0], goal, rtol=0, atol=1e-13)


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("num_envs", [1, 70])
@pytest.mark.parametrize("robot", ["two_link_planar", "stanford"])
def test_resets_with_and_without_options_draw_the_same_numbers(env_id, num_envs, robot):
    """A reset whose options name the defaults (qd0 = 0) takes the per-env path, one without
    options draws each env's start and first task numbers in one call: the same starts, tasks
    and observations, at a reset and at every automatic reset after it."""
    runs = []
    for with_options in (False, True):
        venv = gym.make_vec(
            env_id,
            num_envs=num_envs,
            vectorization_mode="vector_entry_point",
            robot=robot,
            randomize={"mass": 0.2},
            max_episode_steps=5,
        )
        obs, _ = venv.reset(seed=3, options={"qd0": np.zeros(venv.task.n)} if with_options else None)
        out = [obs, venv.task.physics.q.copy()]
        rng = np.random.default_rng(0)
        for _ in range(11):  # two automatic resets, without options
            obs = venv.step(rng.uniform(-1, 1, (num_envs, venv.task.n)))[0]
            out += [obs, venv.task.reference()[0]]
        runs.append(out)
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a, b)


def test_bad_actions_raise_and_out_of_bounds_saturate():
    env = gym.make("armgym/Reach-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN or inf"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))
    _, _, _, _, info = env.step(np.array([3.0, -0.5]))
    assert info["saturated"] == 1
    env2 = gym.make("armgym/Reach-v0").unwrapped
    env2.reset(seed=0)
    a = env.task.physics.q.copy()
    env.reset(seed=1)
    env2.reset(seed=1)
    o1 = env.step(np.array([5.0, -7.0]))[0]
    o2 = env2.step(np.array([1.0, -1.0]))[0]
    np.testing.assert_array_equal(o1, o2)  # saturation = the bound
    assert a.shape == (1, 2)


@pytest.mark.parametrize("control", ["torque", "position", "position_increment", "velocity"])
def test_control_modes_run(control):
    env = gym.make("armgym/Reach-v0", robot="puma560", control=control)
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(50):
        obs, r, te, tr, info = env.step(env.action_space.sample())
        assert not info["numerical_error"]


def test_position_control_settles_where_pd_balances_gravity():
    """PD without gravity compensation: at rest K_P (q* - q) = g(q), the textbook's steady state."""
    from armgym.dynamics import gravity_torque

    env = gym.make(
        "armgym/Reach-v0", robot="two_link_planar", control="position", max_episode_steps=400
    ).unwrapped
    env.reset(seed=0, options={"q0": [0.0, 0.0]})
    a = np.array([0.2, -0.3])
    for _ in range(300):
        env.step(a)
    ph = env.task.physics
    q, target = ph.q[0], ph.command(a[None])[0]
    np.testing.assert_allclose(ph.qd[0], 0.0, atol=1e-6)
    np.testing.assert_allclose(ph.sim.gains[0] * (target - q), gravity_torque(ph.model, q), rtol=1e-6)
    assert np.abs(target - q).max() > 0.01  # the gravity offset is really there


@pytest.mark.parametrize("control", ["position", "velocity"])
def test_gravity_compensation_holds_the_commanded_pose(control):
    """With g(q) added to the PD law the arm comes to rest at the position target itself (no
    gravity offset), and a zero velocity command holds a pose at rest exactly."""
    env = gym.make(
        "armgym/Reach-v0",
        robot="two_link_planar",
        control=control,
        gravity_compensation=True,
        max_episode_steps=400,
    ).unwrapped
    env.reset(seed=0, options={"q0": [0.3, -0.4]})
    ph = env.task.physics
    if control == "velocity":
        q0 = ph.q[0].copy()
        for _ in range(100):
            env.step(np.zeros(2))
        np.testing.assert_allclose(ph.q[0], q0, rtol=0, atol=1e-12)
        np.testing.assert_allclose(ph.qd[0], 0.0, atol=1e-12)
        return
    a = np.array([0.2, -0.3])
    target = 0.5 * (ph.q_low + ph.q_high) + a * 0.5 * (ph.q_high - ph.q_low)
    for _ in range(300):
        env.step(a)
    np.testing.assert_allclose(ph.q[0], target, rtol=0, atol=1e-6)
    np.testing.assert_allclose(ph.qd[0], 0.0, atol=1e-6)


@pytest.mark.parametrize("control", ["position", "position_increment", "velocity"])
@pytest.mark.parametrize("robot", ["puma560", "panda"])
def test_gravity_compensation_is_the_pd_law_plus_gravity_at_the_step_start(robot, control):
    """One env step (one integration step) with the compensation equals a torque-controlled step
    of sat(K_P (q* - q) - K_D qd + g(q)) (velocity: sat(K_D (qd* - qd) + g(q))) from the same
    state, computed here from the model's gravity, the env's gains and its torque limits."""
    from armgym.dynamics import gravity_torque

    kw = {"robot": robot, "frame_skip": 1}
    pd = gym.make("armgym/Reach-v0", control=control, gravity_compensation=True, **kw).unwrapped
    tq = gym.make("armgym/Reach-v0", control="torque", **kw).unwrapped
    ph = pd.task.physics
    rng = np.random.default_rng(3)
    for _ in range(5):
        q0 = rng.uniform(ph.q_low, ph.q_high)
        qd0 = rng.uniform(-0.5, 0.5, ph.n) * ph.qd_max
        a = rng.uniform(-1, 1, ph.n)
        options = {"q0": q0, "qd0": qd0}
        pd.reset(seed=0, options=options)
        tq.reset(seed=0, options=options)
        kp, kd, _ = ph.sim.gains
        g = gravity_torque(ph.model, q0)
        if control == "position":
            q_star = 0.5 * (ph.q_low + ph.q_high) + a * 0.5 * (ph.q_high - ph.q_low)
            tau = kp * (q_star - q0) - kd * qd0 + g
        elif control == "position_increment":  # the target starts at q0 and moves by a qd_max dt
            q_star = np.clip(q0 + a * ph.qd_max * pd.dt, ph.q_low, ph.q_high)
            tau = kp * (q_star - q0) - kd * qd0 + g
        else:
            tau = kd * (a * ph.qd_max - qd0) + g
        tau = np.clip(tau, -ph.tau_max, ph.tau_max)
        pd.step(a)
        tq.step(tau / ph.tau_max)
        np.testing.assert_allclose(ph.q[0], tq.task.physics.q[0], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(ph.qd[0], tq.task.physics.qd[0], rtol=1e-9, atol=1e-9)


def test_gravity_compensation_arguments_are_checked():
    with pytest.raises(
        ValueError,
        match=r"gravity_compensation applies to control='position', 'position_increment' or 'vel",
    ):
        gym.make("armgym/Reach-v0", gravity_compensation=True)
    with pytest.raises(ValueError, match=r"gravity_compensation needs every kp > 0.*kp=\[0.0, 50.0\]"):
        gym.make("armgym/Reach-v0", control="position", kp=[0.0, 50.0], gravity_compensation=True)
    with pytest.raises(TypeError, match="gravity_compensation must be True or False, got 'yes'"):
        gym.make("armgym/Reach-v0", control="position", gravity_compensation="yes")


@pytest.mark.parametrize("control", ["position", "velocity"])
def test_pd_bandwidth_sets_the_default_gains_from_the_mid_range_inertia(control):
    """K_P = B_jj w^2 and K_D = 2 B_jj w (velocity: K_D = 2 B_jj w), B_jj the diagonal of B at the
    middle of the joint ranges; the default w is 10 rad/s; kp or kd given override their half."""
    from armgym.dynamics import inertia_matrix
    from armgym.envs.physics import PD_BANDWIDTH, ArmPhysics

    for w in (PD_BANDWIDTH, 27.0):
        ph = ArmPhysics("puma560", control=control, pd_bandwidth=w)
        B = np.diag(inertia_matrix(ph.model, 0.5 * (ph.q_low + ph.q_high)))
        kp, kd, _ = ph.sim.gains
        np.testing.assert_allclose(kd, 2 * B * w, rtol=1e-14)
        if control == "position":
            np.testing.assert_allclose(kp, B * w * w, rtol=1e-14)
    assert ArmPhysics("puma560", control=control).pd_bandwidth == 10.0
    kp, kd, _ = ArmPhysics("puma560", control=control, pd_bandwidth=27.0, kd=[5.0] * 6).sim.gains
    np.testing.assert_array_equal(kd, 5.0)


@pytest.mark.parametrize("w", [10.0, 20.0])
def test_position_control_stops_within_the_coulomb_dead_band_of_its_gains(w):
    """With gravity compensated, a joint at rest stays put while |K_P (q* - q)| <= F_c: the PUMA
    commanded to random targets comes to rest (or creeps) with every joint within F_c / K_P of its
    target, and some joint close to that bound (friction, not the transient, is what is left)."""
    env = gym.make(
        "armgym/Reach-v0",
        robot="puma560",
        control="position",
        gravity_compensation=True,
        pd_bandwidth=w,
        max_episode_steps=1000,
    ).unwrapped
    ph = env.task.physics
    kp = ph.sim.gains[0]
    band = ph.model.coulomb / kp
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(4):
        env.reset(seed=0)
        a = rng.uniform(-0.8, 0.8, ph.n)
        target = 0.5 * (ph.q_low + ph.q_high) + a * 0.5 * (ph.q_high - ph.q_low)
        for _ in range(300):
            env.step(a)
        # a joint stopped beyond the band (the others' motion pushed it there) slides back with a
        # net torque that vanishes at the band's edge, where it sticks and slips by turns: after
        # 6 s the joints stand or chatter there (below 1e-2 rad/s), within 1 % of the band
        np.testing.assert_allclose(ph.qd[0], 0.0, atol=1e-2)
        assert np.all(np.abs(target - ph.q[0]) <= 1.01 * band), (np.abs(target - ph.q[0]), band)
        worst = max(worst, float(np.max(np.abs(target - ph.q[0]) / band)))
    assert worst > 0.5


def test_position_increment_moves_its_target_by_the_action_inside_the_limits():
    """``position_increment``: a reset sets q* to the start q; each step moves it by
    a * qd_max * dt, clipped to the joint limits; the observation's ``target_offset`` is q* - q
    (revolute joints wrapped to [-pi, pi)), every step checked against those formulas."""
    env = gym.make("armgym/Reach-v0", robot="stanford", control="position_increment").unwrapped
    ph = env.task.physics
    rng = np.random.default_rng(1)
    q0 = rng.uniform(ph.q_low, ph.q_high)
    obs, _ = env.reset(seed=0, options={"q0": q0})
    offset = env.task.observation_slices()["target_offset"]
    np.testing.assert_array_equal(ph.target[0], q0)
    np.testing.assert_array_equal(obs[offset], 0.0)
    expected = q0.copy()
    for k in range(190):  # the last 170 steps push every target into its upper limit
        a = rng.uniform(-1, 1, ph.n) if k < 20 else np.ones(ph.n)
        obs, *_ = env.step(a)
        expected = np.minimum(np.maximum(expected + a * ph.qd_max * env.dt, ph.q_low), ph.q_high)
        np.testing.assert_allclose(ph.target[0], expected, rtol=0, atol=1e-12)
        d = expected - ph.q[0]
        d = np.where(ph.model.revolute, np.angle(np.exp(1j * d)), d)
        np.testing.assert_allclose(obs[offset], d.astype(np.float32), rtol=1e-6, atol=1e-6)
    np.testing.assert_array_equal(ph.target[0], ph.q_high)
    ph.q[0, 0] = ph.target[0, 0] - 4.0  # a revolute offset past pi is wrapped into the bounds
    ph.observe()
    k = env.task.observation_slices()["target_offset"].start
    assert ph.features[0, k] == pytest.approx(4.0 - 2 * np.pi, abs=1e-12)


def test_position_increment_with_gravity_compensated_holds_its_pose_at_a_zero_action():
    """A zero action keeps q* = q0: with the gravity compensated the arm stays at rest exactly."""
    env = gym.make(
        "armgym/Reach-v0", robot="puma560", control="position_increment", gravity_compensation=True
    ).unwrapped
    q0 = np.array([0.3, -0.4, 0.5, 0.1, -0.2, 0.3])
    env.reset(seed=0, options={"q0": q0})
    for _ in range(100):
        env.step(np.zeros(6))
    np.testing.assert_allclose(env.task.physics.q[0], q0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(env.task.physics.qd[0], 0.0, atol=1e-12)


def test_pd_bandwidth_is_checked():
    with pytest.raises(
        ValueError,
        match=r"pd_bandwidth sets the PD gains of control='position', 'position_increment' or",
    ):
        gym.make("armgym/Reach-v0", pd_bandwidth=20.0)
    for bad in (0.0, -3.0, float("nan")):
        with pytest.raises(ValueError, match="pd_bandwidth"):
            gym.make("armgym/Reach-v0", control="position", pd_bandwidth=bad)


def test_pickle_round_trip():
    env = gym.make("armgym/Track-v0", robot="panda")
    env.reset(seed=5)
    env.step(env.action_space.sample())
    clone = pickle.loads(pickle.dumps(env))
    a = env.action_space.sample()
    np.testing.assert_array_equal(env.step(a)[0], clone.step(a)[0])


def test_numerical_failure_ends_the_episode_with_finite_outputs():
    """An unstable PD gain with a huge step (saturated torques pump energy in every step) until the
    state passes the blow-up bound: the episode ends, outputs stay finite and inside the space."""
    env = gym.make(
        "armgym/Reach-v0",
        robot="spherical_wrist",
        sim_dt=0.5,
        frame_skip=4,
        control="position",
        kp=[1e6] * 3,
        kd=[0.0] * 3,
    )
    env.reset(seed=0)
    for _ in range(200):
        obs, r, te, tr, info = env.step(np.zeros(3, np.float32))  # deterministic: fails at step 10
        assert np.all(np.isfinite(obs)) and np.isfinite(r)
        assert env.observation_space.contains(obs)
        if te:
            assert info["numerical_error"] and r == 0.0
            break
    else:
        pytest.fail("an unstable gain and step never produced a numerical error")


def test_rgb_array_frames_change_when_the_arm_moves():
    env = gym.make("armgym/Reach-v0", robot="puma560", render_mode="rgb_array")
    env.reset(seed=0)
    f0 = env.render()
    assert f0.shape == (256, 256, 3) and f0.dtype == np.uint8
    for _ in range(10):
        env.step(np.ones(6, np.float32))
    f1 = env.render()
    assert np.abs(f0.astype(int) - f1).sum() > 1000


def test_env_dt_is_sim_dt_times_frame_skip():
    env = gym.make("armgym/Reach-v0", sim_dt=0.001, frame_skip=7)
    assert env.unwrapped.dt == pytest.approx(0.007)


def test_registration_entry_points():
    for env_id in IDS:
        spec = gym.spec(env_id)
        assert isinstance(spec.entry_point, str) and isinstance(spec.vector_entry_point, str)
        env = gym.make(f"armgym.envs:{env_id}")
        assert env.unwrapped.__class__.__name__.endswith("Env")


def test_bad_constructor_arguments():
    with pytest.raises(ValueError, match="control"):
        gym.make("armgym/Reach-v0", control="force")
    with pytest.raises(ValueError, match="sim_dt"):
        gym.make("armgym/Reach-v0", sim_dt=-1.0)
    with pytest.raises(ValueError, match="reward term"):
        gym.make("armgym/Reach-v0", reward_weights={"speed": 1.0})
    with pytest.raises(ValueError, match="randomize"):
        gym.make("armgym/Reach-v0", randomize={"colour": 0.1})
    with pytest.raises(FileNotFoundError):
        gym.make("armgym/Reach-v0", robot="r2d2")


def test_contact_statics_and_spring_law():
    """Pressing on the surface at rest: tau = g + J^T h holds the arm still and f_n = k delta."""
    from armgym.dynamics import contact_torque, forward_kinematics, gravity_torque

    k, delta = 5000.0, 2e-3
    env = gym.make("armgym/Contact-v0", robot="puma560", stiffness=k).unwrapped
    m = env.model
    q0 = np.array([0.2, -0.5, 0.3, 0.0, 0.4, 0.0])
    p0 = forward_kinematics(m, q0)[:3, 3]
    n = np.array([0.0, 0.0, 1.0])
    env.reset(seed=0, options={"q0": q0, "surface": np.concatenate([n, p0 + delta * n])})
    h = np.concatenate([-k * delta * n, np.zeros(3)])  # what the tool exerts on the surface
    tau = gravity_torque(m, q0) + contact_torque(m, q0, h)
    for _ in range(5):
        _, _, _, _, info = env.step(tau / m.torque_limits)
    ph = env.task.physics
    np.testing.assert_allclose(ph.q[0], q0, atol=1e-9)
    np.testing.assert_allclose(ph.qd[0], 0.0, atol=1e-9)
    assert info["normal_force"] == pytest.approx(k * delta, rel=1e-6)
    np.testing.assert_allclose(ph.wrench[0], h, atol=1e-6)


@pytest.mark.parametrize("above", [-2e-3, 0.0, 1e-2])
def test_contact_approach_term_is_the_height_in_desired_depths(above):
    """Held at rest at a height ``above`` over the surface (negative: pressed into it), the
    approach term is -w_a max(0, height) k / f_d and the force term -w_f |f_n - f_d| / f_d."""
    from armgym.dynamics import contact_torque, forward_kinematics, gravity_torque

    k, f_d, w = 5000.0, 20.0, 0.7
    weights = {"approach": w, "force": 0.5}
    env = gym.make(
        "armgym/Contact-v0", robot="puma560", stiffness=k, desired_force=f_d, reward_weights=weights
    )
    m = env.unwrapped.model
    q0 = np.array([0.2, -0.5, 0.3, 0.0, 0.4, 0.0])
    p0 = forward_kinematics(m, q0)[:3, 3]
    n = np.array([0.0, 0.0, 1.0])
    env.reset(seed=0, options={"q0": q0, "surface": np.concatenate([n, p0 - above * n])})
    f_n = k * max(-above, 0.0)
    tau = gravity_torque(m, q0) + contact_torque(m, q0, np.concatenate([-f_n * n, np.zeros(3)]))
    _, _, _, _, info = env.step(tau / m.torque_limits)
    assert info["reward_approach"] == pytest.approx(-w * max(above, 0.0) * k / f_d, rel=1e-6, abs=1e-9)
    assert info["reward_force"] == pytest.approx(-0.5 * abs(f_n - f_d) / f_d, rel=1e-6)


@pytest.mark.parametrize(
    ("env_id", "error_key"), [("armgym/Track-v0", "tracking_error"), ("armgym/Reach-v0", "distance")]
)
def test_the_precision_term_pays_the_exponential_of_the_error_in_its_scale(env_id, error_key):
    """``precision = w_p exp(-e / precision_scale)`` of the step's tracking error or goal distance
    e; the other terms and the dynamics are those of an env without it (weight 0, the default: no
    term). Reach's goal is the start's tool position, so the errors grow from 0 past the scale."""
    w, scale = 0.7, 0.02
    with_term = gym.make(env_id, reward_weights={"precision": w}, precision_scale=scale)
    without = gym.make(env_id)
    options = None
    if env_id == "armgym/Reach-v0":
        from armgym.dynamics import forward_kinematics

        q0 = np.array([0.4, -0.8])
        options = {"q0": q0, "goal": forward_kinematics(with_term.unwrapped.task.model, q0)[:3, 3]}
    with_term.reset(seed=4, options=options)
    without.reset(seed=4, options=options)
    rng = np.random.default_rng(0)
    errors = []
    for _ in range(30):
        a = rng.uniform(-0.2, 0.2, 2).astype(np.float32)
        _, r, _, _, info = with_term.step(a)
        _, r0, _, _, info0 = without.step(a)
        e = info[error_key]
        errors.append(e)
        assert info["reward_precision"] == pytest.approx(w * np.exp(-e / scale), rel=1e-12)
        assert "reward_precision" not in info0 and e == info0[error_key]
        assert r - r0 == pytest.approx(info["reward_precision"], abs=1e-12)
    assert min(errors) < scale < max(errors)  # the steps saw both sides of the scale
    for bad in (0.0, -0.01, float("nan")):
        with pytest.raises(ValueError, match="precision_scale"):
            gym.make(env_id, precision_scale=bad)


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_render_cli_writes_a_clip(tmp_path, suffix):
    import imageio.v2 as imageio

    from armgym.agents.cli import main

    out = tmp_path / f"clip{suffix}"
    assert main(["render", "--env", "contact", "--steps", "5", "--out", str(out)]) == 0
    reader = imageio.get_reader(out)
    count = reader.count_frames() if suffix == ".mp4" else len(imageio.mimread(out))
    assert count == 6 and reader.get_data(0).shape[:2] == (256, 256)
    reader.close()


def _stanford_without_wrist_rotors(tmp_path):
    import yaml

    from armgym.configs import read

    data = yaml.safe_load(read("robots", "stanford")[0])
    for link in data["links"][3:]:
        link.pop("motor", None)
    data["name"] = "stanford_no_rotors"
    path = tmp_path / "stanford_no_rotors.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def test_a_step_too_long_for_the_viscous_friction_is_refused(tmp_path):
    """Without rotors the Stanford wrist's joint 6 (B_66 = 2.3e-4 kg m^2, F_v = 0.1 N m s) loses
    its velocity in 2.3 ms; a 5 ms semi-implicit Euler step overshoots it every step and the
    Coulomb stop then freezes the joint. The env refuses that step by name; at a step it
    resolves, the joint reaches the velocity (tau - F_s) / F_v as the first-order response
    dictates."""
    path = _stanford_without_wrist_rotors(tmp_path)
    with pytest.raises(
        ValueError, match=r"sim_dt=0.005 s is too long for stanford_no_rotors's viscous friction"
    ):
        gym.make("armgym/Reach-v0", robot=path)
    gym.make(
        "armgym/Reach-v0", robot=path, integrator="rk4", sim_dt=0.001, frame_skip=20
    )  # within RK4's limit
    env = gym.make("armgym/Reach-v0", robot=path, sim_dt=0.0005, frame_skip=40)
    m = env.unwrapped.model
    q0 = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
    env.reset(seed=0, options={"q0": q0})
    from armgym.dynamics import gravity_torque

    action = (gravity_torque(m, q0) / m.torque_limits).astype(np.float32)
    action[5] = 0.01  # 0.1 N m against F_s = 0.05 N m
    for _ in range(5):
        env.step(action)
    expected = (0.1 - m.coulomb[5]) / m.viscous[5]
    assert env.unwrapped.task.physics.qd[0, 5] == pytest.approx(expected, rel=1e-3)


def test_the_library_stanford_wrist_follows_its_first_order_response_at_the_default_step():
    """With its rotors (the library file) the same torque spins joint 6 up as
    v(t) = v_inf (1 - exp(-t F_v / B_66)) at the default 5 ms step."""
    from armgym.dynamics import gravity_torque, inertia_matrix

    env = gym.make("armgym/Reach-v0", robot="stanford")
    m = env.unwrapped.model
    q0 = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
    env.reset(seed=0, options={"q0": q0})
    action = (gravity_torque(m, q0) / m.torque_limits).astype(np.float32)
    action[5] = 0.01
    for _ in range(25):
        env.step(action)
    t = 25 * env.unwrapped.dt
    B66 = inertia_matrix(m, q0)[5, 5]
    v_inf = (0.1 - m.coulomb[5]) / m.viscous[5]
    expected = v_inf * (1 - np.exp(-t * m.viscous[5] / B66))
    assert env.unwrapped.task.physics.qd[0, 5] == pytest.approx(expected, rel=0.05)


def test_contacts_cross_product_is_numpys_bit_for_bit():
    """The Contact reset's 3-vector cross product (written out for speed) against ``np.cross``,
    over magnitudes from 1e-6 to 1e6 and the surfaces' unit vectors."""
    from armgym.envs.contact import _cross

    rng = np.random.default_rng(0)
    a = rng.normal(size=(2000, 3)) * 10.0 ** rng.uniform(-6, 6, (2000, 1))
    b = rng.normal(size=(2000, 3))
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(_cross(x, y), np.cross(x, y))
        np.testing.assert_array_equal(_cross(y, x), np.cross(y, x))
