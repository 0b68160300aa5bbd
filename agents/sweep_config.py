"""Sweep files (``configs/sweeps/*.yaml``): the grid of an ``armgym sweep``, read and checked.

A sweep file has these keys (only ``envs`` and ``agents`` are required)::

    name: benchmark                 # label of the sweep (default: the file's stem)
    envs:                           # env id -> env kwargs, the same for training and evaluation
      armgym/Reach-v0: {}
    robots: [two_link_planar]       # library names or robot-file paths; null: the env's default robot
    agents:                         # what runs on every (env, robot):
      - ppo                         #   a training algorithm (configs/training/ppo.yaml) ...
      - osc_ct                      #   ... or an analytic baseline (armgym.agents.baselines.BASELINES)
      - {name: ppo_lr3e-4, algo: ppo, hyperparameters: {learning_rate: 0.0003}, config: my.yaml}
      - {name: ppo_residual, algo: ppo, residual: "osc_ct:0.3", residual_scale: 0.25}  # residual RL
                                    #   (scale default: the config's ENV_ID+residual section, else 0.25)
      - {name: clik_pinv, baseline: clik_ct, kwargs: {method: pseudo_inverse}}
      - {name: mine, baseline: "my_package.controllers:MyController"}   # module:attribute
    model_errors: [0.0, 0.3]        # baselines only: relative model errors (one trial each)
    seeds: [0, 1, 2, 3, 4]          # training seeds (one trial each)
    budget:
      timesteps: 6000000            # env steps per training, or {env id: steps}, where a key
                                    #   ENV_ID@ROBOT (a name of robots) sets one robot's budget
      eval_every: 300000            # env steps between held-out evaluations (learning curves)
    evaluation:                     # the same episodes for every policy of the sweep
      seeds: [1000000, 1001000]     # block seeds: block s runs the episodes seeded s .. s+episodes-1
      episodes: 16
      metric: null                  # headline: success; Track rms_error_median, Contact force_error_median
    resources: {cpus_per_trial: 1, max_concurrent: null}
    retries: {max_failures: 2}      # reruns of a failed trial (from its last checkpoint)
    report: {reps: 10000, seed: 0}  # bootstrap replications and their seed
    search:                         # optional: Optuna search with ASHA early stopping, one agent
      agent: ppo
      num_samples: 8
      space: {learning_rate: {loguniform: [0.0001, 0.003]}, n_epochs: {choice: [5, 10]}}
      asha: {grace_period: 500000, reduction_factor: 2}   # env steps; needs budget.eval_every > 0

The training YAML's ``env_kwargs`` (reward shaping, e.g. a success bonus) apply to training
only; every policy is evaluated on the sweep's ``envs`` kwargs, so sweep agents cannot set
``env_kwargs`` among their hyperparameters. The one exception is what an action means: a trained
policy is evaluated with the ``control``, ``gravity_compensation`` and ``pd_bandwidth`` it learned
with (:data:`armgym.agents.training.ACTUATION`; the PUMA's and the Panda's Reach sections set the
first two), the baselines with the sweep's (torque control).

Unknown keys and values of the wrong type are errors that name the file and the key.
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from armgym.agents.evaluation import METRIC_GOALS
from armgym.agents.training import ALGOS, load_hyperparameters
from armgym.configs import read

#: the headline metric of an env id where it is not ``success``: on Track the median over the
#: held-out episodes (``armgym.agents.evaluation``: the mean is mostly paths out of reach), on
#: Contact the median RMS normal-force error, the quantity a force controller regulates
DEFAULT_METRIC = {"armgym/Track-v0": "rms_error_median", "armgym/Contact-v0": "force_error_median"}
SPACE_KINDS = ("uniform", "loguniform", "choice", "randint")


class SweepError(ValueError):
    """A sweep file that cannot be run: the message names the file and the key."""


@dataclass(frozen=True)
class Agent:
    """One agent of the grid: a training algorithm (``algo``) or an analytic baseline."""

    name: str
    algo: str | None = None  # ppo | sac | td3
    baseline: str | None = None  # a BASELINES name or module:attribute
    hyperparameters: dict[str, Any] = field(default_factory=dict)
    config: str | None = None  # zoo-layout hyperparameter file; default configs/training/<algo>.yaml
    kwargs: dict[str, Any] = field(default_factory=dict)  # baseline constructor keywords
    residual: str | None = None  # training agents: BASELINE[:MODEL_ERROR] the policy is a residual on
    residual_scale: float | None = None  # None: the training config's, else 0.25

    @property
    def trains(self) -> bool:
        return self.algo is not None


@dataclass(frozen=True)
class Search:
    agent: str
    num_samples: int
    space: dict[str, dict[str, list]]
    grace_period: int
    reduction_factor: int


@dataclass(frozen=True)
class Sweep:
    """A checked sweep file. :meth:`trials` expands its grid."""

    name: str
    envs: dict[str, dict[str, Any]]
    robots: tuple[str | None, ...]
    agents: tuple[Agent, ...]
    model_errors: tuple[float, ...] = (0.0,)
    seeds: tuple[int, ...] = (0,)
    timesteps: dict[str, int] = field(default_factory=dict)
    eval_every: int = 0
    eval_seeds: tuple[int, ...] = (1_000_000,)
    eval_episodes: int = 16
    metric: str | None = None
    cpus_per_trial: float = 1.0
    max_concurrent: int | None = None
    max_failures: int = 2
    reps: int = 10_000
    report_seed: int = 0
    search: Search | None = None
    source: dict[str, Any] = field(default_factory=dict)  # the file's content, for the record

    def metric_of(self, env_id: str) -> str:
        """The headline metric of an env: ``evaluation.metric`` or the env's default."""
        return self.metric or DEFAULT_METRIC.get(env_id, "success")

    def timesteps_of(self, env_id: str, robot: str | None) -> int:
        """The training budget [env steps] on ``env_id`` with ``robot``: its ``ENV_ID@ROBOT``
        entry, else the env's."""
        return _budget(self.timesteps, env_id, robot)

    def trials(self) -> list[dict[str, Any]]:
        """One dict per trial (JSON-able): id, env, env_kwargs, robot, agent fields, seed or
        model_error, timesteps. Ids are stable across runs of the same file."""
        out = []
        for env_id, env_kwargs in self.envs.items():
            for robot in self.robots:
                for agent in self.agents:
                    if agent.trains:
                        variants = [{"seed": s, "model_error": None} for s in self.seeds]
                    else:
                        variants = [{"seed": None, "model_error": e} for e in self.model_errors]
                    for v in variants:
                        out.append(
                            {
                                "env": env_id,
                                "env_kwargs": env_kwargs,
                                "robot": robot,
                                "agent": agent.name,
                                "algo": agent.algo,
                                "baseline": agent.baseline,
                                "hyperparameters": agent.hyperparameters,
                                "config": agent.config,
                                "kwargs": agent.kwargs,
                                "timesteps": self.timesteps_of(env_id, robot) if agent.trains else 0,
                                **v,
                            }
                        )
                        if agent.residual:  # only then: the ids of other trials stay as they were
                            out[-1].update(residual=agent.residual)
                            if agent.residual_scale is not None:
                                out[-1].update(residual_scale=agent.residual_scale)
        for t in out:
            t["id"] = trial_id(t)
        return out

    def settings(self) -> dict[str, Any]:
        """What every trial shares: the evaluation episodes, the reporting interval, threads."""
        return {
            "eval_seeds": list(self.eval_seeds),
            "eval_episodes": self.eval_episodes,
            "eval_every": self.eval_every,
            "cpus_per_trial": self.cpus_per_trial,
        }


