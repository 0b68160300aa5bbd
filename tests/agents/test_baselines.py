"""Analytic baselines on the envs: the exact-model controllers do what the textbook says."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import armgym.envs  # noqa: F401
from armgym.agents.baselines import (
    BASELINES,
    HOLD_BANDWIDTH,
    SATURATION_ERROR,
    ClikComputedTorque,
    ClikPD,
    OperationalSpaceCT,
    PDGravity,
    control_bandwidth,
    decode,
    perturbed,
    position_rows,
)
from armgym.dynamics import (
    forward_dynamics,
    geometric_jacobian,
    gravity_torque,
    inertia_matrix,
    jacobian_derivative,
    library_robots,
    load_robot,
)

POSITION_LAWS = {k: v for k, v in BASELINES.items() if k != "force_ct"}  # force_ct: Contact only


def rollout(policy, venv, steps, seed=0, options=None):
    obs, _ = venv.reset(seed=seed, options=options)
    state, start = None, np.ones(venv.num_envs, dtype=bool)
    infos = []
    for _ in range(steps):
        action, state = policy.predict(obs, state, start)
        obs, _, te, tr, info = venv.step(action)
        start = te | tr
        infos.append(info)
    return infos


def test_decode_recovers_the_state_from_observations():
    venv = gym.make_vec(
        "armgym/Track-v0", num_envs=4, vectorization_mode="vector_entry_point", robot="stanford"
    )
    obs, _ = venv.reset(seed=0)
    venv.step(np.zeros((4, 6), np.float32))
    obs = venv.unwrapped.task.last_obs
    task = venv.unwrapped.task
    s = decode(task, obs)
    np.testing.assert_allclose(s["q"], task.physics.q, atol=1e-12)
    np.testing.assert_allclose(s["qd"], task.physics.qd, atol=1e-12)
    pos, vel, _ = task.reference()
    np.testing.assert_allclose(s["target"], pos, atol=1e-12)
    np.testing.assert_allclose(s["reference_velocity"], vel, atol=1e-12)


def test_operational_space_ct_reaches_every_goal_with_the_exact_model():
    N = 16
    venv = gym.make_vec("armgym/Reach-v0", num_envs=N, vectorization_mode="vector_entry_point")
    infos = rollout(OperationalSpaceCT(venv), venv, 199)
    tol = venv.unwrapped.task.success_tolerance
    assert infos[-1]["is_success"].all()
    assert infos[-1]["distance"].max() < 0.1 * tol


@pytest.mark.parametrize("cls", [ClikPD, ClikComputedTorque])
@pytest.mark.parametrize("method", ["inverse", "pseudo_inverse", "damped_least_squares"])
def test_clik_based_control_reaches_every_goal_with_the_exact_model(cls, method):
    """64 seeded episodes, far goals and goals near the base (folded elbow) included."""
    N = 64
    venv = gym.make_vec("armgym/Reach-v0", num_envs=N, vectorization_mode="vector_entry_point")
    infos = rollout(cls(venv, method=method), venv, 200, seed=11)
    tol = venv.unwrapped.task.success_tolerance
    assert infos[-1]["distance"].max() < tol, np.sort(infos[-1]["distance"])[-5:]


@pytest.mark.parametrize("method", ["transpose", "second_order"])
def test_slower_clik_methods_drive_the_arm_towards_the_goals(method):
    N = 16
    venv = gym.make_vec("armgym/Reach-v0", num_envs=N, vectorization_mode="vector_entry_point")
    infos = rollout(ClikComputedTorque(venv, method=method), venv, 200, seed=3)
    assert np.median(infos[-1]["distance"]) < 0.1 * np.median(infos[0]["distance"])


def test_clik_reference_error_wraps_revolute_joints():
    """The observation gives q modulo 2 pi; a reference that turned past pi must not make the
    controller spin the joint the long way round (seen before the wrap: a 6.2 rad 'error')."""
    venv = gym.make_vec("armgym/Reach-v0", num_envs=1, vectorization_mode="vector_entry_point")
    policy = ClikPD(venv)
    e = policy.joint_error(np.array([[np.pi - 0.05, 0.3]]), np.array([[-np.pi + 0.05, 0.1]]))
    np.testing.assert_allclose(e, [[-0.1, 0.2]], atol=1e-12)


def test_clik_baselines_refuse_an_unknown_method():
    venv = gym.make_vec("armgym/Reach-v0", num_envs=1, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match="method must be one of"):
        ClikPD(venv, method="newton")


@pytest.mark.parametrize("name", sorted(POSITION_LAWS))
def test_every_baseline_runs_batched_and_single(name):
    venv = gym.make_vec(
        "armgym/Reach-v0", num_envs=3, vectorization_mode="vector_entry_point", robot="puma560"
    )
    policy = BASELINES[name](venv, model_error=0.2)
    obs, _ = venv.reset(seed=0)
    action, state = policy.predict(obs, None, np.ones(3, bool))
    assert action.shape == (3, 6) and np.isfinite(action).all()
    one, _ = policy.predict(obs[0], None, np.ones(1, bool))
    assert one.shape == (6,)


def test_model_error_scales_masses_and_friction():
    from armgym.dynamics import load_robot

    m = load_robot("puma560")
    p = perturbed(m, 0.1)
    np.testing.assert_allclose(p.mass, 1.1 * m.mass)
    np.testing.assert_allclose(p.coulomb, 1.1 * m.coulomb)
    assert perturbed(m, 0.0) is m


def test_baselines_refuse_non_torque_control():
    venv = gym.make_vec(
        "armgym/Reach-v0", num_envs=2, vectorization_mode="vector_entry_point", control="position"
    )
    with pytest.raises(ValueError, match="control='torque'"):
        OperationalSpaceCT(venv)


# -- every library robot ------------------------------------------------------------------------


@pytest.mark.parametrize("robot", library_robots())
def test_every_baseline_reaches_the_goals_on_every_library_robot(robot):
    """Issue #20's target: 64 seeded Reach episodes per robot, exact model, success >= 0.95 for
    every law (the test walks the library, so a robot added later is held to it too)."""
    from armgym.agents.evaluation import evaluate

    # the iLQR baseline (about a minute a robot) has this test of its own, marked slow (test_mpc.py)
    for name, cls in sorted((k, v) for k, v in POSITION_LAWS.items() if k != "mpc"):
        out = evaluate(cls, "armgym/Reach-v0", {"robot": robot}, episodes=64, seed=0)
        assert out["success"].mean() >= 0.95, (name, out["success"].mean(), np.sort(out["final_error"])[-5:])


def test_a_law_that_cannot_hold_the_goal_says_why_instead_of_crashing(tmp_path):
    """A wrist whose tool point sits where its three axes meet cannot move it: every law that
    steers the tool position refuses it by name. (The library's spherical wrist, whose tool point
    moves on a sphere of radius d6, is controlled on its three position rows, of rank two.)"""
    import yaml

    from armgym.configs import read

    data = yaml.safe_load(read("robots", "spherical_wrist")[0])
    data["links"][2]["d"] = 0.0
    data["name"] = "point_wrist"
    path = tmp_path / "point_wrist.yaml"
    path.write_text(yaml.safe_dump(data))
    venv = gym.make_vec(
        "armgym/Reach-v0", num_envs=2, vectorization_mode="vector_entry_point", robot=str(path)
    )
    for cls in BASELINES.values():
        with pytest.raises(ValueError, match=r"the tool point of point_wrist does not move"):
            cls(venv)
    np.testing.assert_array_equal(position_rows(load_robot("spherical_wrist")), [0, 1, 2])
    np.testing.assert_array_equal(position_rows(load_robot("three_link_planar")), [0, 1])


# -- gains and friction ---------------------------------------------------------------------------


@pytest.mark.parametrize("robot", ["two_link_planar", "puma560", "panda", "stanford"])
def test_default_bandwidth_is_the_largest_the_hold_and_the_torque_limits_allow(robot):
    """omega dt <= 0.3, and a joint error of e_sat fed back at omega^2 B_jj,max fits in every
    joint's torque after gravity and Coulomb friction; one of the two is binding."""
    m = load_robot(robot)
    venv = gym.make_vec("armgym/Reach-v0", num_envs=1, vectorization_mode="vector_entry_point", robot=robot)
    ph = venv.unwrapped.task.physics
    w = control_bandwidth(m, ph.dt)
    Q = np.random.default_rng(0).uniform(ph.q_low, ph.q_high, (256, m.n))
    B = np.diagonal(inertia_matrix(m, Q), axis1=-2, axis2=-1).max(0)
    g = np.abs(gravity_torque(m, Q)).max(0)
    need = B * w**2 * SATURATION_ERROR + g + m.coulomb
    assert w * ph.dt <= HOLD_BANDWIDTH + 1e-12
    assert np.all(need <= m.torque_limits * (1 + 1e-9))
    assert np.isclose(w * ph.dt, HOLD_BANDWIDTH) or np.isclose((need / m.torque_limits).max(), 1.0)
    assert PDGravity(venv).omega == w and PDGravity(venv, bandwidth=5.0).kp == 25.0


