"""Evaluation sweeps: agents × scenarios × seed blocks, on a local process pool or a Ray cluster.

One *task* is :func:`compush.bench.suite.run_suite` of one agent on one scenario with one seed block:
block ``j`` of a sweep with first seed ``S`` and ``E`` episodes per block runs episodes
``S + j·E … S + (j+1)·E − 1``, so the blocks of an agent and scenario together are exactly the
episodes ``compush eval --episodes N·E --seed S`` runs. A task depends on nothing but its own
arguments (the scenario is resolved and validated once, on the driver, and shipped as a complete
mapping; a built-in agent is made in the task; an SB3 ``.zip`` travels as bytes), so where it
runs cannot change what it computes: the table is the same, bit for bit, whatever the backend
and the number of workers. Rows are sorted by the task's place in the cross product (agents,
then scenarios, in the order given, then seed), never by completion order.

Backends:

- ``local``: a :class:`concurrent.futures.ProcessPoolExecutor` (spawned processes); a task that
  raises is submitted once more, and a worker that dies takes the pool with it, which is rebuilt
  and the unfinished tasks resubmitted (each at most once more).
- ``ray``: one Ray task per sweep task (``num_cpus=1``, ``max_retries=1``,
  ``retry_exceptions=True``: a task that raises or whose worker dies is run once more), on the
  cluster at ``address`` (or ``RAY_ADDRESS``), else on a local cluster this call starts.

A task that still fails is a row with ``status`` ``"failed"`` and the error, and makes the
command's exit status 1; it is never dropped. Results stream in as tasks finish: the table
(``sweep.json``, ``sweep.csv``) is rewritten after each, and a progress line goes to stderr.
"""

from __future__ import annotations

import csv
import io
import json
import multiprocessing
import os
import platform
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from compush.bench.agent_specs import agent_payload, load_agent
from compush.sim.args import UsageError

__all__ = [
    "SUMMARY_COLUMNS",
    "TABLE_COLUMNS",
    "SweepResult",
    "Task",
    "make_tasks",
    "ray_address",
    "resolve_sweep_scenario",
    "run_sweep",
    "run_task",
    "write_outputs",
]

#: The summary figures of a row, in the CSV's order (each ``*_ci`` as ``_lo``/``_hi``).
SUMMARY_COLUMNS = (
    "mean_error_pct",
    "mean_error_pct_ci",
    "iqm_error_pct",
    "iqm_error_pct_ci",
    "success_rate",
    "success_rate_ci",
    "mean_time_s",
    "mean_time_s_ci",
    "mean_return",
    "degenerate",
    "phases_converged_rate",
)

#: The CSV header.
TABLE_COLUMNS: tuple[str, ...] = (
    "task",
    "agent",
    "scenario",
    "seed",
    "episodes",
    "status",
    *(c for key in SUMMARY_COLUMNS for c in ((f"{key[:-3]}_lo", f"{key[:-3]}_hi") if key.endswith("_ci") else (key,))),
    "error",
)


@dataclass(frozen=True)
class Task:
    """One cell of the sweep: ``run_suite`` of ``agent`` on ``scenario`` with seeds ``seed…seed+episodes−1``."""

    #: Place in the cross product (the table's sort key).
    index: int
    #: The agent as given: a built-in name, ``rllib:CHECKPOINT``, ``module:factory`` or an SB3 ``.zip``.
    agent: str
    #: The scenario as given (the table's label).
    scenario: str
    #: The complete, validated scenario the task runs.
    spec: Mapping[str, Any]
    #: First seed of the block.
    seed: int
    #: Episodes in the block.
    episodes: int
    #: Fixed true CoM positions [m], or None to draw them from the scenario.
    positions: tuple[tuple[float, float], ...] | None = None
    #: Episodes of the same agent and scenario in the blocks before this one: the block's
    #: episode k is episode ``offset + k`` of the pooled run (its position index, and with fixed
    #: positions its CoM, are that episode's).
    offset: int = 0
    #: The agent file's bytes (an SB3 ``.zip``), shipped so a remote worker needs no shared disk.
    agent_blob: bytes | None = field(default=None, repr=False)


