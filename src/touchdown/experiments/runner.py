"""The experiment runner: tasks of (study, regime, block of grids), executors, shards.

Each task runs every policy of its study on the same block of grids of one regime, through
the one sweep function :func:`touchdown.sweep.episode_rows`, and its rows become one Parquet
shard ``OUT/episodes/<study>__k<k>__s<sigma>__g<first>-<last>.parquet``. The parent process
is the only writer: a shard is written to a temporary name and renamed when complete, so an
interrupted run keeps every finished shard and ``resume`` skips them.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import pandas as pd

from touchdown import plugins
from touchdown.errors import TouchdownError
from touchdown.experiments.config import Experiment
from touchdown.experiments.reuse import plan_reuse, reused_rows
from touchdown.files import atomic_write
from touchdown.params import Params
from touchdown.policies import PolicySpec, applies_under
from touchdown.sweep import CALIBRATION_COLUMNS, EPISODE_COLUMNS, SITE_COLUMNS, episode_rows

EXECUTORS = ("serial", "processes", "dask")
#: Columns that are measurements of wall time, so they differ between runs.
TIMING_COLUMNS = ("step_ms_mean", "step_ms_median", "step_ms")


@dataclass(frozen=True)
class Task:
    """One unit of work: every policy of ``study`` on grids [first, last) of one regime."""

    study: str
    role: str
    params: Params
    seed: int
    first: int
    last: int
    policies: tuple[PolicySpec, ...]
    calibration: bool = False
    terrain: str = "smooth"
    terrain_params: tuple[tuple[str, Any], ...] = ()
    timed: bool = False
    #: Policies whose rows earlier tasks compute on these grids: (key, their shards), see
    #: :mod:`touchdown.experiments.reuse`.
    reuse: tuple[tuple[str, tuple[str, ...]], ...] = ()
    #: The episodes folder to read those rows from (set when the task is run).
    reuse_from: str | None = None

    @property
    def shard_name(self) -> str:
        """The shard file's name (unique per task; the sensor is named unless designed)."""
        sensor = "" if self.params.sensor == "designed" else f"__{self.params.sensor}"
        # A physical terrain sets σ_noise per grid, so its shards name the terrain instead.
        noise = f"s{self.params.sigma_noise:g}" if self.terrain == "smooth" else self.terrain
        return (
            f"{self.study}{sensor}__k{self.params.k:g}__{noise}"
            f"__g{self.first:05d}-{self.last - 1:05d}.parquet"
        )

    @property
    def episodes(self) -> int:
        """How many episodes the task runs."""
        return (self.last - self.first) * len(self.policies)


def grid_blocks(
    grids: int, block: int, earlier: Sequence[Sequence[int]] = ()
) -> list[tuple[int, int]]:
    """The [first, last) grid blocks of a study of ``grids`` grids in blocks of ``block``.

    ``earlier`` lists the (grids, block) of the runs a resumed study extends (the manifest's
    ``extended_from``), oldest first: their grids keep their own blocks, so their stored
    shards are found again, and only the new grids are planned afresh.
    """
    out: list[tuple[int, int]] = []
    start = 0
    for end, size in [*((int(g), int(b)) for g, b in earlier), (grids, block)]:
        for first in range(start, end, size):
            out.append((first, min(first + size, end)))
        start = max(start, end)
    return out


def plan_tasks(
    experiment: Experiment, extended: Mapping[str, Sequence[Sequence[int]]] | None = None
) -> list[Task]:
    """Every task of the experiment, in a fixed order; ``extended`` gives, per study, the
    earlier (grids, block) of a study whose grids a resume extends (:func:`grid_blocks`).
    """
    tasks = []
    for study in experiment.studies:
        blocks = grid_blocks(study.grids, study.block, (extended or {}).get(study.name, ()))
        sensors = study.sensors or (experiment.params.sensor,)
        for sensor in sensors:
            policies = tuple(p for p in study.policies if applies_under(p, sensor))
            if not policies:
                continue
            for k, sigma in study.regimes:
                params = experiment.params.with_(k=k, sigma_noise=sigma, sensor=sensor)
                for first, last in blocks:
                    tasks.append(
                        Task(
                            study.name,
                            study.role,
                            params,
                            study.seed,
                            first,
                            last,
                            policies,
                            study.calibration,
                            study.terrain,
                            study.terrain_params,
                            study.timed,
                        )  # fmt: skip
                    )
    return plan_reuse(tasks)