def test_friction_compensation_is_the_models_friction_smoothed_at_zero():
    venv = gym.make_vec(
        "armgym/Reach-v0", num_envs=1, vectorization_mode="vector_entry_point", robot="puma560"
    )
    m = venv.unwrapped.task.model
    exact, wrong = OperationalSpaceCT(venv), OperationalSpaceCT(venv, model_error=0.3)
    v = np.array([[1.0, -0.5, 0.0, 2.0, -3.0, 1e-6]])
    f = exact.friction(v)
    big = np.abs(v) > 100 * exact.v_smooth
    np.testing.assert_allclose(f[big], (m.viscous * v + m.coulomb * np.sign(v))[big], rtol=1e-9)
    assert f[0, 2] == 0.0 and abs(f[0, 5]) < 1e-3 * m.coulomb[5]  # smooth through zero
    np.testing.assert_allclose(wrong.friction(v), 1.3 * f, rtol=1e-12)  # a wrong model: wrong friction
    assert np.all(OperationalSpaceCT(venv, friction_compensation=False).friction(v) == 0.0)


def test_friction_compensation_is_what_lets_the_puma_reach():
    """The PUMA's Coulomb friction (up to 26 N m on joint 1) holds an uncompensated arm short of
    the goals; with the model's friction compensated the law reaches them."""
    from armgym.agents.evaluation import evaluate

    kw = {"robot": "puma560"}
    on = evaluate(ClikComputedTorque, "armgym/Reach-v0", kw, episodes=64, seed=0)
    off = evaluate(
        lambda v: ClikComputedTorque(v, friction_compensation=False),
        "armgym/Reach-v0",
        kw,
        episodes=64,
        seed=0,
    )
    assert on["success"].mean() >= 0.95
    assert np.median(off["final_error"]) > 3 * np.median(on["final_error"])


