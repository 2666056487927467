"""Sweeps: many scenarios of Fig. 6, run many per diagram (lanes), on all cores or on a Dask
cluster, with the metrics of :mod:`diagrams.run_metrics` per run; and the one batch engine
that runs them, which the claims' batches use too (:func:`run_scenarios`).

A sweep is a base scenario and a design (:class:`Design`): a cartesian grid over scenario
keys (``controller`` and ``experiment`` included, ``KEY[i]`` for one element) and/or random
samples of keys drawn uniformly. :func:`expand` makes the runs; :func:`run_lanes` runs the
scenarios of one structure (``diagrams.lanes.lane_structure``) in one diagram with one lane
each; :func:`run_sweep` cuts the runs into chunks of one structure (:func:`chunks`), runs
them with a process pool or Dask (:func:`run_chunks`), and appends each finished run to
``results.csv`` at once, so that an interrupted sweep keeps what it finished and
``resume`` runs only the rest.

The engine: :func:`chunks` groups runs by structure and cuts the groups into chunks of at
most :data:`MAX_LANES` lanes, one or two per worker (:data:`SPLIT_LANES`);
:func:`run_chunks` gives each chunk to a task (a fork process pool, or Dask) and hands each
finished chunk's outcomes to a callback in the parent.
"""

from __future__ import annotations

import functools

import csv
import itertools
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from diagrams.plants import plant_substeps
from diagrams.run_metrics import METRICS, run_metrics_for
from diagrams.scenario import Scenario, ScenarioError, load_scenario_yaml, preset
from diagrams.scenario_yaml import apply_set, dump_yaml, load_yaml_text
from systems.validation import DivergenceError

MAX_LANES = 512
"""Lanes per diagram at most (per chunk). A laned step costs a fixed part (the framework's
callbacks and numpy's per-call overhead, several hundred us) plus a part per lane, so a
large sweep runs one chunk per worker and pays the fixed part once per step and worker;
MAX_LANES keeps a chunk's memory and the work an interruption loses bounded."""
SPLIT_LANES = 256
"""A worker's share of at most this many runs is cut into two chunks (so that the workers
stay busy to the end and an interruption loses little, where the fixed part is small
anyway); a larger share runs as one chunk (of at most MAX_LANES)."""


@dataclass(frozen=True)
class Design:
    """``grid``: ``((key, (v1, v2, ...)), ...)``, the cartesian product; ``uniform``:
    ``((key, low, high), ...)`` drawn ``samples`` times with ``seed`` (each sample once per
    grid point)."""
    grid: tuple = ()
    uniform: tuple = ()
    samples: int = 0
    seed: int = 0

    @property
    def keys(self) -> list[str]:
        return [k for k, _ in self.grid] + [k for k, _, _ in self.uniform]

    def to_dict(self) -> dict:
        return {"grid": [{"key": k, "values": list(v)} for k, v in self.grid],
                "uniform": [{"key": k, "low": lo, "high": hi} for k, lo, hi in self.uniform],
                "samples": self.samples, "seed": self.seed}

    @classmethod
    def from_dict(cls, d: dict) -> "Design":
        return cls(tuple((g["key"], tuple(g["values"])) for g in d.get("grid", [])),
                   tuple((u["key"], float(u["low"]), float(u["high"]))
                         for u in d.get("uniform", [])),
                   int(d.get("samples", 0)), int(d.get("seed", 0)))


def expand(design: Design) -> list[dict]:
    """The runs of a design: ``[{key: value, ...}, ...]`` in a fixed order."""
    grid = [dict(zip([k for k, _ in design.grid], combo))
            for combo in itertools.product(*[v for _, v in design.grid])] or [{}]
    if not design.uniform:
        return grid
    if design.samples < 1:
        raise ScenarioError(f"--samples = {design.samples} is out of range: allowed >= 1 with "
                            "--uniform")
    rng = np.random.default_rng(design.seed)
    draws = [{k: float(rng.uniform(lo, hi)) for k, lo, hi in design.uniform}
             for _ in range(design.samples)]
    return [dict(g, **d) for g in grid for d in draws]


def scenario_of(base: Scenario, values: dict) -> Scenario:
    """``base`` with a run's values: ``experiment`` first (it changes the preset: the other
    keys of the base that differ from its own preset are kept), then the others in order."""
    s = base
    if "experiment" in values and values["experiment"] != base.experiment:
        s = rebase(base, values["experiment"])
    for k, v in values.items():
        if k != "experiment":
            s = apply_set(s, k, v)
    return s