def resolve_sweep_scenario(spec: str) -> dict[str, Any]:
    """A ``--scenarios`` entry: a registered env id, a preset name, a JSON path, or inline JSON
    (see :func:`compush.sim.scenario.load_scenario_spec`)."""
    from compush.sim.scenario import load_scenario_spec

    return load_scenario_spec(spec)


def make_tasks(
    agents: Sequence[str],
    scenarios: Sequence[str],
    *,
    seeds: int,
    episodes: int,
    seed: int = 0,
    positions: Sequence[tuple[float, float]] | None = None,
) -> list[Task]:
    """The cross product agents × scenarios × seed blocks, each scenario resolved once, here."""
    if seeds < 1 or episodes < 1:
        raise ValueError(f"seeds and episodes must be >= 1, got {seeds} and {episodes}")
    if not 0 <= seed <= 2**64 - seeds * episodes:
        # The core's seeds are u64: the last episode's, seed + seeds*episodes - 1, must be one.
        raise ValueError(f"seed must be >= 0 and leave seed + seeds*episodes <= 2**64, got {seed}")
    specs = {s: resolve_sweep_scenario(s) for s in dict.fromkeys(scenarios)}
    blobs = {a: agent_payload(a) for a in dict.fromkeys(agents)}
    pos = tuple((float(x), float(y)) for x, y in positions) if positions else None
    tasks: list[Task] = []
    for agent in dict.fromkeys(agents):
        for scenario in dict.fromkeys(scenarios):
            for j in range(seeds):
                tasks.append(
                    Task(
                        index=len(tasks),
                        agent=agent,
                        scenario=scenario,
                        spec=specs[scenario],
                        seed=seed + j * episodes,
                        episodes=episodes,
                        positions=pos,
                        offset=j * episodes,
                        agent_blob=blobs[agent],
                    )
                )
    return tasks


def run_task(task: Task) -> dict[str, Any]:
    """Runs one task; returns its row (``status`` ``"ok"``, the summary and the records).

    Raises whatever the agent or the env raises: retrying is the backend's business.
    """
    from compush.bench.suite import run_suite, summarize

    cpu0, wall0 = time.process_time(), time.perf_counter()
    agent = load_agent(task.agent, task.spec, task.seed, payload=task.agent_blob)
    positions = None
    if task.positions:
        # Rotated so that the block's episode k gets the pooled run's CoM for episode offset + k.
        p = len(task.positions)
        positions = [task.positions[(task.offset + i) % p] for i in range(p)]
    records = run_suite(agent, dict(task.spec), positions=positions, episodes=task.episodes, seed=task.seed)
    for r in records:
        r.position = (task.offset + r.position) % len(positions) if positions else task.offset + r.position
    summary = summarize(records, seed=task.seed)
    return {
        **_row_head(task),
        "status": "ok",
        "summary": summary.as_dict(),
        "error": None,
        "records": [r.as_dict() for r in records],
        # How long it took (taken out of the row by run_sweep: the table never depends on it).
        "_timing": {"cpu_s": time.process_time() - cpu0, "wall_s": time.perf_counter() - wall0},
    }


def _row_head(task: Task) -> dict[str, Any]:
    return {
        "task": task.index,
        "agent": task.agent,
        "scenario": task.scenario,
        "scenario_name": task.spec.get("name"),
        "seed": task.seed,
        "episodes": task.episodes,
    }


def _failed_row(task: Task, error: BaseException | str) -> dict[str, Any]:
    message = error if isinstance(error, str) else f"{type(error).__name__}: {error}"
    return {**_row_head(task), "status": "failed", "summary": None, "error": message, "records": []}


# -- backends --------------------------------------------------------------------------------
#: What a backend yields per finished task: the row, and how many times the task was started.
Finished = tuple[dict[str, Any], int]