# -- redundancy -------------------------------------------------------------------------------------


@pytest.mark.parametrize("joint_limits", [False, True])
def test_redundant_arm_self_motion_decays_and_with_limits_on_the_joints_stay_inside(joint_limits):
    """Panda, position goals (three redundant joints move the tool point), a long episode (20 s)
    under the operational-space law from 32 random starts: the goals are reached and held and
    the null-space velocity (I - J^+ J) qd decays to rest; with ``joint_limits=True`` every joint
    also stays inside its position limits (the starts are drawn inside them; without the option
    some joints leave them, which the env does not prevent)."""
    N, steps = 32, 1000
    venv = gym.make_vec(
        "armgym/Reach-v0",
        num_envs=N,
        vectorization_mode="vector_entry_point",
        robot="panda",
        max_episode_steps=steps,
    )
    task = venv.unwrapped.task
    m = task.model
    policy = OperationalSpaceCT(venv, joint_limits=joint_limits)
    assert policy.redundant
    obs, _ = venv.reset(seed=5)
    state, start = None, np.ones(N, bool)
    null_speed, clearance = [], np.full(N, np.inf)
    lo, hi = m.position_limits[:, 0], m.position_limits[:, 1]
    for _ in range(steps - 1):
        action, state = policy.predict(obs, state, start)
        obs, _, te, tr, info = venv.step(action)
        start = te | tr
        q, qd = task.physics.q, task.physics.qd
        J = geometric_jacobian(m, q)[:, :3]
        P = np.eye(m.n) - np.linalg.pinv(J) @ J
        null_speed.append(np.linalg.norm(np.einsum("bij,bj->bi", P, qd), axis=-1))
        clearance = np.minimum(clearance, np.minimum(q - lo, hi - q).min(axis=-1))
    assert not start.any()
    null_speed = np.array(null_speed)
    assert info["is_success"].mean() >= 0.9
    peak = null_speed[:100].max(axis=0)
    assert np.all(peak > 0.05)  # there was self-motion to damp
    # with the limits on, a joint held at its acceleration bound chatters within the hold
    residual = 5e-2 if joint_limits else 1e-2
    assert np.all(null_speed[-50:].max(axis=0) < residual * peak), null_speed[-50:].max(axis=0) / peak
    if joint_limits:
        assert np.all(clearance >= 0.0), clearance
    else:
        assert np.any(clearance < 0.0)  # the option is what keeps them inside