def rebase(base: Scenario, experiment: str) -> Scenario:
    """``base`` moved onto another experiment's preset, keeping the keys in which ``base``
    differs from its own preset."""
    from pydrake.common.yaml import yaml_load
    own = yaml_load(data=dump_yaml(preset(base.experiment, base.controller)))
    mine = yaml_load(data=dump_yaml(base))

    def diff(a, b):
        out = {}
        for k, v in b.items():
            if isinstance(v, dict) and isinstance(a.get(k), dict):
                d = diff(a[k], v)
                if d:
                    out[k] = d
            elif a.get(k) != v:
                out[k] = v
        return out
    changes = diff(own, mine)
    changes.pop("experiment", None)
    from pydrake.common.yaml import yaml_dump
    return load_yaml_text(yaml_dump(changes) if changes else "{}",
                          preset(experiment, base.controller))


def run_lanes(scenarios, progress=None) -> list[dict]:
    """Simulate scenarios of one structure in one Fig. 6 diagram (one lane each) and return
    each one's metrics. A lane whose signals diverge stops the diagram with a
    ``DivergenceError`` that names the lane; that lane is recorded as diverged (with the
    message) and the others run again without it."""
    from pydrake.systems.framework import DiagramBuilder

    from diagrams.fig6 import build_fig6, fig6_setup, initialize
    from diagrams.simulation import simulate

    scenarios = list(scenarios)
    out: list = [None] * len(scenarios)
    alive = list(range(len(scenarios)))
    while alive:
        S = [scenarios[i] for i in alive]
        setup = fig6_setup(S)
        inner = build_fig6(S if len(S) > 1 else S[0])
        b = DiagramBuilder()
        b.AddSystem(inner)
        metrics = b.AddSystem(run_metrics_for(S))
        b.Connect(inner.GetOutputPort("signals"), metrics.signals)
        try:
            sim, _ = simulate(b.Build(), S[0].duration, lambda root: initialize(
                inner, inner.GetMyMutableContextFromRoot(root), setup), progress)
        except DivergenceError as e:
            lane = 0 if len(S) == 1 else e.lane
            if lane is None:
                for i in alive:
                    out[i] = _failed(e, diverged=True)
                return out
            out[alive[lane]] = _failed(e, diverged=True)
            alive.pop(lane)
            continue
        except (FloatingPointError, RuntimeError) as e:
            for i in alive:
                out[i] = _failed(e, diverged=isinstance(e, FloatingPointError))
            return out
        for i, m in zip(alive, metrics.finish(
                metrics.GetMyContextFromRoot(sim.get_context()))):
            out[i] = dict(m, error="")
        alive = []
    return out


def _failed(e, diverged: bool) -> dict:
    row = {k: math.nan for k in METRICS}
    row["diverged"] = 1 if diverged else 0
    row["error"] = " ".join(f"{type(e).__name__}: {e}".split())
    return row


# --- the sweep on disk -----------------------------------------------------------------------

@dataclass
class Sweep:
    base: Scenario
    design: Design
    runs: list = field(default_factory=list)       # [{key: value}]

    def __post_init__(self):
        # Each run's scenario, built (and validated) once: a bad value stops the sweep
        # before anything runs.
        bases = {}      # one rebase per experiment value
        out = []
        for r in self.runs:
            exp = r.get("experiment", self.base.experiment)
            if exp not in bases:
                bases[exp] = scenario_of(self.base, {"experiment": exp})
            out.append(scenario_of(bases[exp], {k: v for k, v in r.items()
                                                if k != "experiment"}))
        self._scenarios = tuple(out)

    def scenarios(self) -> list[Scenario]:
        """Each run's scenario (built and validated at construction)."""
        return list(self._scenarios)


def write_spec(sweep: Sweep, out_dir) -> Path:
    """``sweep.yaml``: the base scenario and the design, enough to run the sweep again."""
    from pydrake.common.yaml import yaml_dump, yaml_load
    doc = {"design": sweep.design.to_dict(), "base": yaml_load(data=dump_yaml(sweep.base))}
    path = Path(out_dir) / "sweep.yaml"
    path.write_text(yaml_dump(doc))
    return path


def read_spec(out_dir) -> Sweep:
    from pydrake.common.yaml import yaml_dump, yaml_load
    path = Path(out_dir) / "sweep.yaml"
    try:
        doc = yaml_load(data=path.read_text())
    except OSError as e:
        raise ScenarioError(f"--resume {out_dir}: no sweep.yaml ({e.strerror})") from None
    base = load_scenario_yaml(yaml_dump(doc["base"]))
    design = Design.from_dict(doc["design"])
    return Sweep(base, design, expand(design))


def columns(design: Design) -> list[str]:
    return ["run"] + design.keys + list(METRICS) + ["error"]


def read_results(out_dir) -> dict:
    """run -> row of the ``results.csv`` written so far (an unfinished last line is dropped)."""
    path = Path(out_dir) / "results.csv"
    if not path.exists():
        return {}
    rows = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if row.get("error") is None:     # a line cut by an interruption
                continue
            rows[int(row["run"])] = row
    return rows


