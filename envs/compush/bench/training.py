"""Training a stable-baselines3 agent on ComPush: the recipe's arguments, its training-only reward penalties, its run.

:func:`train` is what ``baselines/train_sb3.py`` runs (its docstring says what a run writes);
:mod:`compush.bench.runs` scores a saved run on another env id. Everything that imports
stable-baselines3 does so inside a function, so this module imports without it.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import math
import sys
import time
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from compush._core import OBS_NAMES
from compush.bench.boards import RECIPE_FIELDS, recipe_of, recipe_parts
from compush.bench.suite import run_suite, scored_error, summarize
from compush.env.single import heading_change_action, heading_deadband
from compush.sim.scenario import ENV_IDS, load_scenario


def _arg(default: Any, *, help: str) -> Any:
    """A field of :class:`Args`: its default and its --help text."""
    return field(default=default, metadata={"help": help})


@dataclass
class Args:
    """Command-line arguments: one flag per field (``--total-timesteps`` for ``total_timesteps``),
    each with its help text."""

    env_id: str = _arg(
        "ComPush-v1",
        help=("registered env id (ComPush-v1, ComPushLab-v1; the v0 ids reproduce the v0 leaderboard)"),
    )
    algo: str = _arg("ppo", help="ppo, sac, or recurrent-ppo (needs sb3-contrib; the task needs memory)")
    total_timesteps: int = _arg(200_000, help="environment steps to train for")
    seed: int = _arg(0, help="seed of the training envs, the networks and the scores' bootstrap CIs")
    num_envs: int = _arg(8, help="parallel environments (the native vector env)")
    eval_episodes: int = _arg(50, help="episodes of the final evaluation")
    eval_seed: int = _arg(
        10_000,
        help=(
            "first seed of the evaluation suite (episode k is reset with eval_seed + k): the same for every "
            "training seed, so that all runs are scored on the CoMs compare.py scores the built-in agents on; "
            "training resets are seeded from --seed, far below it"
        ),
    )
    run_dir: str = _arg("runs", help="where run directories are created")
    learning_rate: float = _arg(3e-4, help="optimizer step size")
    anneal_lr: bool = _arg(
        True,
        help=(
            "decay the step size linearly to 0 over the run (the final policy must hold a heading to within "
            "0.5 deg, which late large updates keep undoing)"
        ),
    )
    device: str = _arg("cpu", help="torch device; the policies are small, cpu is usually fastest")
    torch_threads: int = _arg(
        1,
        help=(
            "torch's intra-op threads (torch.set_num_threads) for the run: 1, as the protocol's commands train "
            "(OMP_NUM_THREADS=1). The policies are small, so more threads buy nothing, and two runs sharing 2 cores "
            "with torch's default of a thread per core each took 1850 s for 1M PPO steps on ComPush-v1, against "
            "about 220 s with one thread each"
        ),
    )
    train_tier: str = _arg(
        "",
        help=(
            "friction tier (floor.tier) of the training envs only, e.g. 'fast' (docs/physics.md): train on a "
            "cheaper solve of the same friction model and score on the env as registered; empty keeps the env's "
            "own tier in training too"
        ),
    )
    env_kwargs: dict[str, Any] = field(
        default_factory=dict,
        metadata={"help": 'extra env keyword arguments as JSON, e.g. \'{"task": {"phase_time_limit": 30}}\''},
    )
    dt_control: float = _arg(
        0.0,
        help=(
            "decision period [s] of training and evaluation (the scenario's timing.dt_control: a whole "
            "multiple of its dt_physics, 0.01 s, at most 1 s; the physics step is unchanged); 0, the "
            "default, keeps the registered env's own (0.02 s on ComPush-v1), so that the agent is scored "
            "on the env as registered. PPO learns there with these defaults (docs/results/v1/decision-period)"
        ),
    )
    gamma: float = _arg(0.995, help="discount factor (the runs of docs/results/v1 used it at 0.02, 0.1 and 0.25 s)")
    gae_lambda: float = _arg(0.95, help="GAE lambda (ppo, recurrent-ppo)")
    n_steps: int = _arg(512, help="rollout length per env per update (ppo, recurrent-ppo)")
    batch_size: int = _arg(512, help="minibatch size (ppo, recurrent-ppo, sac)")
    n_epochs: int = _arg(10, help="optimisation epochs per rollout (ppo, recurrent-ppo)")
    net_arch: str = _arg(
        "",
        help=(
            "widths of the hidden layers of the policy's and the value's networks, comma-separated (e.g. "
            "'64,64'); empty: SB3's default for the algorithm (64,64 for PPO, 256,256 for SAC, which on two "
            "cores makes SAC's updates most of its time)"
        ),
    )
    ent_coef: float = _arg(0.0, help="entropy bonus (ppo, recurrent-ppo)")
    use_sde: bool = _arg(
        True,
        help=(
            "state-dependent exploration (gSDE): the exploration noise is a function of the state, redrawn "
            "every sde_sample_freq steps, so a converged heading holds still, as the stop rule needs (0.5 deg "
            "over 3 s); independent Gaussian noise on every step never lets a phase end"
        ),
    )
    sde_sample_freq: int = _arg(
        -1,
        help=("steps between gSDE noise redraws; -1 redraws only at the start of each rollout"),
    )
    log_std_init: float = _arg(
        -5.0,
        help=(
            "initial log standard deviation of the exploration noise (per latent feature with gSDE). Small on "
            "purpose: the stop rule accepts a line only when the heading holds within 0.5 deg for 3 s, and "
            "with -2 or -3 the noise moved the heading by degrees, no phase ended during training, and PPO "
            "never learned to end one; the rotation penalty's signal is smooth in the heading, so little "
            "noise suffices"
        ),
    )
    rotation_penalty: float = _arg(
        0.1,
        help=(
            "weight of a training-only reward term, -w per radian the payload turns (-w*|rotation "
            "rate|*dt_control each decision, from observation entry 2): the env's reward says only at the end "
            "whether the lines were good, this one at every decision whether the heading is nearer the line "
            "of action, where the payload stops turning and the stop rule ends the phase. 0 trains on the "
            "env's reward alone; the evaluation always scores the env's own error, time and reward"
        ),
    )
    rotation_signal: str = _arg(
        "step",
        help=(
            "what the rotation penalty charges: 'step', the rotation rate over the last decision (observation "
            "entry 2; in the lab its noise, ~7 deg/s, swamps a slow turn, so the penalty barely changes with "
            "the heading), or 'window', the measured rotation over the stop rule's trailing window over its "
            "length (entry 1 / t_check: the mean rate over 3 s, with the noise of two samples), charged per "
            "decision like 'step'"
        ),
    )
    line_bonus: float = _arg(
        0.0,
        help=(
            "weight of a training-only reward credited on the step a phase ends, w*max(0, 1 - offset/(tol*D)) "
            "for a line the stop rule accepted (offset: the true CoM's distance from the line, D the payload's "
            "diameter; 0 for a phase that timed out): the env's reward judges the lines only at the episode's "
            "end, ~1000 decisions later, beyond what a discount of 0.995 sees. Privileged (the true CoM), as a "
            "reward may be; the policy still sees the public observation. 0: none"
        ),
    )
    heading_progress: float = _arg(
        0.0,
        help=(
            "weight of a training-only reward for each decision's progress of the heading towards the line "
            "through the true CoM, w*(|h - h*| - |h' - h*|) [rad], so that a phase pays w*(|h*| - |h_end - h*|): "
            "it says at once whether a heading change helped, where the env's reward says it ~1000 decisions "
            "later and the rotation penalty's signal drowns in the lab's rate noise. Privileged (the true CoM), "
            "as a reward may be; the policy still sees the public observation. 0: none"
        ),
    )
    line_bonus_tolerance: float = _arg(
        0.1,
        help="with --line-bonus: the line offset, as a fraction of the diameter, at which the bonus reaches 0",
    )
    heading_change_penalty: float = _arg(
        0.0,
        help=(
            "weight of a second training-only term, -w per radian the heading changes between decisions: the "
            "stop rule also needs the heading held within 0.5 deg for 3 s"
        ),
    )
    norm_obs: bool = _arg(
        False,
        help=(
            "VecNormalize the observations (the evaluation then uses the training's statistics, saved in "
            "vecnormalize.pkl beside model.zip). Off by default: the entries are already of order one, and "
            "the held-heading fraction, which rarely grows during noisy training, gets a tiny variance that "
            "blows up exactly when a deterministic policy holds a heading"
        ),
    )
    norm_reward: bool = _arg(
        True,
        help=("VecNormalize the rewards during training (the evaluation scores the env's reward)"),
    )
    heading_increment_deg: float = _arg(
        0.0,
        help=(
            "act in heading increments: the policy's action a in [-1, 1] moves the heading in force "
            "(observation entry 3) by a times this many degrees per decision, and the env gets the "
            "resulting heading (the evaluation wraps the model the same way, so the agent still maps "
            "public observations to the env's action). 0 (the default) acts in headings, as the env does. "
            "An increment policy holds a heading by acting 0, where a heading policy must give the same "
            "output to 0.5 deg while its observations drift"
        ),
    )
    heading_deadband: float = _arg(
        0.0,
        help=(
            "with --heading-increment-deg: the half-width of a dead band around action 0, as a fraction "
            "of the action range in [0, 1), inside which the heading holds exactly (outside it the "
            "increment grows from 0 to the full one at |a| = 1). 0 (the default): none. A Gaussian "
            "policy's mean is never exactly 0, and the stop rule wants a heading held to 0.5 deg for 3 s"
        ),
    )
    frame_stack: int = _arg(
        1,
        help=(
            "observations the policy sees at once, the newest last (SB3's VecFrameStack; the evaluation "
            "stacks the same way): 1 is the current observation alone; a few give a feed-forward policy a "
            "short memory, enough to average the rotation rate's noise in the lab"
        ),
    )
    checkpoint_every: int = _arg(
        100_000,
        help=(
            "environment steps between checkpoints (RUN/checkpoint: the latest only, what --resume continues "
            "from) and learning-curve points (RUN/curve.json); 0 takes neither"
        ),
    )
    curve_episodes: int = _arg(
        10,
        help=(
            "episodes of each learning-curve point (deterministic policy, the curve suite below); 0 draws no "
            "curve. Nothing is selected on it unless --keep-best: it shows how the run learned"
        ),
    )
    keep_best: bool = _arg(
        False,
        help=(
            "make the run's model the curve's best checkpoint (lowest IQM error on the curve suite, then most "
            "phases ended, then the earliest), as SB3's EvalCallback keeps a best model: model selection on "
            "held-out episodes of the training id (the curve must be on --env-id then). The last model is "
            "kept too, as last-model.zip; curve.json names the kept step"
        ),
    )
    curve_seed: int = _arg(
        20_000,
        help=(
            "first seed of the learning curve's suite (episode k is reset with curve_seed + k): a fixed suite, "
            "apart from the boards' seeds (from 10000) and the training's"
        ),
    )
    curve_env_id: str = _arg(
        "",
        help=(
            "env id the learning curve is measured on, as registered (with --env-kwargs); empty: --env-id. "
            "Name the scored id where training has its own (ComPushUnseen-v2 trains for ComPushUnseenTest-v2)"
        ),
    )
    resume: str = _arg(
        "",
        help=(
            "continue the run in this directory from its checkpoint, with the recipe in its args.json (give no "
            "other flag): the updates are those of the run never stopped (docs/protocol.md, section 11)"
        ),
    )


def parse_args(argv: list[str] | None = None, *, description: str | None = None) -> Args:
    """Args from the command line, one flag per dataclass field, with its help and default
    (``description`` heads ``--help``, as written)."""
    parser = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    for f in fields(Args):
        flag = "--" + f.name.replace("_", "-")
        default = _default(f)
        if f.name == "env_kwargs":
            parser.add_argument(flag, type=json.loads, default=default, help=_help(f))
        elif isinstance(default, bool):
            parser.add_argument(flag, type=_boolean, default=default, metavar="BOOL", help=_help(f))
        else:
            parser.add_argument(flag, type=type(default), default=default, help=_help(f))
    args = Args(**vars(parser.parse_args(argv)))
    try:
        increment_action(args.heading_increment_deg)
        deadband_of(args.heading_deadband)
    except ValueError as e:
        parser.error(str(e))
    if args.heading_deadband and not args.heading_increment_deg:
        parser.error(
            f"--heading-deadband {args.heading_deadband}: needs --heading-increment-deg (the band is one of increments)"
        )
    if not (math.isfinite(args.line_bonus) and args.line_bonus >= 0.0):
        parser.error(f"--line-bonus {args.line_bonus}: a finite weight >= 0")
    if args.net_arch:
        try:
            net_arch_of(args.net_arch)
        except ValueError as e:
            parser.error(str(e))
    if not (math.isfinite(args.heading_progress) and args.heading_progress >= 0.0):
        parser.error(f"--heading-progress {args.heading_progress}: a finite weight >= 0")
    if not (math.isfinite(args.line_bonus_tolerance) and args.line_bonus_tolerance > 0.0):
        parser.error(f"--line-bonus-tolerance {args.line_bonus_tolerance}: a finite fraction of the diameter > 0")
    if args.torch_threads < 1:
        parser.error(f"--torch-threads {args.torch_threads}: at least 1")
    if args.keep_best and not (args.curve_episodes and args.checkpoint_every):
        parser.error(
            "--keep-best: selects among the curve's checkpoints, so needs --curve-episodes and --checkpoint-every"
        )
    if args.keep_best and args.curve_env_id not in ("", args.env_id):
        parser.error(
            f"--keep-best with --curve-env-id {args.curve_env_id}: a model is selected on the training id "
            f"({args.env_id}) only, never on the id it is scored on"
        )
    for name in ("checkpoint_every", "curve_episodes"):
        if getattr(args, name) < 0:
            parser.error(f"--{name.replace('_', '-')} {getattr(args, name)}: at least 0")
    if args.resume:
        others = [f"--{f.name.replace('_', '-')}" for f in fields(Args)
                  if f.name != "resume" and getattr(args, f.name) != _default(f)]  # fmt: skip
        if others:
            parser.error(f"--resume continues the recipe in {args.resume}/args.json: drop {', '.join(others)}")
    return args


def _default(f: dataclasses.Field[Any]) -> Any:
    """A field's default: its value, or what its factory makes (every field of :class:`Args` has one)."""
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return f.default