def run_task(task: Task) -> pd.DataFrame:
    """Run one task: its rows as a DataFrame with the study columns in front, grid by grid
    and policies in the study's order. Rows an earlier task already stored
    (:attr:`Task.reuse`, read from :attr:`Task.reuse_from`) are taken, not recomputed.
    """
    reused = reused_rows(task, Path(task.reuse_from)) if task.reuse_from and task.reuse else {}
    own = tuple(p for p in task.policies if p.key not in reused)
    order = {p.key: n for n, p in enumerate(task.policies)}
    frames = []
    if own:
        rows = episode_rows(
            task.params,
            own,
            task.seed,
            range(task.first, task.last),
            calibration=task.calibration,
            batched=False if task.timed else None,
            terrain=task.terrain,
            terrain_options=dict(task.terrain_params),
        )
        columns = list(EPISODE_COLUMNS) + (list(CALIBRATION_COLUMNS) if task.calibration else [])
        columns += [c for c in SITE_COLUMNS if rows and c in rows[0]]  # a DEM site's windows
        frame = pd.DataFrame(rows, columns=columns)
        frame.insert(0, "study", task.study)
        frame.insert(1, "role", task.role)
        frame.insert(2, "seed", task.seed)
        frame["policy_order"] = frame["policy"].map(order)
        frames.append(frame)
    if not reused:
        return frames[0]
    for rows in reused.values():
        frames.append(rows.assign(study=task.study, role=task.role, seed=task.seed))
    frame = pd.concat(frames, ignore_index=True)
    frame["policy_order"] = frame["policy"].map(order)
    return frame.sort_values(["grid", "policy_order"], kind="stable", ignore_index=True)


def write_shard(frame: pd.DataFrame, path: Path) -> None:
    """Write a shard atomically: a temporary file renamed when complete."""
    atomic_write(path, lambda tmp: frame.to_parquet(tmp, index=False))


def _run_in_worker(task: Task, modules: dict[str, str]) -> pd.DataFrame:
    """:func:`run_task` in a worker process, once the user's modules (name: source digest,
    :func:`touchdown.plugins.loaded`) are imported there, each the run's version.
    """
    try:
        plugins.load_plugins(modules, modules)
    except TouchdownError as exc:  # say where: a Dask worker may be another machine
        raise TouchdownError(
            f"worker on {socket.gethostname()} (pid {os.getpid()}): {exc}"
        ) from None
    return run_task(task)


def _serial(tasks: list[Task], workers: int, address: str | None) -> Iterator[tuple[Task, Any]]:
    for task in tasks:
        yield task, run_task(task)