def _budget(timesteps: dict[str, int], env_id: str, robot: str | None) -> int:
    return timesteps.get(f"{env_id}@{robot}", timesteps.get(env_id, 0))


def trial_id(t: dict[str, Any]) -> str:
    """A readable, file-name-safe id: env, robot, agent, seed or model error, and a short hash
    of everything else (env kwargs, hyperparameters), so distinct trials never share a folder."""
    parts = [t["env"].split("/")[-1], Path(t["robot"]).stem if t["robot"] else "default", t["agent"]]
    parts.append(f"seed{t['seed']}" if t["seed"] is not None else f"err{t['model_error']:g}")
    digest = hashlib.sha1(json.dumps(t, sort_keys=True, default=str).encode()).hexdigest()[:6]
    return re.sub(r"[^A-Za-z0-9_.+-]", "_", "__".join(parts)) + f"__{digest}"


# -- reading -------------------------------------------------------------------------------------

_TOP = {
    "name",
    "envs",
    "robots",
    "agents",
    "model_errors",
    "seeds",
    "budget",
    "evaluation",
    "resources",
    "retries",
    "report",
    "search",
}


def load_sweep(name_or_path: str | Path) -> Sweep:
    """A sweep from ``configs/sweeps/NAME.yaml`` or a path; :class:`SweepError` names the key."""
    text, label = read("sweeps", name_or_path)
    data = yaml.safe_load(text)
    return parse_sweep(data, label, default_name=Path(label).stem)