def _cell(v) -> str:
    if isinstance(v, float):
        return repr(v)
    return str(v)


def available_cores() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:          # not Linux
        return max(1, os.cpu_count() or 1)


def chunks(scenarios: list, todo: list[int], workers: int) -> list[list[int]]:
    """The runs ``todo`` (indices into ``scenarios``), by structure, cut into chunks of at
    most MAX_LANES lanes: a worker's share in one chunk, or in two up to SPLIT_LANES runs.

    A group cut into ``k`` chunks is dealt out by the plant's substep count
    (:func:`diagrams.plants.plant_substeps`): sorted by it, every ``k``-th run to a chunk, so
    that the chunks have the same mix of counts. A laned step runs as many substeps as its
    largest count and costs a part per substep plus a part per lane-substep; chunks cut in
    order would give one worker the stiff or heavily damped runs and the sweep would wait
    for it."""
    from diagrams.lanes import lane_structure
    groups: dict = {}
    for i in todo:
        groups.setdefault(lane_structure(scenarios[i]), []).append(i)
    total = len(todo)
    share = math.ceil(total / max(1, workers))
    size = max(1, min(MAX_LANES, share if share > SPLIT_LANES else math.ceil(share / 2)))
    out = []
    for idx in groups.values():
        k = math.ceil(len(idx) / size)
        if k == 1:
            out.append(idx)
            continue
        order = sorted(idx, key=lambda i: _substeps(scenarios[i]))
        out.extend(sorted(order[c::k]) for c in range(k))
    return out


def _substeps(scenario) -> int:
    """:func:`~diagrams.plants.plant_substeps`, or 0 where the plant refuses the scenario's
    values (the run itself then records that error)."""
    try:
        return plant_substeps(scenario)
    except ValueError:
        return 0


def run_chunks(chunk_list, scenarios, work, record, workers: int, backend: str = "local",
               scheduler: str | None = None) -> None:
    """Run ``work(chunk's scenarios) -> outcomes`` (a module-level function, one outcome
    per scenario) for every chunk of ``chunk_list``; ``record(indices, outcomes)`` is called
    in this process as each chunk finishes. ``backend``: ``local`` (a fork process pool of
    ``workers``; in this process for one worker) or ``dask``."""
    if backend == "dask":
        _run_dask(chunk_list, scenarios, work, record, workers, scheduler)
    elif backend == "local":
        _run_local(chunk_list, scenarios, work, record, workers)
    else:
        raise ScenarioError(f"--backend = {backend!r} is not allowed: allowed local, dask")


def _run_chunk(scen: list) -> list[dict]:
    """A sweep's task: run the chunk's scenarios in one diagram; if that raises (not a
    lane's divergence, which :func:`run_lanes` records), each run alone, so that a run that
    raises is recorded with its error and does not stop the others."""
    try:
        return run_lanes(scen)
    except Exception as e:
        if len(scen) == 1:
            return [_failed(e, diverged=False)]
    rows = []
    for sc in scen:
        try:
            rows += run_lanes([sc])
        except Exception as e:
            rows.append(_failed(e, diverged=False))
    return rows


class Progress:
    """``runs done / total`` with the elapsed time and an ETA on stderr."""

    def __init__(self, total: int, done: int = 0, stream=None):
        self.total, self.done, self.start = total, done, time.perf_counter()
        self.first = done
        self.stream = stream or sys.stderr

    def __call__(self, n: int = 1) -> None:
        self.done += n
        el = time.perf_counter() - self.start
        rate = (self.done - self.first) / el if el > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else math.inf
        self.stream.write(f"\r  sweep: {self.done}/{self.total} runs, {el:.0f} s, "
                          f"ETA {eta:.0f} s   " if math.isfinite(eta) else
                          f"\r  sweep: {self.done}/{self.total} runs, {el:.0f} s   ")
        self.stream.flush()

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()


