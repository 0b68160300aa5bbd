"""``armgym train``: Stable-Baselines3 on the native batched envs, read top to bottom.

A run lives in ``runs/<name>/``: ``config.yaml`` (the resolved hyperparameters and env kwargs),
``model.zip``, ``vecnormalize.pkl`` (when normalising), ``progress.csv`` and TensorBoard events,
``eval/`` (periodic evaluation), and ``checkpoint.zip`` if training was interrupted (Ctrl-C or an
exception in a callback). An existing run is never overwritten without ``force``. Files are
written to a temporary name and renamed, so a run folder never holds a half-written file.

SB3 model files are pickles: load only runs you made or trust.
"""

from __future__ import annotations

import os
import pickle
import shutil
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ALGOS = ("ppo", "sac", "td3")
RUN_KEYS = {
    "policy",
    "n_envs",
    "normalize",
    "policy_kwargs",
    "action_noise_std",
    "env_kwargs",
    "residual_scale",
}


def _flag(help: str, **cli: Any) -> Any:
    """Dataclass field metadata for the command line (``armgym train``'s flags are built from
    :class:`TrainArgs`): the help text and extra ``add_argument`` keywords (``flag`` renames it)."""
    return {"help": help, **cli}


@dataclass
class TrainArgs:
    """Everything a training run needs. ``armgym train``'s flags are generated from these fields
    (the defaults live here only); fields without help text are for Python callers."""

    algo: str = field(default="ppo", metadata=_flag("default: ppo, the tuned agent", choices=ALGOS))
    env: str = field(default="armgym/Reach-v0", metadata=_flag("env id"))
    robot: str | None = field(default=None, metadata=_flag("library robot name or robot YAML path"))
    config: str | None = field(
        default=None, metadata=_flag("hyperparameter YAML (zoo layout); default configs/training/ALGO.yaml")
    )
    timesteps: int = field(default=50_000, metadata=_flag("env steps in all"))
    n_envs: int | None = field(default=None, metadata=_flag("parallel envs (default: the config's)"))
    seed: int = field(default=0, metadata=_flag("seed of the agent and the training envs"))
    out: str | None = field(default=None, metadata=_flag("run folder (default runs/ALGO_ENV_SEED)"))
    force: bool = field(default=False, metadata=_flag("overwrite an existing run folder"))
    eval_freq: int = field(default=5_000, metadata=_flag("env steps between evaluations (0: none)"))
    eval_episodes: int = field(default=16, metadata=_flag("episodes per evaluation"))
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    progress_bar: bool = field(default=True, metadata=_flag("no progress bar", flag="--no-progress"))
    hyperparameters: dict[str, Any] = field(default_factory=dict)  # override the YAML's values
    resume: str | None = field(
        default=None,
        metadata=_flag("a run folder with model.zip (+ vecnormalize.pkl, replay_buffer.pkl): go on from it"),
    )
    residual: str | None = field(
        default=None,
        metadata=_flag(
            "learn a residual on an analytic baseline (e.g. osc_ct:0.3); a zero policy is the baseline",
            metavar="BASELINE[:MODEL_ERROR]",
        ),
    )
    residual_scale: float | None = field(
        default=None,
        metadata=_flag(
            "bound of the residual, a fraction of each torque limit (default: the config's"
            " residual_scale, else 0.25)"
        ),
    )