def _help(f: dataclasses.Field[Any]) -> str:
    """A field's help text with its default, as --help prints it."""
    default = _default(f)
    shown = json.dumps(default) if isinstance(default, dict) else default
    return f"{f.metadata['help']} (default: {shown})".replace("%", "%%")


def _boolean(text: str) -> bool:
    """A command-line boolean: true/false, yes/no, 1/0, on/off."""
    value = text.strip().lower()
    if value in ("1", "true", "yes", "on"):
        return True
    if value in ("0", "false", "no", "off"):
        return False
    raise argparse.ArgumentTypeError(f"expected a boolean (true/false), got {text!r}")


def env_kwargs_of(args: Args) -> dict[str, Any]:
    """The env keyword arguments of training and evaluation: --env-kwargs with --dt-control
    (when > 0) set as ``timing.dt_control``."""
    kwargs = copy.deepcopy(args.env_kwargs)
    if args.dt_control > 0:
        timing = dict(kwargs.get("timing") or {})
        timing["dt_control"] = args.dt_control
        kwargs["timing"] = timing
    return kwargs


def training_env_kwargs(args: Args) -> dict[str, Any]:
    """The env keyword arguments of the training envs: :func:`env_kwargs_of` with --train-tier
    (when given) set as ``floor.tier``; the evaluation uses :func:`env_kwargs_of` alone."""
    kwargs = env_kwargs_of(args)
    if args.train_tier:
        floor = dict(kwargs.get("floor") or {})
        floor["tier"] = args.train_tier
        kwargs["floor"] = floor
    return kwargs