def _ignore_interrupt() -> None:
    """Worker initializer: Ctrl-C is the parent's to handle (it ends the workers at once)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _end_workers(pool: ProcessPoolExecutor) -> None:
    """Stop ``pool`` now: cancel what has not started and terminate the worker processes, so
    that an interrupted run exits at once instead of waiting for the tasks under way (their
    shards are never written; finished shards are kept).
    """
    processes = list(getattr(pool, "_processes", {}).values())  # no public handle on them
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()
    deadline = time.monotonic() + 0.5
    for process in processes:
        process.join(max(0.0, deadline - time.monotonic()))
        if process.is_alive():
            process.kill()


def _processes(tasks: list[Task], workers: int, address: str | None) -> Iterator[tuple[Task, Any]]:
    modules = plugins.loaded()
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_ignore_interrupt)
    try:
        pending: dict[Future[pd.DataFrame], Task] = {}
        queue = iter(tasks)
        for task in queue:
            pending[pool.submit(_run_in_worker, task, modules)] = task
            if len(pending) >= 2 * workers:
                break
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                task = pending.pop(future)
                yield task, future.result()
                nxt = next(queue, None)
                if nxt is not None:
                    pending[pool.submit(_run_in_worker, nxt, modules)] = nxt
    except BaseException:  # Ctrl-C, a failed task, or the stream closed early
        _end_workers(pool)
        raise
    pool.shutdown()


class _Dask:
    """The Dask executor's stream of finished tasks. The scheduler is joined (or the local
    cluster started) when it is made, so an unreachable scheduler is refused before a run
    writes anything; :meth:`close` lets it go, also when the stream was never read.
    """

    def __init__(self, tasks: list[Task], workers: int, address: str | None) -> None:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise TouchdownError(
                "the dask executor needs the 'distributed' extra: "
                "pip install 'touchdown[distributed]'"
            ) from None
        self.tasks = tasks
        self.client: Any = None
        self.cluster: Any = None
        if address is None:
            self.cluster = LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0"
            )
            try:
                self.client = Client(self.cluster)
            except BaseException:
                self.close()
                raise
        else:
            try:
                self.client = Client(address, timeout=10)
            except OSError as exc:
                raise TouchdownError(
                    f"cannot reach the Dask scheduler at {address} ({exc})"
                ) from None

    def __iter__(self) -> Iterator[tuple[Task, Any]]:
        from dask.distributed import as_completed

        try:
            modules = plugins.loaded()
            futures = {
                self.client.submit(_run_in_worker, t, modules, pure=False): t for t in self.tasks
            }
            for future in as_completed(futures):
                yield futures[future], future.result()
        finally:
            self.close()

    def close(self) -> None:
        client, self.client = self.client, None
        if client is not None:
            client.close()
        cluster, self.cluster = self.cluster, None
        if cluster is not None:
            cluster.close()


_EXECUTORS: dict[str, Callable[[list[Task], int, str | None], Iterable[tuple[Task, Any]]]] = {
    "serial": _serial,
    "processes": _processes,
    "dask": _Dask,
}


#: Grids per (policy, regime) that the pilot of :func:`estimate_seconds` runs and times.
PILOT_GRIDS = 3


def _own_policies(task: Task) -> tuple[PolicySpec, ...]:
    taken = {key for key, _ in task.reuse}
    return tuple(p for p in task.policies if p.key not in taken)


def pilot_grid_runs(tasks: list[Task], pilot_grids: int = PILOT_GRIDS) -> tuple[int, int]:
    """(grids the pilot of :func:`estimate_seconds` runs, grids the run itself runs), each
    grid counted with its task's whole policy set: the pilot's are one after another, the
    run's as many at once as ``workers`` (the caller divides).
    """
    pilot = 0
    run = 0
    keys: set[tuple[tuple[PolicySpec, ...], Params]] = set()
    warm: set[tuple[PolicySpec, ...]] = set()
    for task in tasks:
        own = _own_policies(task)
        if not own:
            continue
        run += task.last - task.first
        if (own, task.params) not in keys:
            keys.add((own, task.params))
            pilot += 1 + max(1, min(pilot_grids, task.last - task.first))
            if own not in warm:
                warm.add(own)
                pilot += 1
    return pilot, run


def worth_a_pilot(tasks: list[Task], workers: int, pilot_grids: int = PILOT_GRIDS) -> bool:
    """Whether the timed pilot is shorter than the run it would estimate: a run of a few
    grids per policy set and regime is over sooner than its pilot would be.
    """
    pilot, run = pilot_grid_runs(tasks, pilot_grids)
    return pilot < run / max(1, min(workers, os.cpu_count() or workers))


def estimate_seconds(
    tasks: list[Task],
    workers: int,
    pilot_grids: int = PILOT_GRIDS,
    timings: dict[str, float] | None = None,
) -> float:
    """Estimated wall time of ``tasks`` on ``workers`` workers, from a short timed pilot.

    For every distinct (policy set, regime) of the tasks the pilot runs the task's policies as
    a task does (terrain drawn, rows built, frame made) twice: on its first grid, then on its
    first ``pilot_grids`` grids as one task, after one untimed warm-up grid per policy set
    that loads compiled code. The two times give a task's fixed cost and its cost per grid
    (the batched engine's per-grid cost is small beside a task's fixed cost, so timing grids
    one by one would overestimate a block of 1000 many times over). Each task's cost is then
    fixed + grids × per grid; the tasks are scheduled first-in first-out on the workers as the
    executors hand them out, so one long task is not divided among idle workers, and more
    workers than the machine has cores run no faster than that many. A policy a task takes
    from an earlier task (:attr:`Task.reuse`) costs nothing: its source comes first in the
    order, so it is usually stored by then. ``timings``, if given, receives the seconds of
    the untimed warm-up grids (``warmup``: imports and compiled kernels, loaded once and
    reused by the run) and of the timed pilot proper (``pilot``).
    """
    start = time.perf_counter()
    warmup = 0.0
    model: dict[tuple[tuple[PolicySpec, ...], Params], tuple[float, float]] = {}
    warm: set[tuple[PolicySpec, ...]] = set()
    costs = []
    for task in tasks:
        own = _own_policies(task)
        if not own:
            costs.append(0.0)
            continue
        task = replace(task, policies=own, reuse=(), reuse_from=None)
        key = (task.policies, task.params)
        if key not in model:
            if task.policies not in warm:
                t0 = time.perf_counter()
                run_task(replace(task, first=0, last=1))
                warmup += time.perf_counter() - t0
                warm.add(task.policies)
            n = max(1, min(pilot_grids, task.last - task.first))
            one = _timed(replace(task, first=task.first, last=task.first + 1))
            many = _timed(replace(task, first=task.first, last=task.first + n)) if n > 1 else one
            per_grid = (many - one) / (n - 1) if n > 1 and many > one else many / n
            model[key] = (max(one - per_grid, 0.0), per_grid)
        fixed, per_grid = model[key]
        costs.append(fixed + per_grid * (task.last - task.first))
    if timings is not None:
        timings["warmup"] = warmup
        timings["pilot"] = time.perf_counter() - start - warmup
    return fifo_makespan(costs, min(workers, os.cpu_count() or workers))


def _timed(task: Task) -> float:
    t0 = time.perf_counter()
    run_task(task)
    return time.perf_counter() - t0


def fifo_makespan(costs: list[float], workers: int) -> float:
    """Finish time of ``costs`` handed out in order, each to the first free of ``workers``."""
    free = [0.0] * max(1, workers)
    for cost in costs:
        slot = min(range(len(free)), key=free.__getitem__)
        free[slot] += cost
    return max(free)


def finished_shards(out: str | Path) -> set[str]:
    """Names of the shards already complete under ``OUT/episodes``."""
    episodes_dir = Path(out) / "episodes"
    return {p.name for p in episodes_dir.glob("*.parquet")} if episodes_dir.is_dir() else set()


def pending_tasks(experiment: Experiment, out: str | Path) -> list[Task]:
    """The tasks whose shards are not yet under ``OUT/episodes``."""
    done = finished_shards(out)
    extended = _extended(_stored_manifest(out), _manifest(experiment))
    return [t for t in plan_tasks(experiment, extended) if t.shard_name not in done]


def _stored_manifest(out: str | Path) -> dict[str, Any] | None:
    path = Path(out) / "experiment.json"
    return json.loads(path.read_text()) if path.is_file() else None


def _extended(stored: dict[str, Any] | None, new: dict[str, Any]) -> dict[str, list[list[int]]]:
    """Per study whose grids the new experiment extends: the earlier (grids, block) runs,
    oldest first (the stored ``extended_from`` and the stored run itself).
    """
    if stored is None:
        return {}
    out = {}
    studies = {s["name"]: s for s in new["studies"]}
    for old in stored.get("studies", []):
        study = studies.get(old["name"])
        if study is None:
            continue
        earlier = [list(pair) for pair in old.get("extended_from", [])]
        if study["grids"] > old["grids"]:
            earlier.append([old["grids"], old["block"]])
        if earlier:
            out[old["name"]] = earlier
    return out


def check_out(experiment: Experiment, out: str | Path, resume: bool) -> dict[str, Any]:
    """Refuse an OUT that holds results (without ``resume``) or another experiment (with it);
    return the manifest to store.
    """
    out = Path(out)
    if finished_shards(out) and not resume:
        raise TouchdownError(f"{out} already holds results; use --resume to continue it")
    manifest = _manifest(experiment)
    if resume and (out / "experiment.json").is_file():
        stored = json.loads((out / "experiment.json").read_text())
        _check_extends(stored, json.loads(json.dumps(manifest, default=str)), out)
        for entry in manifest["studies"]:  # the earlier grids of a study a resume extends
            earlier = _extended(stored, manifest).get(entry["name"])
            if earlier:
                entry["extended_from"] = earlier
        # the stored shards' modules stay recorded when a resume leaves one out
        imports = {**stored.get("imports", {}), **manifest.get("imports", {})}
        if imports:
            manifest["imports"] = imports
    return manifest


def run_experiment(
    experiment: Experiment,
    out: str | Path,
    executor: str = "processes",
    workers: int | None = None,
    resume: bool = False,
    address: str | None = None,
    progress: bool = True,
    on_shard: Callable[[Task], None] | None = None,
    before: Callable[[list[Task]], None] | None = None,
) -> Path:
    """Run every task not yet stored under ``OUT/episodes`` and return that folder.

    Without ``resume``, an ``OUT`` that already holds shards is refused (nothing is
    overwritten); with it, finished shards are skipped. A resumed experiment may add studies
    but not change a stored one. The executor is made ready (a Dask scheduler joined) before
    anything is written; ``before(tasks)``, if given, runs then (the command line's timed
    estimate), so that a refusal leaves ``OUT`` as it was.
    """
    if executor not in EXECUTORS:
        raise TouchdownError(f"unknown executor {executor!r} (known: {', '.join(EXECUTORS)})")
    workers = workers or os.cpu_count() or 1
    if workers < 1:
        raise TouchdownError(f"workers must be >= 1, got {workers}")
    out = Path(out)
    episodes_dir = out / "episodes"
    manifest = check_out(experiment, out, resume)
    where = str(episodes_dir)
    tasks = [replace(t, reuse_from=where) if t.reuse else t for t in pending_tasks(experiment, out)]
    stream = _EXECUTORS[executor](tasks, workers, address) if tasks else ()
    try:
        if before is not None and tasks:
            before(tasks)
        episodes_dir.mkdir(parents=True, exist_ok=True)
        for stale in episodes_dir.glob(".*.tmp"):
            stale.unlink(missing_ok=True)  # a shard half-written by a killed run (never renamed)
        text = json.dumps(manifest, indent=2, default=str)
        atomic_write(out / "experiment.json", lambda tmp: tmp.write_text(text))
        total = sum(t.episodes for t in tasks)
        for task, frame in _with_progress(stream, tasks, total, progress and bool(tasks)):
            write_shard(frame, episodes_dir / task.shard_name)
            if on_shard is not None:
                on_shard(task)
    finally:
        close = getattr(stream, "close", None)
        if close is not None:
            close()
    return episodes_dir


def _with_progress(
    stream: Iterable[tuple[Task, Any]], tasks: list[Task], total: int, show: bool
) -> Iterator[tuple[Task, Any]]:
    if not show:
        yield from stream
        return
    from touchdown.progress import progress_bar

    with progress_bar("episodes") as bar:
        job = bar.add_task("episodes", total=total)
        for task, frame in stream:
            yield task, frame
            bar.advance(job, task.episodes)


def _check_extends(stored: dict[str, Any], new: dict[str, Any], out: Path) -> None:
    """Resume only the same experiment, or one that adds studies and changes none.

    A refusal names the first field that differs, with its stored and its new value.
    """
    difference = manifest_difference(stored, new)
    if difference is not None:
        raise TouchdownError(
            f"{out} holds a different experiment ({stored.get('name')!r}): {difference}; "
            f"resume refused (use another --out, or restore the stored setting)"
        )


def manifest_difference(stored: dict[str, Any], new: dict[str, Any]) -> str | None:
    """The first change that makes ``new`` not a continuation of ``stored``, in words."""
    old_params, new_params = stored.get("params", {}), new.get("params", {})
    for key in sorted(set(old_params) | set(new_params)):
        if old_params.get(key) != new_params.get(key):
            return f"[params] {key} was {old_params.get(key)!r}, now {new_params.get(key)!r}"
    old_imports, new_imports = stored.get("imports", {}), new.get("imports", {})
    for name, digest in old_imports.items():  # a module may be added or left out, not changed
        if name in new_imports and new_imports[name] != digest:
            return (
                f"module {name!r} given to --import changed since the stored shards (source "
                f"sha256 {digest[:12]}…, now {new_imports[name][:12]}…)"
            )
    studies = {s["name"]: s for s in new["studies"]}
    for old in stored["studies"]:
        study = studies.get(old["name"])
        if study is None:
            return f"study {old['name']!r} is stored but no longer in the experiment"
        grown = isinstance(study.get("grids"), int) and study["grids"] > old.get("grids", 0)
        for key in list(old) + [k for k in study if k not in old]:
            if key in ("extended_from", "baseline") or (grown and key in ("grids", "block")):
                # more grids: the stored ones keep their blocks, the new ones run; a baseline
                # is the report's, not the rows'
                continue
            if old.get(key) != study.get(key):
                hint = " (a resume may add grids, not remove them)" if key == "grids" else ""
                return (
                    f"study {old['name']!r} {key} was {old.get(key)!r}, now "
                    f"{study.get(key)!r}{hint}"
                )
    return None


def _manifest(experiment: Experiment) -> dict[str, Any]:
    studies = []
    for s in experiment.studies:
        entry: dict[str, Any] = {
            "name": s.name,
            "role": s.role,
            "seed": s.seed,
            "grids": s.grids,
            "block": s.block,
            "k": list(s.k),
            "sigma_noise": list(s.sigma_noise),
            "policies": [p.key for p in s.policies],
        }
        # only when set: manifests of earlier studies stay as they were
        if s.pairs is not None:
            entry["regimes"] = [list(pair) for pair in s.pairs]
        if s.sensors is not None:
            entry["sensors"] = list(s.sensors)
        if s.calibration:
            entry["calibration"] = True
        if s.timed:
            entry["timed"] = True
        if s.terrain != "smooth" or s.terrain_params:
            entry["terrain"] = s.terrain
            entry["terrain_params"] = dict(s.terrain_params)
        if s.baseline is not None:
            entry["baseline"] = s.baseline
        studies.append(entry)
    manifest: dict[str, Any] = {
        "name": experiment.name,
        "description": experiment.description,
        "params": experiment.params.to_dict(),
        "studies": studies,
    }
    if experiment.products:
        manifest["products"] = list(experiment.products)
    if experiment.changed:  # what the command line changed since the file (the report says)
        manifest["changed"] = list(experiment.changed)
    if plugins.LOADED:  # only then: manifests of runs without --import stay as they were
        manifest["imports"] = plugins.loaded()
    return manifest


def load_episodes(out: str | Path) -> pd.DataFrame:
    """Every stored episode row under ``OUT/episodes``, in a canonical order."""
    episodes_dir = Path(out) / "episodes"
    shards = sorted(episodes_dir.glob("*.parquet")) if episodes_dir.is_dir() else []
    if not shards:
        raise TouchdownError(f"{out} holds no episode shards (run an experiment into it first)")
    frame = pd.concat([pd.read_parquet(p) for p in shards], ignore_index=True)
    if "sensor" not in frame:  # shards written before sensor models were pluggable
        frame.insert(frame.columns.get_loc("sigma_noise") + 1, "sensor", "designed")
    frame["sensor"] = frame["sensor"].fillna("designed")
    return frame.sort_values(
        ["study", "sensor", "k", "sigma_noise", "grid", "policy_order"], kind="stable"
    ).reset_index(drop=True)