def _run_local(tasks: Sequence[Task], workers: int) -> Iterator[Finished]:
    """A spawned process pool; a task that raises is retried once, a broken pool rebuilt."""
    attempts = dict.fromkeys(range(len(tasks)), 0)
    pending = list(range(len(tasks)))
    ctx = multiprocessing.get_context("spawn")
    while pending:
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            futures: dict[Future[dict[str, Any]], int] = {}

            def submit(i: int, pool: ProcessPoolExecutor = pool, futures: dict[Any, int] = futures) -> None:
                attempts[i] += 1
                futures[pool.submit(run_task, tasks[i])] = i

            for i in pending:
                submit(i)
            pending = []
            broken = False
            while futures:
                done, _ = wait(futures, return_when=FIRST_COMPLETED)
                for fut in done:
                    i = futures.pop(fut)
                    try:
                        row = fut.result()
                    except BrokenProcessPool as e:
                        broken = True
                        if attempts[i] < 2:
                            pending.append(i)
                        else:
                            yield _failed_row(tasks[i], f"worker process died: {e}"), attempts[i]
                    except Exception as e:
                        if attempts[i] < 2 and not broken:
                            submit(i)
                        elif attempts[i] < 2:
                            pending.append(i)
                        else:
                            yield _failed_row(tasks[i], e), attempts[i]
                    else:
                        yield row, attempts[i]
                if broken:
                    # Every future left has failed too (the pool is gone); resubmit on a new pool.
                    for fut, i in list(futures.items()):
                        del futures[fut]
                        if attempts[i] < 2:
                            pending.append(i)
                        else:
                            yield _failed_row(tasks[i], "worker process died"), attempts[i]
        pending.sort()


def ray_address(address: str | None) -> str | None:
    """The cluster a ray sweep joins: ``address``, else ``$RAY_ADDRESS``, else None (start one)."""
    return address or os.environ.get("RAY_ADDRESS") or None


def _run_ray(
    tasks: Sequence[Task], workers: int | None, address: str | None, clock: dict[str, float]
) -> Iterator[Finished]:
    """One Ray task per sweep task, at most ``workers`` in flight (default: the cluster's CPUs)."""
    try:
        import ray
    except ImportError as e:
        raise UsageError("--backend ray needs Ray: pip install 'compush[ray]' (or use --backend local)") from e
    started = False
    if not ray.is_initialized():
        target = ray_address(address)
        if target is None:
            # A local cluster of `workers` CPUs (all of this machine's without --workers).
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=target, log_to_driver=False)
        started = True
    clock["ready"] = time.perf_counter()
    try:
        window = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        remote = ray.remote(num_cpus=1, max_retries=1, retry_exceptions=True)(run_task)
        queue = list(range(len(tasks)))
        refs: dict[Any, int] = {}
        while queue or refs:
            while queue and len(refs) < window:
                i = queue.pop(0)
                refs[remote.remote(tasks[i])] = i
            done, _ = ray.wait(list(refs), num_returns=1)
            for ref in done:
                i = refs.pop(ref)
                try:
                    yield ray.get(ref), 1
                except Exception as e:
                    # RayTaskError wraps the task's own exception as `cause`: report that one, as
                    # the local backend does, so a failed row reads the same on both.
                    cause = getattr(e, "cause", None)
                    yield _failed_row(tasks[i], cause if isinstance(cause, BaseException) else e), 2
    finally:
        if started:
            ray.shutdown()


# -- the sweep -------------------------------------------------------------------------------
@dataclass
class SweepResult:
    """The sorted rows, and how the run went (which the table itself never depends on)."""

    rows: list[dict[str, Any]]
    backend: str
    workers: int | None
    wall_s: float
    retried: int
    #: Seconds before the first task could start (ray: joining or starting the cluster).
    startup_s: float = 0.0
    #: Per finished task (by index): its process CPU time and wall time in the worker [s].
    task_times: dict[int, dict[str, float]] = field(default_factory=dict)

    @property
    def failed(self) -> list[dict[str, Any]]:
        return [r for r in self.rows if r["status"] != "ok"]

    @property
    def episodes(self) -> int:
        return sum(len(r["records"]) for r in self.rows)