def net_arch_of(text: str) -> list[int]:
    """The hidden layer widths ``text`` names ('64,64'); a ValueError naming --net-arch otherwise."""
    try:
        widths = [int(part) for part in text.split(",")]
    except ValueError:
        widths = []
    if not widths or any(w < 1 for w in widths):
        raise ValueError(f"--net-arch {text!r}: comma-separated layer widths >= 1, e.g. 64,64")
    return widths


def deadband_of(deadband: float) -> float:
    """``deadband`` if it is a fraction of the action range in [0, 1); else a ValueError naming
    its flag."""
    try:
        return heading_deadband(deadband)
    except ValueError:
        raise ValueError(f"--heading-deadband {deadband!r}: a fraction of the action range in [0, 1)") from None


def increment_action(increment_deg: float) -> float:
    """A heading increment of ``increment_deg`` degrees in the env's action units; refuses a
    negative or non-finite one by its flag's name."""
    try:
        return heading_change_action(increment_deg)
    except ValueError:
        raise ValueError(f"--heading-increment-deg {increment_deg!r}: a finite number of degrees >= 0") from None


class IncrementAgent:
    """An agent whose action is a heading increment (as
    :class:`compush.integrations.sb3_wrappers.HeadingIncrements` trains it), as an agent that
    gives the env its heading: reads the heading in force from the raw observation, so it wraps
    anything with SB3's ``predict`` (a :class:`StackedAgent`, a model)."""

    def __init__(self, agent: Any, increment_deg: float, deadband: float = 0.0) -> None:
        self.agent = agent
        self.step = increment_action(increment_deg)
        self.deadband = deadband_of(deadband)

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> Any:
        import numpy as np

        from compush.integrations.sb3_wrappers import incremented_heading

        action, state = self.agent.predict(
            observation, state=state, episode_start=episode_start, deterministic=deterministic
        )
        heading = incremented_heading(observation, action, self.step, self.deadband)
        return heading.reshape(np.shape(action)), state


