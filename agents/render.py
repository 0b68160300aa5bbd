"""``armgym render``: roll out a policy in an env and write the frames as a GIF or MP4."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from tqdm import trange


def policy_fn(name: str, env):
    """A callable obs -> action for the built-in policies ``random`` and ``zero``."""
    if name == "random":
        return lambda obs: env.action_space.sample()
    if name == "zero":
        return lambda obs: np.zeros(env.action_space.shape, dtype=np.float32)
    raise ValueError(
        f"--policy must be 'random' or 'zero' (trained models come with `armgym train`), got {name!r}"
    )


def render_clip(
    env_or_task: str,
    out: str | Path,
    policy: str = "random",
    steps: int = 100,
    seed: int = 0,
    robot: str | None = None,
) -> Path:
    """Write ``steps`` frames of ``policy`` in ``env_or_task`` (an env id or a task file name) to ``out``."""
    import gymnasium as gym
    import imageio.v2 as imageio

    import armgym.envs
    from armgym.envs.tasks import load_task

    out = Path(out)
    if out.suffix not in (".gif", ".mp4"):
        raise ValueError(f"--out must end in .gif or .mp4, got {out.name!r}")
    env_id, kwargs = (env_or_task, {}) if env_or_task in armgym.envs.ENV_IDS else load_task(env_or_task)
    if robot:
        kwargs["robot"] = robot
    env = gym.make(env_id, render_mode="rgb_array", **kwargs)
    act = policy_fn(policy, env)
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    frames = [env.render()]
    for _ in trange(steps, desc="render", unit="step", leave=False):
        obs, _, te, tr, _ = env.step(act(obs))
        frames.append(env.render())
        if te or tr:
            obs, _ = env.reset()
    out.parent.mkdir(parents=True, exist_ok=True)
    fps = env.metadata.get("render_fps", 50)
    tmp = out.with_name(out.name + ".part" + out.suffix)
    if out.suffix == ".gif":
        imageio.mimsave(tmp, frames, duration=1000 / fps, loop=0)
    else:
        imageio.mimsave(tmp, frames, fps=fps)
    tmp.replace(out)  # never leave a half-written clip under the final name
    env.close()
    return out


def main(args: argparse.Namespace) -> int:
    path = render_clip(
        args.env, args.out, policy=args.policy, steps=args.steps, seed=args.seed, robot=args.robot
    )
    print(f"written: {path}")
    return 0