# -- tracking with the full feed-forward ----------------------------------------------------------


def _held_tool_jerk(m, q, qd, tau):
    """|d/dt xdd| (N,) of the tool under a torque held constant, by a finite difference of the
    (frictionless) forward dynamics along the motion."""
    m = m.without_friction()

    def tool_acceleration(q, qd):
        qdd = forward_dynamics(m, q, qd, tau)
        J, Jd = geometric_jacobian(m, q)[:, :3], jacobian_derivative(m, q, qd)[:, :3]
        return np.einsum("bij,bj->bi", J, qdd) + np.einsum("bij,bj->bi", Jd, qd), qdd

    x0, qdd = tool_acceleration(q, qd)
    h = 1e-6
    x1, _ = tool_acceleration(q + h * qd, qd + h * qdd)
    return np.linalg.norm((x1 - x0) / h, axis=-1)


def track_on_path(robot, feed_forward, paths=("circle", "figure_eight"), N=16, path_size=0.05, q0=None):
    """Operational-space computed torque on Track, exact model, each episode started on its path
    with the path's velocity (qd0 = J^+ v_d(0)), from ``q0`` or near mid-range. Returns the max
    tracking error per episode, the derived bound per episode and a mask of the episodes the
    bound applies to."""
    venv = gym.make_vec(
        "armgym/Track-v0",
        num_envs=N,
        vectorization_mode="vector_entry_point",
        robot=robot,
        paths=paths,
        path_size=path_size,
    )
    task = venv.unwrapped.task
    m = task.model
    policy = OperationalSpaceCT(venv, feed_forward=feed_forward)
    if q0 is None:  # near mid-range, where the null-space posture loop has little to do; of 8 N
        # such starts the N where J_P is best conditioned (the UR5e's and the iiwa's mid-range is
        # their stretched-out singular pose)
        ph = task.physics
        mid, half = 0.5 * (ph.q_high + ph.q_low), 0.5 * (ph.q_high - ph.q_low)
        starts = mid + 0.5 * half * np.random.default_rng(0).uniform(-1, 1, (8 * N, m.n))
        J = geometric_jacobian(m, starts)[:, policy.rows]
        s_start = np.linalg.svd(J, compute_uv=False)[:, policy.task_rank - 1]
        q0 = starts[np.argsort(-s_start, kind="stable")[:N]]
    venv.reset(seed=0, options={"q0": q0})
    q0 = task.physics.q.copy()
    _, v0, _ = task.reference()
    qd0 = np.einsum(
        "bij,bj->bi", np.linalg.pinv(geometric_jacobian(m, q0)[:, policy.rows]), v0[:, policy.rows]
    )
    slow = np.all(np.abs(qd0) < 0.5 * m.velocity_limits, axis=1)
    qd0[~slow] = 0.0
    path = np.stack([task.paths.kind, task.paths.size, task.paths.period, task.paths.phase], -1)
    plane = np.stack([task.paths.u, task.paths.v], axis=1)  # spatial arms: a random plane per reset
    obs, _ = venv.reset(options={"q0": q0, "qd0": qd0, "path": path, "plane": plane})
    state, start = None, np.ones(N, bool)
    err, j_held, a_fric = np.zeros(N), np.zeros(N), np.zeros(N)
    saturated, s_min, speed = np.zeros(N), np.full(N, np.inf), np.zeros(N)
    for _ in range(task.max_episode_steps - 1):
        action, state = policy.predict(obs, state, start)
        start[:] = False
        q, qd = task.physics.q.copy(), task.physics.qd.copy()
        j_held = np.maximum(j_held, _held_tool_jerk(m, q, qd, action.astype(float) * m.torque_limits))
        J = geometric_jacobian(m, q)[:, policy.rows]
        s_min = np.minimum(s_min, np.linalg.svd(J, compute_uv=False)[:, policy.task_rank - 1])
        speed = np.maximum(speed, np.max(np.abs(qd) / m.velocity_limits, axis=-1))
        JBinv = np.swapaxes(np.linalg.solve(inertia_matrix(m, q), np.swapaxes(J, -1, -2)), -1, -2)
        a_fric = np.maximum(a_fric, np.linalg.norm(JBinv * m.coulomb, axis=-2).sum(-1))
        obs, _, _, _, info = venv.step(action)
        err = np.maximum(err, info["tracking_error"])
        saturated += info["saturated"]
    T, w = task.physics.dt, policy.omega
    t = np.linspace(0.0, task.max_episode_steps * T, 4001)
    _, _, acc = task.paths.evaluate_with_acceleration(np.tile(t, (N, 1)))
    j_ref = np.linalg.norm(np.diff(acc, axis=1), axis=-1).max(1) / (t[1] - t[0])
    a_ref = np.linalg.norm(acc, axis=-1).max(1)
    bound = 2 * (T * (j_ref + j_held) + w * task.physics.sim_dt * a_ref + a_fric) / w**2
    applies = slow & (saturated == 0) & (s_min > 2 * policy.eps) & (speed < 0.5)
    return err, bound, applies