#: Index of the heading in force [rad] in the observation.
HEADING = OBS_NAMES.index("heading")


class StackedAgent:
    """An agent that sees the last ``n`` observations side by side, oldest first, as SB3's
    VecFrameStack hands them to a policy during training: zeros before an episode's first
    observation. Wraps anything with SB3's ``predict`` (a model, a :class:`NormalizedAgent`)."""

    def __init__(self, agent: Any, n: int) -> None:
        self.agent = agent
        self.n = n
        self.stack: Any = None

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> Any:
        import numpy as np

        obs = np.asarray(observation, dtype=np.float32)
        width = obs.shape[-1]
        rows = obs.reshape(-1, width)
        if self.stack is None or self.stack.shape[0] != rows.shape[0]:
            self.stack = np.zeros((rows.shape[0], width * self.n), dtype=np.float32)
        if episode_start is not None:
            self.stack[np.asarray(episode_start, dtype=bool).reshape(-1)] = 0.0
        self.stack = np.roll(self.stack, -width, axis=1)
        self.stack[:, -width:] = rows
        stacked = self.stack.reshape(*obs.shape[:-1], width * self.n)
        return self.agent.predict(stacked, state=state, episode_start=episode_start, deterministic=deterministic)


class NormalizedAgent:
    """A trained model behind the training's VecNormalize observation statistics, as an agent
    with SB3's ``predict`` for :func:`compush.bench.suite.run_suite` (which steps a raw env)."""

    def __init__(self, model: Any, vecnormalize: Any) -> None:
        self.model = model
        self.vecnormalize = vecnormalize

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> Any:
        obs = self.vecnormalize.normalize_obs(observation)
        return self.model.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)