def load_hyperparameters(
    algo: str, env_id: str, path: str | None = None, robot: str | None = None, residual: bool = False
) -> dict[str, Any]:
    """``default`` updated by the env id's section of the zoo-layout YAML (safe loader), then by
    the ``ENV_ID@ROBOT`` section for that robot (a library name, or a robot file's stem) and, for
    a residual run, by the ``ENV_ID+residual`` section, each if the file has it; ``env_kwargs``
    are merged key by key. A section may set ``residual_scale``, the residual's bound."""
    if algo not in ALGOS:
        raise ValueError(f"--algo must be one of {ALGOS}, got {algo!r}")
    text = (
        Path(path).read_text()
        if path
        else (resources.files("armgym.configs") / "training" / f"{algo}.yaml").read_text()
    )
    data = yaml.safe_load(text) or {}
    if not isinstance(data, dict) or "default" not in data:
        raise ValueError(f"{path or algo + '.yaml'}: needs a 'default' section (rl-baselines3-zoo layout)")
    params = dict(data["default"])
    sections = [env_id] + ([f"{env_id}@{Path(robot).stem}"] if robot else [])
    sections += [f"{env_id}+residual"] if residual else []
    for section in sections:
        values = dict(data.get(section) or {})
        if "env_kwargs" in values:
            values["env_kwargs"] = {**(params.get("env_kwargs") or {}), **(values["env_kwargs"] or {})}
        params.update(values)
    return params


def _schedule(key: str, value: Any) -> Any:
    """The zoo's ``lin_<x>`` strings (a value decaying linearly from x to 0 over training) as
    SB3 schedules; anything else unchanged. Parsed, never evaluated."""
    if isinstance(value, str) and value.startswith("lin_"):
        try:
            start = float(value[4:])
        except ValueError:
            raise ValueError(f"{key}: {value!r} is not lin_<number>") from None
        return lambda progress_remaining: progress_remaining * start
    return value


