"""The benchmarks' round logic: ratios are taken within a round, a target holds only in every round."""

from __future__ import annotations

from armgym.benchmarks import speed, speed_envs
from armgym.benchmarks.rounds import format_spread, spread, verdict


def test_spread_and_verdict():
    assert spread([3.0, 1.0, 2.0]) == (2.0, 1.0, 3.0)
    assert format_spread([2.6, 2.4, 2.7]) == "2.60x [2.40, 2.70]"
    assert verdict([2.6, 2.7, 2.8], 2.5) == "met"
    assert verdict([2.6, 2.4, 2.7], 2.5) == "NOT met (1 of 3 rounds miss)"  # the median passes
    assert verdict([1.1, 1.2], 1.3, at_most=True) == "met"
    assert verdict([1.1, 1.4], 1.3, at_most=True).startswith("NOT met")


def test_speed_ratios_pair_rounds_and_take_the_best_peer_by_median():
    T = speed.Timing
    timings = [
        # armgym twice as fast as the parallel peer in round 0, only 1.5x in round 1 (machine slowed)
        T("arm", "forward_dynamics", 4096, "armgym", 200.0, 0),
        T("arm", "forward_dynamics", 4096, "armgym", 150.0, 1),
        T("arm", "forward_dynamics", 4096, "peer parallel", 100.0, 0),
        T("arm", "forward_dynamics", 4096, "peer parallel", 100.0, 1),
        T("arm", "forward_dynamics", 4096, "peer loop", 10.0, 0),
        T("arm", "forward_dynamics", 4096, "peer loop", 10.0, 1),
    ]
    (row,) = speed.compare(timings)
    assert row["best peer"] == "peer parallel"
    assert row["ratios"] == [2.0, 1.5]
    assert row["peer ratios"]["peer loop"] == [20.0, 15.0]
    report = speed.target_report([row])
    assert "2.5" in report and "NOT met (2 of 2 rounds miss)" in report


def test_env_targets_compare_within_each_round():
    E = speed_envs.EnvTiming
    rows = [
        E("armgym/Reach-v0", "two_link_planar, x", 1, 3000.0, 0),
        E("armgym/Reach-v0", "two_link_planar, x", 1, 1000.0, 1),
        E("Reacher-v5", "MuJoCo, single", 1, 1500.0, 0),
        E("Reacher-v5", "MuJoCo, single", 1, 500.0, 1),  # both slowed in round 1: still 2x
    ]
    report = speed_envs.target_report(rows)
    assert "single env >= 1.5x Reacher-v5 single, in every round: 2.00x [2.00, 2.00] met" in report


def test_growth_chain_and_medians():
    import numpy as np

    from armgym.benchmarks import speed_growth
    from armgym.dynamics import inertia_matrix

    m = speed_growth.chain(12)
    assert m.n == 12
    assert np.linalg.eigvalsh(inertia_matrix(m, np.linspace(-1, 1, 12)))[0] > 0
    rows = [
        {"sweep": "batch", "robot": "p", "n": 6, "batch": b, "impl": "armgym", "round": r, "rate": rate}
        for b, rates in ((1, (1e5, 3e5, 2e5)), (64, (1e6, 1e6, 4e6)))
        for r, rate in enumerate(rates)
    ]
    xs, ns = speed_growth.medians(rows, "batch")["armgym"]
    assert xs == [1, 64] and np.allclose(ns, [1e9 / 2e5, 1e9 / 1e6])  # the median round, per state


def test_envs_of_a_ratio_are_timed_in_turns():
    """The two envs of a ratio target take turns (A B A B ...), each for its share of the time."""
    import gymnasium as gym
    import numpy as np

    log: list[str] = []

    class Logged(gym.Env):
        observation_space = gym.spaces.Box(-1.0, 1.0, (1,))
        action_space = gym.spaces.Box(-1.0, 1.0, (1,))

        def __init__(self, name: str) -> None:
            self.name = name

        def reset(self, *, seed=None, options=None):
            return np.zeros(1, np.float32), {}

        def step(self, action):
            log.append(self.name)
            return np.zeros(1, np.float32), 0.0, False, False, {}

    rates = speed_envs._time_side_by_side([lambda: Logged("A"), lambda: Logged("B")], 0.02)
    turns = [name for k, name in enumerate(log) if k == 0 or log[k - 1] != name]
    assert turns == ["A", "B"] + ["A", "B"] * speed_envs.SLICES  # the warm-up steps, then the slices
    assert len(rates) == 2 and all(r > 0 for r in rates)
    log.clear()
    speed_envs._time_side_by_side([lambda: Logged("A")], 0.01)
    assert set(log) == {"A"}


def test_implementations_of_a_ratio_are_timed_in_turns():
    """The dynamics benchmarks size each implementation, then take their blocks in turns."""
    from armgym.benchmarks.rounds import in_turns

    log: list[str] = []
    per_call = in_turns([lambda: log.append("A"), lambda: log.append("B")], 0.001, 3)
    turns = [name for k, name in enumerate(log) if k == 0 or log[k - 1] != name]
    assert turns == ["A", "B"] + ["A", "B"] * 3  # warm-up and sizing, then the blocks
    assert len(per_call) == 2 and all(t > 0 for t in per_call)
    rates = speed.rates_in_turns([(lambda: log.append("A"), 1), (lambda: log.append("B"), 4)], 0.003)
    assert len(rates) == 2 and rates[1] > rates[0]  # the same cost per call, four states a call