def run_agent(model: Any, run: Path, statistics: str = "vecnormalize.pkl") -> Any:
    """A loaded model of the run in ``run`` as an agent of the raw env, wrapped as the run
    trained it (its args.json): behind its saved observation statistics (``statistics`` in the
    run: vecnormalize.pkl beside model.zip, last-vecnormalize.pkl beside last-model.zip; the
    normalisation applies to the stack, as VecNormalize over VecFrameStack did), seeing its
    stack of observations, acting in its heading increments."""
    import pickle

    config = json.loads((run / "args.json").read_text())
    agent: Any = model
    if config.get("norm_obs"):
        with (run / statistics).open("rb") as f:
            stats = pickle.load(f)  # SB3's VecNormalize, without the env it wrapped: only its statistics are used
        stats.training = False
        agent = NormalizedAgent(model, stats)
    stack = int(config.get("frame_stack", 1))
    if stack > 1:
        agent = StackedAgent(agent, stack)
    if config.get("heading_increment_deg"):
        deadband = float(config.get("heading_deadband", 0.0))
        agent = IncrementAgent(agent, float(config["heading_increment_deg"]), deadband)
    return agent


def make_model(args: Args, venv: Any) -> Any:
    """The SB3 model for ``args.algo``."""
    import stable_baselines3 as sb3

    common: dict[str, Any] = {
        "seed": args.seed,
        "device": args.device,
        "learning_rate": (lambda progress: progress * args.learning_rate) if args.anneal_lr else args.learning_rate,
        "gamma": args.gamma,
        "batch_size": args.batch_size,
        "use_sde": args.use_sde,
        "sde_sample_freq": args.sde_sample_freq,
        "policy_kwargs": {
            "log_std_init": args.log_std_init,
            **({"net_arch": net_arch_of(args.net_arch)} if args.net_arch else {}),
        },
        "verbose": 0,
    }
    on_policy: dict[str, Any] = {"n_steps": args.n_steps, "n_epochs": args.n_epochs, "gae_lambda": args.gae_lambda,
                 "ent_coef": args.ent_coef}  # fmt: skip
    if args.algo == "ppo":
        return sb3.PPO("MlpPolicy", venv, **on_policy, **common)
    if args.algo == "sac":
        return sb3.SAC("MlpPolicy", venv, learning_starts=1000, **common)
    if args.algo == "recurrent-ppo":
        try:
            from sb3_contrib import RecurrentPPO
        except ImportError:
            sys.exit("recurrent-ppo needs sb3-contrib: pip install sb3-contrib")
        return RecurrentPPO("MlpLstmPolicy", venv, **on_policy, **common)
    sys.exit(f"unknown --algo {args.algo!r}: ppo, sac or recurrent-ppo")