def test_computed_torque_tracks_within_its_derived_bound_and_not_without_the_feed_forward():
    """Two-link arm (no friction), exact model, circles started on the path with its velocity.

    With the feed-forward the error obeys e'' + K_D e' + K_P e = d with only two disturbances:
    - the zero-order hold: the law commands exactly the needed tool acceleration at the start of
      every env step; over the hold of T the mismatch grows at most as (|j_d| + |j_held|) s,
      the reference's jerk plus the tool's jerk under the held torque;
    - the integration step h: semi-implicit Euler's velocity lags the rate of its position by
      h qdd / 2, which the velocity feedback K_D = 2 w turns into w h |a_d| of acceleration.
    The sampled critically damped loop has L1 gain 1 / w^2 (its impulse response is positive),
    so |e| <= (T (|j_d| + |j_held|) + w h |a_d|) / w^2, doubled here for margin. Without the
    feed-forward the error follows the reference acceleration instead, |e| ~ |a_d| / w^2 (the lag
    the issue measured), far above the bound."""
    N = 16
    q0 = np.stack([np.linspace(-3, 3, N), np.full(N, np.pi / 2)], axis=-1)  # elbow at 90 degrees
    err, bound, applies = track_on_path("two_link_planar", True, ("circle",), N, 0.1, q0)
    assert applies.all()
    assert np.all(err < bound), err / bound
    err_off, _, _ = track_on_path("two_link_planar", False, ("circle",), N, 0.1, q0)
    assert np.all(err_off > 2 * bound), err_off / bound  # the bound is tight enough to matter
    assert np.median(err_off) > 10 * np.median(err)