def parse_sweep(data: Any, label: str = "sweep", default_name: str = "sweep") -> Sweep:
    """Check a sweep file's content (see the module docstring for the keys)."""
    c = _Checker(label)
    data = c.mapping(data, "", _TOP, required=("envs", "agents"))
    envs = {}
    for env_id, kwargs in c.mapping(data["envs"], "envs").items():
        c.check(
            isinstance(env_id, str) and env_id.startswith("armgym/"), f"envs.{env_id}", "an armgym env id"
        )
        envs[env_id] = c.mapping(kwargs or {}, f"envs.{env_id}")
    c.check(len(envs) > 0, "envs", "at least one env id")
    robots = tuple(c.sequence(data.get("robots", [None]), "robots", (str, type(None))))
    agents = tuple(_agent(c, a, f"agents[{i}]") for i, a in enumerate(c.sequence(data["agents"], "agents")))
    for i, a in enumerate(agents):  # a law made for some tasks only (force_ct: Contact)
        if a.baseline is not None:
            from armgym.agents.baselines import baseline_class

            tasks = getattr(baseline_class(a.baseline), "tasks", None)
            wrong = [e for e in envs if tasks is not None and e not in tasks]
            c.check(
                not wrong, f"agents[{i}].baseline", f"a law for these envs ({a.baseline} runs on {tasks})"
            )
    names = [a.name for a in agents]
    dup = sorted({n for n in names if names.count(n) > 1})
    c.check(not dup, "agents", f"distinct names (repeated: {dup})")
    model_errors = tuple(
        float(e) for e in c.sequence(data.get("model_errors", [0.0]), "model_errors", (int, float))
    )
    for e in model_errors:
        c.check(-1 < e < 10, "model_errors", f"relative errors in (-1, 10), got {e}")
    seeds = tuple(c.sequence(data.get("seeds", [0]), "seeds", int))
    c.check(len(set(seeds)) == len(seeds), "seeds", "distinct seeds")

    budget = c.mapping(data.get("budget", {}), "budget", {"timesteps", "eval_every"})
    steps = budget.get("timesteps", 50_000)
    if isinstance(steps, dict):
        per_robot = {f"{e}@{r}" for e in envs for r in robots if r is not None}
        unknown = set(steps) - set(envs) - per_robot
        c.check(
            not unknown,
            "budget.timesteps",
            f"env ids of the sweep or ENV_ID@ROBOT with a robot of robots (unknown: {sorted(unknown)})",
        )
        missing = {e for e in envs for r in robots if e not in steps and f"{e}@{r}" not in steps}
        c.check(
            not missing or not any(a.trains for a in agents),
            "budget.timesteps",
            f"a value for {sorted(missing)} (or for each of its robots)",
        )
        timesteps = {k: c.integer(v, f"budget.timesteps.{k}", 1) for k, v in steps.items()}
    else:
        timesteps = dict.fromkeys(envs, c.integer(steps, "budget.timesteps", 1))
    eval_every = c.integer(budget.get("eval_every", 0), "budget.eval_every", 0)

    ev = c.mapping(data.get("evaluation", {}), "evaluation", {"seeds", "episodes", "metric"})
    eval_seeds = tuple(c.sequence(ev.get("seeds", [1_000_000]), "evaluation.seeds", int))
    c.check(len(eval_seeds) > 0, "evaluation.seeds", "at least one seed")
    episodes = c.integer(ev.get("episodes", 16), "evaluation.episodes", 1)
    metric = ev.get("metric")
    c.check(metric is None or metric in METRIC_GOALS, "evaluation.metric", f"one of {sorted(METRIC_GOALS)}")
    for s in eval_seeds:  # held out: no training env is seeded with an evaluation episode's seed
        c.check(
            all(s > t + 100_000 for t in seeds),
            "evaluation.seeds",
            "seeds above every training seed + 100000",
        )

    res = c.mapping(data.get("resources", {}), "resources", {"cpus_per_trial", "max_concurrent"})
    cpus = res.get("cpus_per_trial", 1)
    c.check(
        isinstance(cpus, int | float) and not isinstance(cpus, bool) and cpus > 0,
        "resources.cpus_per_trial",
        "a number > 0",
    )
    max_conc = res.get("max_concurrent")
    if max_conc is not None:
        max_conc = c.integer(max_conc, "resources.max_concurrent", 1)
    retries = c.mapping(data.get("retries", {}), "retries", {"max_failures"})
    max_failures = c.integer(retries.get("max_failures", 2), "retries.max_failures", 0)
    rep = c.mapping(data.get("report", {}), "report", {"reps", "seed"})
    reps = c.integer(rep.get("reps", 10_000), "report.reps", 100)
    report_seed = c.integer(rep.get("seed", 0), "report.seed", 0)

    search = None
    if data.get("search") is not None:
        budget_of = (eval_every, max(_budget(timesteps, e, r) for e in envs for r in robots))
        search = _search(c, data["search"], agents, envs, robots, seeds, budget_of)
    name = data.get("name", default_name)
    c.check(isinstance(name, str) and name != "", "name", "a non-empty string")
    return Sweep(
        name=name,
        envs=envs,
        robots=robots,
        agents=agents,
        model_errors=model_errors,
        seeds=seeds,
        timesteps=timesteps,
        eval_every=eval_every,
        eval_seeds=eval_seeds,
        eval_episodes=episodes,
        metric=metric,
        cpus_per_trial=float(cpus),
        max_concurrent=max_conc,
        max_failures=max_failures,
        reps=reps,
        report_seed=report_seed,
        search=search,
        source=data,
    )


