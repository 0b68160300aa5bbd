"""Task YAML files load, name valid constructor arguments, and documented defaults match signatures."""

from __future__ import annotations

import ast
import inspect
import re

import numpy as np
import pytest

from armgym.envs.base import ArmTask
from armgym.envs.contact import ContactEnv, ContactTask
from armgym.envs.physics import ArmPhysics
from armgym.envs.reach import ReachEnv, ReachTask
from armgym.envs.tasks import library_tasks, load_task, make_task
from armgym.envs.track import TrackEnv, TrackTask


@pytest.mark.parametrize("name", library_tasks())
def test_every_task_file_makes_an_env(name):
    env = make_task(name)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    env.step(np.zeros(env.action_space.shape, np.float32))


def test_bad_task_files(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("id: armgym/Reach-v0\nkwarg: {}\n")
    with pytest.raises(ValueError, match="exactly the keys"):
        load_task(bad)
    bad.write_text("id: armgym/Fly-v0\n")
    with pytest.raises(ValueError, match="unknown env"):
        load_task(bad)
    with pytest.raises(FileNotFoundError, match="library tasks"):
        load_task("no_such_task")


def _defaults(*fns) -> dict[str, object]:
    out = {}
    for fn in fns:
        for p in inspect.signature(fn).parameters.values():
            if p.default is not inspect.Parameter.empty:
                out[p.name] = p.default
    return out


CLASSES = [(ReachEnv, ReachTask), (TrackEnv, TrackTask), (ContactEnv, ContactTask)]


@pytest.mark.parametrize("env_cls,task_cls", CLASSES)
def test_documented_arguments_and_defaults_match_the_signatures(env_cls, task_cls):
    """The docstring's Arguments list names every constructor argument with its real default."""
    defaults = _defaults(task_cls.__init__, ArmTask.__init__, ArmPhysics.__init__, env_cls.__init__)
    defaults.pop("num_envs")
    defaults["robot"] = task_cls.default_robot  # None in the signature means the task's default robot
    doc = env_cls.__doc__
    section = doc[doc.index("## Arguments") : doc.index("## Version history")]
    pairs = dict(re.findall(r"^\s*- ``(\w+)`` \((.*?)\):", section, flags=re.M))
    assert set(pairs) == set(defaults)
    for name, documented in pairs.items():
        assert ast.literal_eval(documented.replace("``", "")) == defaults[name], name


@pytest.mark.parametrize("robot", ["two_link_planar", "spherical_wrist"])
def test_the_reference_velocity_bound_holds_for_the_fastest_accepted_path_of_each_kind(robot):
    """Found by `make fuzz`: the figure eight's speed reaches sqrt(2) r w, beyond the circle's."""
    import gymnasium as gym

    from armgym.envs.trajectories import KINDS, Paths

    env = gym.make("armgym/Track-v0", robot=robot).unwrapped
    low, high = env.observation_space.low, env.observation_space.high
    task = env.task
    r, period = task.physics.reach(), 0.5 * task.path_period
    t = np.linspace(0.0, period, 2001)[None]
    vmax = high[-3 * len(task.preview_steps) - 3]  # the bound of the velocity block's first entry
    peaks = {}
    u, v = np.array([1.0, 1.0, 0]) / np.sqrt(2), np.array([1.0, -1.0, 0]) / np.sqrt(2)  # 45 deg to x
    for kind in KINDS:
        paths = Paths.empty(1)
        paths.set(0, kind, np.zeros(3), u, v, r, period)
        _, vel = paths.evaluate(t)
        peaks[kind] = np.abs(vel).max()
        assert peaks[kind] <= vmax * (1 + 1e-6), kind
    assert peaks["figure_eight"] > 0.999 * vmax  # the bound is tight, not loose
    assert -vmax == low[-3 * len(task.preview_steps) - 3]