def make_run_dir(parent: Path, name: str) -> Path:
    """Creates and returns ``parent/name``, or ``parent/name-2``, ``-3``, ... when a run started in
    the same second took the name (two runs that differ only in other flags, say
    ``--dt-control``, started together): mkdir is the claim, so concurrent runs never share one."""
    parent.mkdir(parents=True, exist_ok=True)
    for k in range(1, 1000):
        run = parent / (name if k == 1 else f"{name}-{k}")
        try:
            run.mkdir()
        except FileExistsError:
            continue
        return run
    raise FileExistsError(f"{parent / name}: 999 runs of this name already exist")


def agent_label(
    algo: str,
    total_timesteps: int,
    env_kwargs: dict[str, Any],
    frame_stack: int = 1,
    train_tier: str = "",
    heading_increment_deg: float = 0.0,
    **recipe: Any,
) -> str:
    """A run's ``agent`` label: the recipe, not the seed (``compush compare`` puts the seeds of one
    recipe in one row, and says the decision period through the board when it is not the env's).
    ``recipe``: the other recipe fields (:data:`compush.bench.boards.RECIPE_FIELDS`), named where
    they differ from their defaults."""
    timing = env_kwargs.get("timing") or {}
    decision = f", decision every {timing['dt_control']} s" if "dt_control" in timing else ""
    stacked = f", {frame_stack} stacked observations" if frame_stack > 1 else ""
    tier = f", trained on the {train_tier} tier" if train_tier else ""
    increments = f", heading increments of {heading_increment_deg:g} deg" if heading_increment_deg else ""
    others = "".join(f", {part}" for part in recipe_parts(recipe))
    return f"{algo} ({total_timesteps} steps{stacked}{increments}{others}{decision}{tier})"


def training_fields(args: Args) -> dict[str, Any]:
    """The ``training`` field of eval.json: what ``compush compare`` groups a learned agent's
    runs by (algo, env id, total timesteps), the seed that tells the runs apart, and each recipe
    field (:data:`compush.bench.boards.RECIPE_FIELDS`) where it differs from its default."""
    fields = {"algo": args.algo, "env_id": args.env_id, "total_timesteps": args.total_timesteps, "seed": args.seed}
    # Only where it differs, so that a run of the defaults records what it always did.
    fields.update(recipe_of(dataclasses.asdict(args)))
    return fields


def build_training_env(args: Args) -> Any:
    """The training VecEnv of ``args``, outermost wrapper first: VecNormalize, VecFrameStack,
    heading increments, the penalties, the heading progress, the line bonus, the native vector env
    (seeded with --seed)."""
    # Raises an ImportError naming `pip install 'compush[sb3]'` where stable-baselines3 is missing.
    from compush.integrations.sb3 import ComPushVecEnv
    from compush.integrations.sb3_wrappers import HeadingIncrements, HeadingProgress, LineBonus, RotationPenalty

    venv: Any = ComPushVecEnv(args.env_id, num_envs=args.num_envs, **training_env_kwargs(args))
    venv.seed(args.seed)
    if args.line_bonus:
        venv = LineBonus(venv, args.line_bonus, args.line_bonus_tolerance)
    if args.heading_progress:
        venv = HeadingProgress(venv, args.heading_progress)
    if args.rotation_penalty or args.heading_change_penalty:
        venv = RotationPenalty(venv, args.rotation_penalty, args.heading_change_penalty, args.rotation_signal)
    if args.heading_increment_deg:
        venv = HeadingIncrements(venv, args.heading_increment_deg, args.heading_deadband)
    if args.frame_stack > 1:
        from stable_baselines3.common.vec_env import VecFrameStack

        venv = VecFrameStack(venv, n_stack=args.frame_stack)
    if args.norm_obs or args.norm_reward:
        from stable_baselines3.common.vec_env import VecNormalize

        venv = VecNormalize(venv, norm_obs=args.norm_obs, norm_reward=args.norm_reward, gamma=args.gamma)
    return venv