def _atomic_write(path: Path, write) -> None:
    """``write(tmp)`` into a temporary file beside ``path`` (same suffix), then rename it over."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def make_vec(
    env_id: str,
    n_envs: int,
    env_kwargs: dict[str, Any],
    seed: int,
    normalize: bool,
    training: bool,
    gamma: float = 0.99,
    residual: str | None = None,
    residual_scale: float = 0.25,
):
    """The native vector env as an SB3 VecEnv (optionally VecNormalize'd), seeded; with
    ``residual`` (``BASELINE[:MODEL_ERROR]``) its actions are residuals on that baseline."""
    import gymnasium as gym
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    import armgym.envs  # noqa: F401
    from armgym.envs.sb3 import SB3VecEnv

    venv = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", **env_kwargs)
    if residual:
        from armgym.agents.residual import ResidualVectorEnv, parse_residual

        name, error = parse_residual(residual)
        venv = ResidualVectorEnv(venv, name, error, residual_scale)
    vec = SB3VecEnv(venv)
    vec.seed(seed)
    vec = VecMonitor(vec)  # episode returns and lengths for SB3's logs and EvalCallback
    if normalize:
        vec = VecNormalize(vec, norm_obs=True, norm_reward=training, training=training, gamma=gamma)
    return vec


def train(args: TrainArgs, callbacks: Sequence[Any] = ()) -> Path:
    """Train and save a run; returns the run folder.

    ``callbacks``: more SB3 callbacks (a sweep's reporting, for one). With ``args.resume`` the
    model and normalisation statistics of that folder continue to ``args.timesteps`` in all."""
    from stable_baselines3.common.callbacks import EvalCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.noise import NormalActionNoise

    robot = args.robot or args.env_kwargs.get("robot")
    params = load_hyperparameters(args.algo, args.env, args.config, robot, residual=bool(args.residual))
    params.update(args.hyperparameters)
    env_kwargs = {**(params.get("env_kwargs") or {}), **args.env_kwargs}
    if args.robot:
        env_kwargs["robot"] = args.robot
    n_envs = int(args.n_envs or params.get("n_envs", 8))
    normalize = bool(params.get("normalize", False))
    name = f"{args.algo}_{args.env.split('/')[-1]}_{args.seed}"
    run = Path(args.out) if args.out else Path("runs") / name
    if run.exists() and any(run.iterdir()):
        if not args.force:
            raise FileExistsError(f"run folder {run} exists; pass --force to overwrite it")
        shutil.rmtree(run)
    run.mkdir(parents=True, exist_ok=True)
    resolved = {
        "algo": args.algo,
        "env": args.env,
        "env_kwargs": env_kwargs,
        "seed": args.seed,
        "timesteps": args.timesteps,
        "n_envs": n_envs,
        "hyperparameters": params,
    }
    scale = None
    if args.residual:
        from armgym.agents.residual import DEFAULT_SCALE, parse_residual
        from armgym.envs import checks

        parse_residual(args.residual)  # a bad spec fails before the run folder fills
        given = args.residual_scale if args.residual_scale is not None else params.get("residual_scale")
        scale = checks.positive("residual scale", DEFAULT_SCALE if given is None else given, high=2.0)
        resolved["residual"] = {"baseline": args.residual, "scale": scale}
    _atomic_write(
        run / "config.yaml", lambda tmp: Path(tmp).write_text(yaml.safe_dump(resolved, sort_keys=False))
    )

    gamma = float(params.get("gamma", 0.99))
    residual = (args.residual, scale)
    env = make_vec(args.env, n_envs, env_kwargs, args.seed, normalize, True, gamma, *residual)
    cls = algorithm_class(args.algo)
    if args.resume:
        model = cls.load(Path(args.resume) / "model.zip", env=env, device="cpu")
        if (Path(args.resume) / "replay_buffer.pkl").exists():  # an off-policy algorithm's memory
            model.load_replay_buffer(Path(args.resume) / "replay_buffer.pkl")
        if normalize:
            with open(Path(args.resume) / "vecnormalize.pkl", "rb") as fh:  # our own checkpoint
                saved = pickle.load(fh)
            env.obs_rms, env.ret_rms = saved.obs_rms, saved.ret_rms
    else:
        algo_kwargs = {k: _schedule(k, v) for k, v in params.items() if k not in RUN_KEYS}
        if args.algo == "td3" and params.get("action_noise_std"):
            n = env.action_space.shape[0]
            noise = params["action_noise_std"] * np.ones(n)
            algo_kwargs["action_noise"] = NormalActionNoise(np.zeros(n), noise)
        model = cls(
            params.get("policy", "MlpPolicy"),
            env,
            seed=args.seed,
            verbose=0,
            policy_kwargs=params.get("policy_kwargs") or {},
            **algo_kwargs,
        )
    model.set_logger(configure(str(run), ["csv", "tensorboard"]))
    callback = list(callbacks)
    if args.eval_freq > 0:
        n_eval = min(args.eval_episodes, 16)
        eval_env = make_vec(
            args.env, n_eval, env_kwargs, args.seed + 10_000, normalize, False, gamma, *residual
        )
        if normalize:
            eval_env.obs_rms = env.obs_rms  # evaluate with the statistics being learned
        callback.append(
            EvalCallback(
                eval_env,
                n_eval_episodes=args.eval_episodes,
                eval_freq=max(args.eval_freq // n_envs, 1),
                log_path=str(run / "eval"),
                best_model_save_path=None,
                deterministic=True,
                verbose=0,
            )
        )
    try:
        model.learn(
            total_timesteps=args.timesteps - model.num_timesteps,
            callback=callback,
            progress_bar=args.progress_bar,
            reset_num_timesteps=not args.resume,
        )
    except (KeyboardInterrupt, Exception):  # keep what was learned, then let the caller know
        save_run(model, env if normalize else None, run, "checkpoint.zip")
        raise
    save_run(model, env if normalize else None, run, "model.zip")
    for vec in [env] + [c.eval_env for c in callback if isinstance(c, EvalCallback)]:
        vec.close()
    return run


def save_run(model, normalizer, folder: Path, name: str = "model.zip") -> None:
    """``folder/name`` and, when normalising, ``folder/vecnormalize.pkl``, each written atomically."""
    _atomic_write(folder / name, model.save)  # the temporary name ends in .zip: SB3 writes it as given
    if normalizer is not None:
        _atomic_write(folder / "vecnormalize.pkl", normalizer.save)


def algorithm_class(algo: str) -> Any:
    """The SB3 class of a name in :data:`ALGOS` (SB3 imported only when asked)."""
    from stable_baselines3 import PPO, SAC, TD3

    return {"ppo": PPO, "sac": SAC, "td3": TD3}[algo]


#: the env kwargs that say what an action means (their defaults: :func:`actuation_defaults`): a
#: policy trained with one set refuses an env made with another (the action Box is the same)
ACTUATION = ("control", "gravity_compensation", "pd_bandwidth")


def actuation_defaults() -> dict[str, Any]:
    """The envs' defaults of :data:`ACTUATION` (the physics imported only when asked: the CLI
    builds its parser from this module without loading numba)."""
    from armgym.envs.physics import PD_BANDWIDTH

    return {"control": "torque", "gravity_compensation": False, "pd_bandwidth": PD_BANDWIDTH}


def _actuation_default(key: str) -> Any:
    return field(default_factory=lambda: actuation_defaults()[key])


@dataclass
class TrainedPolicy:
    """A saved run as a batched policy with SB3's ``predict`` signature (observations normalised
    with the run's statistics)."""

    model: Any
    normalizer: Any | None
    residual: dict[str, Any] | None = None  # {"baseline": "NAME[:ERR]", "scale": s} of a residual run
    # what its actions mean: the env's control mode, and whether that env added g(q) to its PD law
    control: str = _actuation_default("control")
    gravity_compensation: bool = _actuation_default("gravity_compensation")
    pd_bandwidth: float = _actuation_default("pd_bandwidth")  # [rad/s] of its PD gains

    @property
    def actuation(self) -> dict[str, Any]:
        """The env kwargs that say what the policy's actions mean (:data:`ACTUATION`), as it was
        trained: evaluate it on an env made with them."""
        return {key: getattr(self, key) for key in ACTUATION}

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = self.normalizer.normalize_obs(observation) if self.normalizer is not None else observation
        return self.model.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)

    def for_env(self, venv: Any) -> Any:
        """The policy to run on ``venv``: itself, or for a residual run the baseline built on
        ``venv`` plus this policy's scaled residual (:class:`armgym.agents.residual.ResidualPolicy`).
        ``ValueError`` if ``venv``'s :attr:`actuation` (control mode, gravity compensation) is not
        the one the policy was trained with (the action spaces are the same Box, so nothing else
        would notice)."""
        physics = getattr(getattr(getattr(venv, "unwrapped", venv), "task", None), "physics", None)
        if physics is not None:  # None: not an armgym env, nothing to check
            for key, trained in self.actuation.items():
                if getattr(physics, key) != trained:
                    raise ValueError(
                        f"this policy was trained with {key}={trained!r}; evaluate it on an env made with"
                        f" {key}={trained!r}, not {getattr(physics, key)!r}"
                    )
        if not self.residual:
            return self
        from armgym.agents.baselines import baseline_class
        from armgym.agents.residual import ResidualPolicy, parse_residual

        name, error = parse_residual(self.residual["baseline"])
        return ResidualPolicy(baseline_class(name)(venv, model_error=error), self, self.residual["scale"])