@pytest.mark.parametrize("robot", [r for r in library_robots() if load_robot(r).task_space[0] == "x"])
def test_computed_torque_tracks_within_its_derived_bound_on_every_robot(robot):
    """Every library robot with a position task space (the spherical wrist's tool point moves on
    a sphere, which Track's planar paths leave: none is reachable), exact model: on the episodes
    whose path is reachable (no torque saturation, J_P well-conditioned along the way: its
    rank-th singular value > 2 eps, joint velocities within half the limits, so the law's speed
    scaling stays idle) the error stays within the bound above plus what the smoothed Coulomb
    compensation can leave near zero velocity, at most sum_j |J_P B^-1 e_j| F_s,j:
    |e| <= 2 (T (|j_d| + |j_held|) + w h |a_d| + max sum_j |J_P B^-1 e_j| F_s,j) / w^2."""
    err, bound, applies = track_on_path(robot, True)
    assert applies.sum() >= 4, applies
    assert np.all(err[applies] < bound[applies]), (err / bound)[applies]


# -- contact --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "robot", ["two_link_planar", "three_link_planar", "anthropomorphic", "panda", "puma560", "stanford"]
)
def test_force_position_control_holds_the_normal_force_at_rest_within_its_friction_band(robot):
    """Contact, exact model, the force loop's feed-forward alone (force_integral=0): with the
    contact wrench compensated, the normal motion is the PD e'' + K_D e' + K_P e = 0 towards the
    depth delta* = f_d / k, so at rest f_n = f_d, except that joint stiction can hold the tool
    wherever the PD's restoring force Lambda_n K_P |delta - delta*| stays below the tool force the
    joints' Coulomb friction can resist, |n^T J^+T F_s|: |f_n - f_d| <= k |n^T J^+T F_s| /
    (Lambda_n K_P) (zero for the frictionless two-link arm). Checked on the episodes that end at
    rest on their path away from singularities."""
    N = 32
    venv = gym.make_vec("armgym/Contact-v0", N, vectorization_mode="vector_entry_point", robot=robot)
    task = venv.unwrapped.task
    m = task.model
    policy = BASELINES["force_ct"](venv, force_integral=0.0)
    obs, _ = venv.reset(seed=0)
    state, start = None, np.ones(N, bool)
    force, speed = [], []
    for _ in range(task.max_episode_steps - 1):
        action, state = policy.predict(obs, state, start)
        start[:] = False
        obs, _, _, _, info = venv.step(action)
        force.append(info["normal_force"])
        speed.append(np.max(np.abs(task.physics.qd) / m.velocity_limits, axis=-1))
    q, (normal, _) = task.physics.q, task.surface()
    J = geometric_jacobian(m, q)[:, :3]
    B = inertia_matrix(m, q)
    lam_n = 1 / np.einsum("bi,bij,bj->b", normal, J @ np.linalg.solve(B, np.swapaxes(J, -1, -2)), normal)
    JpT = np.swapaxes(np.linalg.pinv(J), -1, -2)
    bound = task.stiffness * np.einsum("bi,bij,j->b", normal, np.abs(JpT), m.coulomb) / (lam_n * policy.kp)
    s_min = np.linalg.svd(J[:, policy.rows], compute_uv=False)[:, policy.task_rank - 1]
    settled = (
        (np.array(speed)[-25:].max(0) < 0.01) & (info["tracking_error"] < 0.005) & (s_min > 2 * policy.eps)
    )
    assert settled.sum() >= N // 3, settled.sum()
    err = np.abs(np.array(force)[-25:] - task.desired_force).max(0)  # the last 0.5 s
    assert np.all(err[settled] <= np.abs(bound[settled]) + 0.01 * task.desired_force), (err, bound)


def test_force_position_control_refuses_a_task_without_a_surface():
    venv = gym.make_vec("armgym/Reach-v0", 2, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match="needs armgym/Contact-v0"):
        BASELINES["force_ct"](venv)