def evaluation_agent(model: Any, args: Args) -> Any:
    """``model`` as an agent of the raw env: behind the training's observation statistics (the
    model's VecNormalize, read, never updated), stacking and increments as it trained."""
    agent: Any = model
    vecnormalize = model.get_vec_normalize_env()
    if vecnormalize is not None:
        agent = NormalizedAgent(model, vecnormalize)
    if args.frame_stack > 1:
        agent = StackedAgent(agent, args.frame_stack)
    if args.heading_increment_deg:
        agent = IncrementAgent(agent, args.heading_increment_deg, args.heading_deadband)
    return agent


def curve_evaluator(args: Args) -> Any:
    """What a learning-curve point measures: the model, deterministic, on the curve suite
    (--curve-env-id as registered with --env-kwargs, --curve-episodes from --curve-seed)."""
    env_id = args.curve_env_id or args.env_id
    env_kwargs = env_kwargs_of(args)

    def evaluate(model: Any) -> dict[str, Any]:
        started = time.perf_counter()
        records = run_suite(evaluation_agent(model, args), dict(ENV_IDS[env_id]), episodes=args.curve_episodes,
                            seed=args.curve_seed, env_kwargs=env_kwargs or None)  # fmt: skip
        summary = summarize(records, seed=args.seed)
        return {
            "iqm_error_pct": summary.iqm_error_pct,
            "mean_error_pct": summary.mean_error_pct,
            "success_rate": summary.success_rate,
            "phases_converged_rate": summary.phases_converged_rate,
            "mean_time_s": summary.mean_time_s,
            # As the protocol scores them: an episode without an estimate counts 100 % D.
            "errors_pct": [scored_error(r.error_pct) for r in records],
            "times_s": [r.time_s for r in records],
            "successes": [r.success for r in records],
            "eval_seconds": time.perf_counter() - started,
        }

    return evaluate


def _algorithm(algo: str) -> Any:
    """The SB3 class of ``algo`` (what :func:`make_model` builds), to load a checkpoint with."""
    import stable_baselines3 as sb3

    if algo == "recurrent-ppo":
        from sb3_contrib import RecurrentPPO

        return RecurrentPPO
    return {"ppo": sb3.PPO, "sac": sb3.SAC}[algo]


def read_args(run: Path) -> Args:
    """The recipe a run recorded (its args.json); a field it predates takes today's default."""
    recorded = json.loads((run / "args.json").read_text())
    known = {f.name for f in fields(Args)}
    return Args(**{k: v for k, v in recorded.items() if k in known})


def train(args: Args) -> Path:
    """Trains, saves and evaluates the recipe ``args`` (or, with --resume, continues that run);
    returns the run directory."""
    if args.resume:
        return resume(Path(args.resume))
    # Raises an ImportError naming `pip install 'compush[sb3]'` where stable-baselines3 is
    # missing, before a run directory exists.
    import compush.integrations.sb3  # noqa: F401

    train_kwargs = training_env_kwargs(args)
    # A misspelt --train-tier or --env-kwargs fails here, naming the field, before a run directory exists.
    if args.env_id in ENV_IDS:  # an unknown id is refused by the vector env, as before
        load_scenario(dict(ENV_IDS[args.env_id]), **train_kwargs)
    if args.curve_env_id and args.curve_env_id not in ENV_IDS:
        raise ValueError(f"--curve-env-id {args.curve_env_id!r}: not a registered ComPush id")
    increment_action(args.heading_increment_deg)
    deadband_of(args.heading_deadband)
    run = make_run_dir(Path(args.run_dir), f"{args.env_id}__{args.algo}__{args.seed}__{time.strftime('%Y%m%d-%H%M%S')}")
    (run / "args.json").write_text(json.dumps(dataclasses.asdict(args), indent=2) + "\n")
    venv = build_training_env(args)
    import torch

    torch.set_num_threads(args.torch_threads)
    return _fit(args, run, make_model(args, venv), None)


def resume(run: Path) -> Path:
    """Continues the run in ``run`` from its checkpoint to its recipe's total steps, as if it had
    never stopped (:mod:`compush.bench.checkpoints`); returns ``run``."""
    from compush.bench.checkpoints import CHECKPOINT, load_state, restore_env, restore_model

    args = read_args(run)
    state = load_state(run)
    import torch

    torch.set_num_threads(args.torch_threads)
    venv = build_training_env(args)
    # force_reset=False keeps the last observations: the episodes go on, as they did.
    model = _algorithm(args.algo).load(run / CHECKPOINT / "model.zip", env=venv, device=args.device, force_reset=False)
    restore_model(model, state)
    if (run / CHECKPOINT / "replay_buffer.pkl").is_file():
        model.load_replay_buffer(run / CHECKPOINT / "replay_buffer.pkl")
    # After load(), which seeded the env again: the episodes, generators and statistics as they were.
    restore_env(model.get_env(), state["env"])
    return _fit(args, run, model, state)