def load_run(run: str | Path) -> tuple[TrainedPolicy, dict[str, Any]]:
    """The policy and resolved config of a run folder (``model.zip``, else ``checkpoint.zip``)."""
    run = Path(run)
    config = yaml.safe_load((run / "config.yaml").read_text())
    path = run / "model.zip" if (run / "model.zip").exists() else run / "checkpoint.zip"
    if not path.exists():
        raise FileNotFoundError(f"{run} has neither model.zip nor checkpoint.zip")
    model = algorithm_class(config["algo"]).load(path, device="cpu")
    normalizer = None
    if (run / "vecnormalize.pkl").exists():
        with open(run / "vecnormalize.pkl", "rb") as fh:  # a pickle: trusted runs only
            normalizer = pickle.load(fh)
        normalizer.training = False
    return TrainedPolicy(model, normalizer, config.get("residual"), **trained_actuation(config)), config


def trained_actuation(config: dict[str, Any]) -> dict[str, Any]:
    """The :data:`ACTUATION` of a run's resolved config (its env kwargs, else the envs'
    defaults): what :class:`TrainedPolicy` needs to know of the env it learned on."""
    env_kwargs = config.get("env_kwargs") or {}
    return {key: env_kwargs.get(key, default) for key, default in actuation_defaults().items()}
