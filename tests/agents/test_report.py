"""The benchmark report: its returned table is the one it writes, Contact rows carry the normal
force error, and clips render the evaluated env's own state."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from armgym.agents.baselines import BASELINES
from armgym.agents.evaluation import evaluate
from armgym.agents.report import rollout, write_report


def test_contact_report_returns_its_table_with_the_force_error_column(tmp_path):
    force_ct = BASELINES["force_ct"]
    path, table = write_report(
        {"force_ct": lambda venv: force_ct(venv)},
        {"armgym/Contact-v0": {}},
        tmp_path,
        seeds=(0,),
        episodes=2,
        gifs=False,
    )
    assert table in path.read_text()
    head, _, row = table.splitlines()
    assert "RMS force error [N]" in head
    cells = dict(zip(head.split("|")[1:-1], row.split("|")[1:-1], strict=True))
    direct = evaluate(lambda venv: force_ct(venv), "armgym/Contact-v0", episodes=2, seed=0)
    assert cells[" RMS force error [N] "].split("±")[0].strip() == f"{direct['force_error'].mean():.2f}"
    median = cells[" median RMS force error [N] "].split("±")[0].strip()
    assert median == f"{np.median(direct['force_error']):.2f}"


def test_held_out_blocks_carry_the_force_error_on_contact_only():
    from armgym.agents.evaluation import evaluate_blocks, evaluate_episodes

    force_ct = BASELINES["force_ct"]
    blocks = evaluate_blocks(lambda venv: force_ct(venv), "armgym/Contact-v0", {}, 3, [0, 1000])
    episodes = evaluate_episodes(lambda venv: force_ct(venv), "armgym/Contact-v0", {}, 3, [0, 1000])
    assert episodes["force_error"].shape == (6,)
    assert blocks["force_error"] == np.mean(episodes["force_error"])
    assert blocks["force_error_median"] == np.median(episodes["force_error"])
    assert blocks["rms_error_median"] == np.median(episodes["rms_error"])  # along the surface [m]
    reach = evaluate_blocks(lambda venv: BASELINES["osc_ct"](venv), "armgym/Reach-v0", {}, 2, [0])
    assert "force_error" not in reach and "force_error_median" not in reach


def test_reach_table_has_no_force_column():
    from armgym.agents.evaluation import benchmark, format_benchmark

    rows = benchmark({"osc_ct": lambda venv: BASELINES["osc_ct"](venv)}, {"armgym/Reach-v0": {}}, (0,), 2)
    assert "force" not in format_benchmark(rows)


def test_clip_frames_show_the_evaluated_state():
    osc = BASELINES["osc_ct"]
    r = rollout(lambda venv: osc(venv), "armgym/Reach-v0", {}, seed=4, frames=True)
    env = gym.make("armgym/Reach-v0", render_mode="rgb_array")
    env.reset(seed=4)
    np.testing.assert_array_equal(r["frames"][0], env.render())  # before the first action
    venv = gym.make_vec("armgym/Reach-v0", num_envs=1, vectorization_mode="vector_entry_point")
    policy = osc(venv)
    obs, _ = venv.reset(seed=4)
    for _ in range(10):
        obs, *_ = venv.step(policy.predict(obs)[0])
    env.unwrapped.task.physics.q[:] = venv.unwrapped.task.physics.q
    np.testing.assert_array_equal(r["frames"][10], env.render())