def _keep_best(run: Path, model: Any, args: Args) -> Any:
    """Makes the curve's best model the run's (model.zip, vecnormalize.pkl), the last one
    last-model.zip (and last-vecnormalize.pkl); returns the kept model as an agent of the raw env."""
    import shutil

    from compush.bench.checkpoints import BEST

    model.save(run / "last-model.zip")
    vecnormalize = model.get_vec_normalize_env()
    if vecnormalize is not None:
        vecnormalize.save(str(run / "last-vecnormalize.pkl"))
    for name in ("model.zip", "vecnormalize.pkl"):
        if (run / BEST / name).is_file():
            shutil.copyfile(run / BEST / name, run / name)
    shutil.rmtree(run / BEST)
    kept = _algorithm(args.algo).load(run / "model.zip", device=args.device)
    return run_agent(kept, run)


def _fit(args: Args, run: Path, model: Any, state: dict[str, Any] | None) -> Path:
    """Trains ``model`` to the recipe's total steps (from ``state``, a checkpoint, when given),
    with checkpoints and the learning curve, then saves it and scores it into eval.json."""
    from compush.bench.checkpoints import Checkpoints

    callback = Checkpoints(
        run,
        args.checkpoint_every,
        args.total_timesteps,
        evaluate=curve_evaluator(args) if args.curve_episodes else None,
        resume=state,
        train_seconds=float(state["train_seconds"]) if state else 0.0,
        keep_best=args.keep_best,
        curve_info={
            "agent": run_label(args),
            "scenario": args.curve_env_id or args.env_id,
            "seed": args.curve_seed,
            "episodes": args.curve_episodes,
            "env_kwargs": env_kwargs_of(args),
            "training": training_fields(args),
        },
    )
    remaining = args.total_timesteps - (model.num_timesteps if state else 0)
    model.learn(total_timesteps=remaining, callback=callback, reset_num_timesteps=state is None)
    train_s = callback.train_seconds()
    callback.curve_point()  # the trained policy
    venv = model.get_env()
    vecnormalize = model.get_vec_normalize_env()
    if args.keep_best:
        agent = _keep_best(run, model, args)
    else:
        model.save(run / "model.zip")
        if vecnormalize is not None:
            vecnormalize.save(str(run / "vecnormalize.pkl"))
            vecnormalize.training = False  # freeze the statistics the evaluation normalises with
        agent = evaluation_agent(model, args)
    venv.close()

    env_kwargs = env_kwargs_of(args)
    scenario = dict(ENV_IDS[args.env_id])
    records = run_suite(
        agent, scenario, episodes=args.eval_episodes, seed=args.eval_seed, env_kwargs=env_kwargs or None
    )
    summary = summarize(records, seed=args.seed)
    (run / "eval.json").write_text(
        json.dumps(
            {
                "agent": run_label(args),
                "scenario": args.env_id,
                "seed": args.eval_seed,
                "episodes": args.eval_episodes,
                "env_kwargs": env_kwargs,
                "training": training_fields(args),
                "train_seconds": train_s,
                "summary": summary.as_dict(),
                "records": [r.as_dict() for r in records],
            },
            indent=2,
        )
        + "\n"
    )
    print(
        f"{run}: mean error {summary.mean_error_pct:.2f} % D, success {summary.success_rate:.2f}, "
        f"trained {args.total_timesteps} steps in {train_s:.0f} s"
    )
    return run


def run_label(args: Args, env_kwargs: dict[str, Any] | None = None) -> str:
    """The ``agent`` label of the run of ``args`` (scored with ``env_kwargs``; by default its own)."""
    named = ("frame_stack", "train_tier", "heading_increment_deg")
    others = {k: getattr(args, k) for k in RECIPE_FIELDS if k not in named}
    return agent_label(
        args.algo, args.total_timesteps, env_kwargs_of(args) if env_kwargs is None else env_kwargs,
        args.frame_stack, args.train_tier, args.heading_increment_deg, **others,
    )  # fmt: skip