def run_sweep(
    tasks: Sequence[Task],
    *,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    out: Path | None = None,
    progress: Callable[[str], None] | None = None,
) -> SweepResult:
    """Runs every task; rewrites the table in ``out`` (when given) as each one finishes."""
    if backend not in ("local", "ray"):
        raise ValueError(f"backend must be 'local' or 'ray', got {backend!r}")
    if workers is not None and workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    say = progress or (lambda _line: None)
    rows: dict[int, dict[str, Any]] = {}
    times: dict[int, dict[str, float]] = {}
    retried = 0
    start = time.perf_counter()
    stream: Iterator[Finished]
    clock: dict[str, float] = {}
    if backend == "local":
        stream = _run_local(tasks, workers or os.cpu_count() or 1)
    else:
        stream = _run_ray(tasks, workers, address, clock)
    for row, attempts in stream:
        timing = row.pop("_timing", None)
        if timing is not None:
            times[row["task"]] = timing
        rows[row["task"]] = row
        retried += attempts - 1
        sorted_rows = [rows[i] for i in sorted(rows)]
        if out is not None:
            write_table(sorted_rows, out)
        say(_progress_line(row, len(rows), len(tasks), time.perf_counter() - start))
    wall = time.perf_counter() - start
    missing = [t for t in tasks if t.index not in rows]
    for t in missing:  # a backend bug, not a task failure; still never a silent drop
        rows[t.index] = _failed_row(t, "no result came back")
    startup = clock.get("ready", start) - start
    return SweepResult([rows[i] for i in sorted(rows)], backend, workers, wall, retried, startup, times)


def _progress_line(row: Mapping[str, Any], done: int, total: int, elapsed: float) -> str:
    what = f"{row['agent']} on {row['scenario']} seeds {row['seed']}+{row['episodes']}"
    if row["status"] == "ok":
        s = row["summary"]
        status = f"IQM error {s['iqm_error_pct']:.2f} %, success {s['success_rate']:.2f}"
    else:
        status = f"FAILED: {row['error']}"
    return f"[{done}/{total} {elapsed:6.1f} s] {what}: {status}"


# -- outputs ---------------------------------------------------------------------------------
def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)  # the shortest text that reads back as the same double: bit for bit
    return str(v)


def table_csv(rows: Sequence[Mapping[str, Any]]) -> str:
    """The table as CSV, one row per task (:data:`TABLE_COLUMNS`)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(TABLE_COLUMNS)
    for r in rows:
        s = r["summary"] or {}
        cells: list[Any] = [r["task"], r["agent"], r["scenario"], r["seed"], r["episodes"], r["status"]]
        for key in SUMMARY_COLUMNS:
            v = s.get(key)
            if key.endswith("_ci"):
                cells.extend(v if v is not None else (None, None))
            else:
                cells.append(v)
        cells.append(r["error"])
        w.writerow([_cell(c) for c in cells])
    return buf.getvalue()


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)


def write_table(rows: Sequence[Mapping[str, Any]], out: Path) -> None:
    """``sweep.json`` (rows with their records) and ``sweep.csv`` (the summaries) in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    _atomic_write(out / "sweep.json", json.dumps({"rows": list(rows)}, indent=1) + "\n")
    _atomic_write(out / "sweep.csv", table_csv(rows))