def run_sweep(sweep: Sweep, out_dir, workers: int | None = None, backend: str = "local",
              scheduler: str | None = None, resume: bool = False, progress: bool = True) -> dict:
    """Run the sweep into ``out_dir``: ``results.csv`` (rows written as runs finish, sorted
    by run once all have), ``sweep.yaml``. ``resume``: keep the finished rows and run the
    rest. Returns ``{"done": n, "total": m, "missing": [...]}``; an interruption (Ctrl-C, a
    killed or lost worker) leaves every finished row and says how many remain."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_spec(sweep, out_dir)
    cols = columns(sweep.design)
    done = read_results(out_dir) if resume else {}
    path = out_dir / "results.csv"
    if not resume or not path.exists():
        with open(path, "w", newline="") as f:
            csv.writer(f).writerow(cols)
    else:
        _rewrite(path, cols, done)          # drop a cut last line before appending
    total = len(sweep.runs)
    todo = [i for i in range(total) if i not in done]
    workers = workers or available_cores()
    scen = sweep.scenarios()
    bar = Progress(total, total - len(todo)) if progress else None
    fh = open(path, "a", newline="")
    writer = csv.writer(fh)

    def record(idx, rows):
        for i, row in zip(idx, rows):
            values = sweep.runs[i]
            writer.writerow([i] + [_cell(values[k]) for k in sweep.design.keys]
                            + [_cell(row[m]) for m in METRICS] + [row.get("error", "")])
            done[i] = True
        fh.flush()
        if bar:
            bar(len(idx))

    interrupted = None
    try:
        run_chunks(chunks(scen, todo, workers), scen, _run_chunk, record, workers, backend,
                   scheduler)
    except KeyboardInterrupt:
        interrupted = "interrupted"
    except Exception as e:          # a killed or lost worker: keep what finished
        interrupted = f"{type(e).__name__}: {e}"
    finally:
        fh.close()
        if bar:
            bar.close()
    missing = [i for i in range(total) if i not in done]
    if not missing:
        _rewrite(path, cols, read_results(out_dir))
    return {"done": total - len(missing), "total": total, "missing": missing,
            "interrupted": interrupted}


def _rewrite(path: Path, cols, rows: dict) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for i in sorted(rows):
            w.writerow([rows[i][c] for c in cols])


def _run_local(chunk_list, scen, work, record, workers) -> None:
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed
    if workers == 1:
        for idx in chunk_list:
            record(idx, work([scen[i] for i in idx]))
        return
    ctx = mp.get_context("fork")
    with ProcessPoolExecutor(workers, mp_context=ctx) as pool:
        futures = {pool.submit(work, [scen[i] for i in idx]): idx for idx in chunk_list}
        try:
            for fut in as_completed(futures):
                record(futures[fut], fut.result())
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise


def _run_dask(chunk_list, scen, work, record, workers, scheduler) -> None:
    """Run the chunks on Dask: a ``distributed.LocalCluster`` of ``workers`` processes, or
    the cluster at ``scheduler``. A lost worker's tasks are retried by Dask; a task that
    still fails ends the run, keeping what finished."""
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise ScenarioError("--backend dask needs the packages dask and distributed "
                            "(pip install 'dask[distributed]')") from None
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        futures = {client.submit(work, [scen[i] for i in idx], pure=False): idx
                   for idx in chunk_list}
        for fut in as_completed(list(futures)):
            record(futures[fut], fut.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# --- the claims' batches on the same engine -------------------------------------------------

def _run_experiments_chunk(scen: list, signals=()) -> list:
    """A batch's task: the chunk's scenarios in one laned diagram, every lane logged in full
    (and ``signals``; ``diagrams.experiments.run_experiment_lanes``); if that raises, each
    run alone, a run that raises returned as its exception."""
    from diagrams.experiments import run_experiment, run_experiment_lanes
    try:
        return run_experiment_lanes(scen, signals=signals)
    except Exception:
        pass
    out = []
    for sc in scen:
        try:
            out.append(run_experiment(sc, signals=signals))
        except Exception as exc:        # returned, not raised: the batch goes on
            out.append(exc)
    return out


def run_scenarios(scenarios, progress=None, workers: int | None = None, signals=()) -> list:
    """Run every scenario on the sweep's engine (:func:`chunks`, :func:`run_chunks`), each
    logged in full (and the further ``signals`` of ``diagrams.fig6.EXPORTED``, which every
    scenario's diagram must have); returns a list, in the order of ``scenarios``, of
    ``diagrams.experiments.ExperimentResult`` or, for a run that raised, the exception.

    ``progress(done, total, scenario, result)`` is called in this process as each run ends
    (in completion order). ``workers``: processes (default: :func:`available_cores`)."""
    scenarios = list(scenarios)
    for i, s in enumerate(scenarios):
        if not isinstance(s, Scenario):
            raise ValueError(f"scenarios[{i}] = {s!r} is not a diagrams.scenario.Scenario")
    results: list = [None] * len(scenarios)
    done = 0

    def record(idx, outcomes):
        nonlocal done
        for i, r in zip(idx, outcomes):
            results[i] = r
            done += 1
            if progress is not None:
                progress(done, len(scenarios), scenarios[i], r)

    workers = workers or available_cores()
    todo = list(range(len(scenarios)))
    try:
        work = (functools.partial(_run_experiments_chunk, signals=tuple(signals)) if signals
                else _run_experiments_chunk)
        run_chunks(chunks(scenarios, todo, workers), scenarios, work, record, workers)
    except Exception as exc:        # a worker died (BrokenProcessPool): the rest is its error
        for i, r in enumerate(results):
            if r is None:
                record([i], [exc])
    return results