def _agent(c: _Checker, a: Any, key: str) -> Agent:
    from armgym.agents.baselines import baseline_class

    if isinstance(a, str):
        a = {"algo": a} if a in ALGOS else {"baseline": a}
    a = c.mapping(
        a,
        key,
        {"name", "algo", "baseline", "hyperparameters", "config", "kwargs", "residual", "residual_scale"},
    )
    c.check(("algo" in a) != ("baseline" in a), key, "exactly one of 'algo' and 'baseline'")
    if "algo" in a:
        c.check(a["algo"] in ALGOS, f"{key}.algo", f"one of {ALGOS}")
        c.check("kwargs" not in a, f"{key}.kwargs", "baselines only (training agents take 'hyperparameters')")
        hyper = c.mapping(a.get("hyperparameters", {}), f"{key}.hyperparameters")
        c.check(
            "env_kwargs" not in hyper,
            f"{key}.hyperparameters.env_kwargs",
            "no env kwargs here: the sweep's envs section sets them, the same for every policy",
        )
        known = _hyperparameter_keys(a["algo"], a.get("config"))
        unknown = set(hyper) - known
        c.check(
            not unknown,
            f"{key}.hyperparameters",
            f"keys of the {a['algo']} config (unknown: {sorted(unknown)}; known: {sorted(known)})",
        )
        residual, scale = a.get("residual"), a.get("residual_scale")
        if residual is not None:
            from armgym.agents.residual import parse_residual

            try:
                parse_residual(residual)
            except ValueError as err:
                c.fail(f"{key}.residual", f"BASELINE[:MODEL_ERROR] ({err})")
        c.check(
            scale is None
            or (isinstance(scale, int | float) and not isinstance(scale, bool) and 0 < scale <= 2),
            f"{key}.residual_scale",
            "a number in (0, 2]",
        )
        return Agent(
            a.get("name", a["algo"]),
            algo=a["algo"],
            hyperparameters=hyper,
            config=a.get("config"),
            residual=residual,
            residual_scale=None if scale is None else float(scale),
        )
    b = a["baseline"]
    c.check(isinstance(b, str), f"{key}.baseline", "a string")
    try:
        baseline_class(b)
    except ValueError as err:
        c.fail(f"{key}.baseline", f"a training algorithm of {ALGOS} or a baseline ({err})")
    for k in ("hyperparameters", "config", "residual", "residual_scale"):
        c.check(k not in a, f"{key}.{k}", "training agents only")
    kwargs = c.mapping(a.get("kwargs", {}), f"{key}.kwargs")
    c.check("model_error" not in kwargs, f"{key}.kwargs.model_error", "set by model_errors, not here")
    return Agent(a.get("name", b.split(":")[-1]), baseline=b, kwargs=kwargs)


def _hyperparameter_keys(algo: str, config: str | None) -> set[str]:
    """The keys a training config may set: what the algorithm's YAML sets in ``default``, plus the
    constructor arguments of the SB3 class (gSDE, target_kl, ... need not appear in the file)."""
    import inspect

    from armgym.agents.training import RUN_KEYS, algorithm_class

    keys = set(load_hyperparameters(algo, "", config)) | RUN_KEYS
    keys |= set(inspect.signature(algorithm_class(algo).__init__).parameters) - {"self", "env", "seed"}
    return keys