def pooled_runs(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per agent and scenario, the records of every seed block pooled into one ``compush eval
    --json`` run (what ``compush compare`` reads), in the table's order."""
    from compush.bench.suite import EpisodeRecord, summarize

    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["agent"], r["scenario"]), []).append(r)
    runs = []
    for (agent, scenario), blocks in groups.items():
        ok = [b for b in blocks if b["status"] == "ok"]
        records = [rec for b in ok for rec in b["records"]]
        if not records:
            continue
        parsed = [EpisodeRecord.from_dict(rec) for rec in records]
        first = min(b["seed"] for b in blocks)
        label = agent if len(ok) == len(blocks) else f"{agent} ({len(blocks) - len(ok)} of {len(blocks)} blocks failed)"
        runs.append(
            {
                "agent": label,
                "scenario": scenario,
                "seed": first,
                "episodes": len(records),
                "summary": summarize(parsed, seed=first).as_dict(),
                "records": records,
            }
        )
    return runs


def _slug(text: str) -> str:
    keep = "".join(c if c.isalnum() or c in "-_." else "_" for c in text)
    return keep.strip("_.")[:60] or "x"


#: The names of the run files in ``runs/``: the run's place in the table, agent, scenario.
_RUN_FILE_GLOB = "[0-9][0-9][0-9]-*.json"

#: The error-against-time-budget plot of ``compush compare --plot``.
_PLOT_NAME = "error-vs-time.png"


def write_outputs(result: SweepResult, out: Path, *, plot: bool = True) -> dict[str, Path]:
    """The final table, one eval-format run per agent and scenario, ``leaderboard.md`` (via
    ``compush compare``'s code), the plot when matplotlib is there, and ``timing.json``.

    Over an earlier sweep in ``out`` (``compush sweep --force``), what it wrote and this one
    does not is removed: run files of other agents or scenarios in ``runs/``, and the plot when
    this sweep draws none, so every file in ``out`` describes this sweep."""
    from compush.bench.leaderboard import leaderboard, plot_runs

    write_table(result.rows, out)
    written = {"json": out / "sweep.json", "csv": out / "sweep.csv"}
    runs = pooled_runs(result.rows)
    run_dir = out / "runs"
    run_dir.mkdir(exist_ok=True)
    paths = []
    for k, run in enumerate(runs):
        p = run_dir / f"{k:03d}-{_slug(Path(run['agent']).name)}-{_slug(run['scenario'])}.json"
        p.write_text(json.dumps(run, indent=1) + "\n")
        paths.append(p)
    for stale in set(run_dir.glob(_RUN_FILE_GLOB)) - set(paths):
        stale.unlink()
    board = leaderboard(runs) if runs else "(no task succeeded)"
    if result.failed:
        board += "\n\nFailed tasks:\n\n" + "\n".join(
            f"- task {r['task']}: {r['agent']} on {r['scenario']}, seeds {r['seed']}+{r['episodes']}: {r['error']}"
            for r in result.failed
        )
    (out / "leaderboard.md").write_text(board + "\n")
    written["leaderboard"] = out / "leaderboard.md"
    png = out / _PLOT_NAME
    if plot and runs and _has_matplotlib():
        plot_runs(runs, png)
        written["plot"] = png
    else:
        png.unlink(missing_ok=True)
    timing = {
        "backend": result.backend,
        "workers": result.workers,
        "tasks": len(result.rows),
        "episodes": result.episodes,
        "wall_s": result.wall_s,
        "startup_s": result.startup_s,
        "episodes_per_s": _rate(result.episodes, result.wall_s),
        # Throughput per worker, free of other load on the machine: episodes per CPU-second of
        # the tasks themselves (wall time in the workers is also given, for comparison).
        "task_cpu_s": sum(t["cpu_s"] for t in result.task_times.values()),
        "task_wall_s": sum(t["wall_s"] for t in result.task_times.values()),
        "episodes_per_task_cpu_s": _rate(result.episodes, sum(t["cpu_s"] for t in result.task_times.values())),
        "retried": result.retried,
        "failed": len(result.failed),
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}",
    }
    (out / "timing.json").write_text(json.dumps(timing, indent=1) + "\n")
    written["timing"] = out / "timing.json"
    return written


def _rate(n: int, seconds: float) -> float | None:
    return n / seconds if seconds > 0 else None


def _has_matplotlib() -> bool:
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True