def _search(
    c: _Checker, s: Any, agents: tuple[Agent, ...], envs: dict, robots: tuple, seeds: tuple, budget: tuple
) -> Search:
    s = c.mapping(s, "search", {"agent", "num_samples", "space", "asha"}, required=("agent", "space"))
    by_name = {a.name: a for a in agents}
    c.check(
        s["agent"] in by_name and by_name[s["agent"]].trains,
        "search.agent",
        f"a training agent of 'agents' ({sorted(by_name)})",
    )
    c.check(
        len(envs) == 1 and len(robots) == 1 and len(agents) == 1 and len(seeds) == 1,
        "search",
        "a grid of one env, one robot, one agent (the searched one) and one seed",
    )
    agent = by_name[s["agent"]]
    known = _hyperparameter_keys(agent.algo, agent.config)
    space = {}
    for k, spec in c.mapping(s["space"], "search.space").items():
        c.check(k in known, f"search.space.{k}", f"a key of the {agent.algo} config (known: {sorted(known)})")
        spec = c.mapping(spec, f"search.space.{k}", set(SPACE_KINDS))
        c.check(len(spec) == 1, f"search.space.{k}", f"one of {SPACE_KINDS}")
        kind, values = next(iter(spec.items()))
        values = c.sequence(values, f"search.space.{k}.{kind}")
        if kind != "choice":
            c.check(
                len(values) == 2
                and all(isinstance(v, int | float) for v in values)
                and values[0] < values[1],
                f"search.space.{k}.{kind}",
                "[low, high] with low < high",
            )
        c.check(kind != "loguniform" or values[0] > 0, f"search.space.{k}.loguniform", "low > 0")
        space[k] = {kind: list(values)}
    c.check(len(space) > 0, "search.space", "at least one key")
    asha = c.mapping(s.get("asha", {}), "search.asha", {"grace_period", "reduction_factor"})
    eval_every, timesteps = budget
    c.check(eval_every > 0, "budget.eval_every", "> 0 with a search (ASHA compares the held-out reports)")
    grace = c.integer(asha.get("grace_period", eval_every), "search.asha.grace_period", 1)
    c.check(
        eval_every <= grace <= timesteps,
        "search.asha.grace_period",
        f"between budget.eval_every ({eval_every}) and the timesteps ({timesteps})",
    )
    return Search(
        agent=s["agent"],
        num_samples=c.integer(s.get("num_samples", 8), "search.num_samples", 1),
        space=space,
        grace_period=grace,
        reduction_factor=c.integer(asha.get("reduction_factor", 2), "search.asha.reduction_factor", 2),
    )


class _Checker:
    """Small helpers that raise :class:`SweepError` naming the file and the key."""

    def __init__(self, label: str) -> None:
        self.label = label

    def fail(self, key: str, expected: str) -> None:
        raise SweepError(f"{self.label}: {key or 'the file'}: expected {expected}")

    def check(self, ok: bool, key: str, expected: str) -> None:
        if not ok:
            self.fail(key, expected)

    def mapping(
        self, v: Any, key: str, allowed: set[str] | None = None, required: tuple[str, ...] = ()
    ) -> dict[str, Any]:
        self.check(isinstance(v, dict), key, "a mapping")
        if allowed is not None:
            unknown = sorted(set(v) - allowed, key=str)
            if unknown:
                where = f"{key}.{unknown[0]}" if key else str(unknown[0])
                raise SweepError(f"{self.label}: {where}: unknown key; allowed: {sorted(allowed)}")
        for r in required:
            self.check(r in v, f"{key}.{r}" if key else r, "this key (required)")
        return v

    def sequence(self, v: Any, key: str, types: type | tuple[type, ...] | None = None) -> list:
        self.check(isinstance(v, list), key, "a list")
        if types is not None:
            for i, x in enumerate(v):
                bad = isinstance(x, bool) or not isinstance(x, types)
                self.check(not bad, f"{key}[{i}]", f"{_names(types)}, got {x!r}")
        return v

    def integer(self, v: Any, key: str, low: int) -> int:
        ok = isinstance(v, int) and not isinstance(v, bool) and v >= low
        self.check(ok, key, f"an integer >= {low}, got {v!r}")
        return int(v)


def _names(types: type | tuple[type, ...]) -> str:
    types = types if isinstance(types, tuple) else (types,)
    return " or ".join("null" if t is type(None) else t.__name__ for t in types)
