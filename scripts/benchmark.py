#!/usr/bin/env python3
"""Speed of every simulated diagram: simulated seconds per wall-clock second; throughput of
the laned Fig. 6 (scenario-steps per second and runs per minute at N = 1, 16, 256, 1000
lanes); one experiment-1 run against the previous release's, in the same run; a 1000-run
sweep's wall time and memory.

Each case is simulated from its initial state ``--runs`` times (default 5) for its duration
(one-DOF diagrams: 10 s) at the paper's 1e-4 s period; the table gives the median and the
spread. Also written to out/benchmark.md.

    .venv/bin/python scripts/benchmark.py [--runs 5] [--only NAME] [--out out]
        [--lanes] [--previous REV] [--sweep]

With ``--previous REV``: one experiment-1 run against the release's, alternating; with
``--lanes`` too, 1000 laned steps in contact against the release's; with ``--sweep`` too,
the 1000-run sweep now and at the release, alternating (two each).
"""
import argparse
import functools
import os
import platform
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from pydrake.systems.analysis import Simulator  # noqa: E402

from diagrams.controllers import PROPOSED, RFC_VELOCITY  # noqa: E402
from diagrams.report.catalog import benchmark_cases  # noqa: E402


def time_case(make, duration, runs):
    """Wall seconds of ``runs`` fresh simulations of ``duration`` simulated seconds."""
    walls = []
    for _ in range(runs):
        simulator = make()
        if not isinstance(simulator, Simulator):
            raise TypeError("a benchmark case must make a Simulator")
        simulator.Initialize()
        start = time.perf_counter()
        simulator.AdvanceTo(duration)
        walls.append(time.perf_counter() - start)
    return walls


def pydrake_call_costs(steps: int = 20000) -> dict:
    """What one step of a Python block costs in pydrake, measured here: a periodic update
    callback that does nothing (a diagram of 5 such blocks against one of 1), and one
    input-port ``Eval`` (timeit)."""
    import timeit

    from pydrake.systems.framework import DiagramBuilder, LeafSystem

    class Idle(LeafSystem):
        def __init__(self):
            super().__init__()
            self.u = self.DeclareVectorInputPort("u", 1)
            self.DeclareStateOutputPort("y", self.DeclareDiscreteState(1))
            self.DeclarePeriodicDiscreteUpdateEvent(1e-4, 0.0, lambda context, state: None)

    def per_step(n):
        b = DiagramBuilder()
        blocks = [b.AddSystem(Idle()) for _ in range(n)]
        for i, blk in enumerate(blocks):
            b.Connect(blk.get_output_port(0), blocks[(i + 1) % n].get_input_port(0))
        sim = Simulator(b.Build())
        sim.Initialize()
        start = time.perf_counter()
        sim.AdvanceTo(steps * 1e-4)
        return (time.perf_counter() - start) / steps

    callback = (per_step(5) - per_step(1)) / 4
    idle = Idle()
    ctx = idle.CreateDefaultContext()
    idle.u.FixValue(ctx, [1.0])
    n = 100000
    evaluation = timeit.timeit(lambda: idle.u.Eval(ctx), number=n) / n
    return {"callback_us": callback * 1e6, "eval_us": evaluation * 1e6}


LANE_COUNTS = (1, 4, 8, 16, 256, 1000)
LANE_SECONDS = 0.3          # simulated per lane measurement (3000 steps, contact included)


def lane_throughput(counts=LANE_COUNTS, seconds=LANE_SECONDS) -> list[dict]:
    """Scenario-steps per second of the laned Fig. 6 (experiment 1, (12), a surface 1 cm
    ahead so that every lane is in contact, stiffness and gains varied per lane), and the
    runs per minute this makes for 3 s runs."""
    import numpy as np
    from diagrams.sweep import run_lanes
    from diagrams.scenario import preset
    out = []
    for n in counts:
        rng = np.random.default_rng(n)
        S = [preset("exp1", RFC_VELOCITY).replace(duration=seconds)
             .with_value("surface.gap", 0.01)
             .with_value("surface.stiffness", float(rng.uniform(1e4, 1e5)))
             .with_value("control.K_v", float(rng.uniform(10, 30))) for _ in range(n)]
        start = time.perf_counter()
        rows = run_lanes(S)
        wall = time.perf_counter() - start
        assert all(r["error"] == "" for r in rows), [r["error"] for r in rows if r["error"]][:1]
        steps = n * seconds / 1e-4
        out.append({"lanes": n, "wall": wall, "steps_per_s": steps / wall,
                    "runs_per_min_3s": 60.0 * n / (wall * 3.0 / seconds)})
    return out


def previous_release_ratio(rev: str, runs: int = 7, duration: float = 3.0) -> dict:
    """Wall time of one experiment-1 run (proposed, 3 s) with this checkout and with the
    release ``rev`` (extracted with ``git archive``), alternating, in this run; the ratio of
    the fastest runs (the least disturbed by the shared machine) and of the medians."""
    import subprocess
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    old = _extract(rev)
    code = {
        "now": ("import sys, time; sys.path.insert(0, {root!r}); "
                "from diagrams.experiments import run_experiment; from diagrams.scenario import preset; "
                "s = preset('exp1', {c!r}).replace(duration={d}); t = time.perf_counter(); "
                "run_experiment(s); print(time.perf_counter() - t)"),
        # The release's own API: a scenario (diagrams.experiments, since the second
        # release) or the first release's fig6.run_experiment(controller, experiment).
        "previous": ("import sys, time; sys.path.insert(0, {root!r})\n"
                     "try:\n"
                     "    from diagrams.experiments import run_experiment\n"
                     "    from diagrams.scenario import preset\n"
                     "    s = preset('exp1', {c!r}).replace(duration={d})\n"
                     "    t = time.perf_counter(); run_experiment(s)\n"
                     "except ImportError:\n"
                     "    from diagrams.fig6 import run_experiment\n"
                     "    t = time.perf_counter(); run_experiment({c!r}, 'exp1', duration={d})\n"
                     "print(time.perf_counter() - t)"),
    }
    walls = {"now": [], "previous": []}
    for _ in range(runs):
        for name, src in code.items():
            where = root if name == "now" else old
            r = subprocess.run([sys.executable, "-c", src.format(root=where, d=duration,
                                                                 c=PROPOSED)],
                               capture_output=True, text=True, check=True, cwd=where)
            walls[name].append(float(r.stdout.strip().splitlines()[-1]))
    now, prev = statistics.median(walls["now"]), statistics.median(walls["previous"])
    best_now, best_prev = min(walls["now"]), min(walls["previous"])
    return {"now": now, "previous": prev, "ratio": now / prev, "runs": runs,
            "best_now": best_now, "best_previous": best_prev, "best_ratio": best_now / best_prev}


@functools.lru_cache(maxsize=None)
def _extract(rev: str) -> str:
    """The release ``rev`` of this repository in a temporary folder (``git archive``), once
    per run."""
    import subprocess
    import tempfile
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    old = tempfile.mkdtemp(prefix="previous_release_")
    archive = subprocess.run(["git", "-C", root, "archive", rev], capture_output=True, check=True)
    subprocess.run(["tar", "-x", "-C", old], input=archive.stdout, check=True)
    return old


LANED_STEP = (
    "import sys, time; sys.path.insert(0, {root!r})\n"
    "from pydrake.systems.analysis import Simulator\n"
    "from diagrams.scenario import preset\n"
    "from diagrams.fig6 import build_fig6, initialize\n"
    "S = [preset('exp1', {c!r}).replace(duration=3.0).with_value('surface.gap', 0.0005)\n"
    "     .with_value('surface.stiffness', 1e4 + 1e4 * (i % 10))\n"
    "     .with_value('control.K_v', 5 + 2.5 * ((i // 10) % 10))\n"
    "     .with_value('surface.damping', 5 + 5 * ((i // 100) % 10)) for i in range({n})]\n"
    "d = build_fig6(S); sim = Simulator(d)\n"
    "try:\n"                           # this tree's set-up; the second release's: none
    "    from diagrams.fig6 import fig6_setup\n"
    "    initialize(d, sim.get_mutable_context(), fig6_setup(S))\n"
    "except ImportError:\n"
    "    initialize(d, sim.get_mutable_context())\n"
    "sim.Initialize()\n"
    "sim.AdvanceTo(0.02); t = time.perf_counter(); sim.AdvanceTo(0.12)\n"
    "print(time.perf_counter() - t)\n")
"""1000 steps of a laned Fig. 6 (experiment 1, the sweep's grid of stiffness, ``K_v`` and
damping, the surface 0.5 mm ahead so that the lanes are in contact), after 200 steps."""


def previous_lanes_ratio(rev: str, rounds: int = 8, lanes: int = 500,
                         controller: str = RFC_VELOCITY) -> dict:
    """Wall time of :data:`LANED_STEP` with this checkout and with the release ``rev``,
    alternating (each in a fresh process), ``rounds`` times each: the fastest and the median
    of each, and their ratios (the fastest is the least disturbed by the shared machine)."""
    import subprocess
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    trees = {"now": root, "previous": _extract(rev)}
    walls = {"now": [], "previous": []}
    for i in range(rounds):
        for name in (("now", "previous") if i % 2 == 0 else ("previous", "now")):
            src = LANED_STEP.format(root=trees[name], c=controller, n=lanes)
            r = subprocess.run([sys.executable, "-c", src], capture_output=True, text=True,
                               check=True, cwd=trees[name])
            walls[name].append(float(r.stdout.strip().splitlines()[-1]))
    best = {k: min(v) for k, v in walls.items()}
    med = {k: statistics.median(v) for k, v in walls.items()}
    return {"rounds": rounds, "lanes": lanes, "controller": controller, "best": best,
            "median": med, "best_ratio": best["now"] / best["previous"],
            "ratio": med["now"] / med["previous"]}


def sweep_1000(out_dir: str, tree: str | None = None) -> dict:
    """``scripts/sweep.py`` over a 1000-run grid of three keys (experiment 1, 3 s, (12)):
    wall time and the peak memory of its processes."""
    import resource
    import shutil
    import subprocess
    root = tree or os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    shutil.rmtree(out_dir, ignore_errors=True)            # a fresh sweep, not a resumed one
    args = [sys.executable, os.path.join(root, "scripts", "sweep.py"), "--controller",
            RFC_VELOCITY, "--out", out_dir,
            "--grid", "surface.stiffness=" + ",".join(f"{k:g}" for k in
                                                     (1e4, 2e4, 3e4, 4e4, 5e4, 6e4, 7e4, 8e4, 9e4, 1e5)),
            "--grid", "control.K_v=" + ",".join(str(5 + 2.5 * i) for i in range(10)),
            "--grid", "surface.damping=" + ",".join(str(5 + 5 * i) for i in range(10))]
    start = time.perf_counter()
    r = subprocess.run(args, capture_output=True, text=True, cwd=root)
    wall = time.perf_counter() - start
    if r.returncode != 0:
        raise RuntimeError(r.stderr.strip().splitlines()[-1])
    rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0   # MiB (Linux: KiB)
    return {"wall": wall, "runs_per_min": 1000 * 60.0 / wall, "max_rss_mib": rss}


def previous_sweep_ratio(rev: str, out_dir: str, rounds: int = 2) -> dict:
    """:func:`sweep_1000` now and at release ``rev``, alternating (now, rev, rev, now, ...;
    ``rounds`` each): the walls and the ratio of the fastest."""
    trees = {"now": None, "previous": _extract(rev)}
    walls = {"now": [], "previous": []}
    for i in range(2 * rounds):
        name = ("now", "previous", "previous", "now")[i % 4]
        walls[name].append(sweep_1000(os.path.join(out_dir, f"benchmark_sweep_{name}"),
                                      trees[name])["wall"])
    best = {k: min(v) for k, v in walls.items()}
    return {"walls": walls, "best": best, "best_ratio": best["now"] / best["previous"]}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=5, help="runs per case, median reported (>= 1)")
    p.add_argument("--only", default=None, help="run only the case whose name contains this")
    p.add_argument("--out", default="out", help="folder for benchmark.md (default: out)")
    p.add_argument("--lanes", action="store_true", help="also the laned Fig. 6's throughput")
    p.add_argument("--previous", default=None, metavar="REV",
                   help="also one experiment-1 run against release REV (git), e.g. 77fd2a6")
    p.add_argument("--sweep", action="store_true", help="also a 1000-run sweep (minutes)")
    p.add_argument("--skip-diagrams", action="store_true", help="skip the per-diagram table")
    a = p.parse_args(argv)
    if a.runs < 1:
        print("benchmark.py: --runs must be >= 1", file=sys.stderr)
        return 2
    cases = [] if a.skip_diagrams else [c for c in benchmark_cases()
                                        if a.only is None or a.only in c[0]]
    if not cases and not a.skip_diagrams:
        print(f"benchmark.py: --only {a.only!r} matches no case", file=sys.stderr)
        return 2
    lines = [f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
             f"period 1e-4 s; median of {a.runs} runs.", "",
             "| diagram | simulated s per run | median wall s | simulated s / wall s | min-max |",
             "| --- | --- | --- | --- | --- |"]
    print("\n".join(lines), flush=True)
    for name, make, duration in cases:
        walls = time_case(make, duration, a.runs)
        med = statistics.median(walls)
        row = (f"| {name} | {duration:g} | {med:.2f} | {duration / med:.2f} x real time | "
               f"{duration / max(walls):.2f}-{duration / min(walls):.2f} |")
        lines.append(row)
        print(row, flush=True)
    costs = pydrake_call_costs()
    lines += ["", f"pydrake per-call costs here: one Python update callback "
              f"{costs['callback_us']:.1f} us per step, one input-port Eval {costs['eval_us']:.1f} us."]
    print("\n".join(lines[-2:]), flush=True)
    if a.lanes:
        lines += ["", "Laned Fig. 6 (experiment 1, (12), every lane in contact; "
                  f"{LANE_SECONDS:g} s simulated per measurement, one process):", "",
                  "| lanes N | wall s | scenario-steps / s | runs of 3 s per minute |",
                  "| --- | --- | --- | --- |"]
        for r in lane_throughput():
            lines.append(f"| {r['lanes']} | {r['wall']:.2f} | {r['steps_per_s']:.3g} | "
                         f"{r['runs_per_min_3s']:.1f} |")
            print(lines[-1], flush=True)
    if a.previous:
        r = previous_release_ratio(a.previous)
        lines += ["", f"One experiment-1 run (proposed, 3 s), {r['runs']} alternating runs each: "
                  f"fastest {r['best_now']:.2f} s now, {r['best_previous']:.2f} s at {a.previous} "
                  f"(ratio {r['best_ratio']:.3f}); medians {r['now']:.2f} s and "
                  f"{r['previous']:.2f} s (ratio {r['ratio']:.3f})."]
        print(lines[-1], flush=True)
    if a.previous and a.lanes:
        for controller in (RFC_VELOCITY, PROPOSED):
            r = previous_lanes_ratio(a.previous, rounds=5, controller=controller)
            lines += ["", f"1000 steps of {r['lanes']} lanes in contact ({controller}; "
                      f"{r['rounds']} alternating runs each): fastest {r['best']['now']:.2f} s "
                      f"now, {r['best']['previous']:.2f} s at {a.previous} (ratio "
                      f"{r['best_ratio']:.3f}); medians {r['median']['now']:.2f} s and "
                      f"{r['median']['previous']:.2f} s (ratio {r['ratio']:.3f})."]
            print(lines[-1], flush=True)
    if a.sweep:
        if a.previous:                     # now, release, release, now: the load shared
            r = previous_sweep_ratio(a.previous, a.out)
            lines += ["", f"1000-run sweep (experiment 1, 3 s, (12), a 10 x 10 x 10 grid of "
                      f"stiffness, K_v, damping; scripts/sweep.py, {os.cpu_count()} workers), "
                      f"now and {a.previous} alternating, two each: fastest "
                      f"{r['best']['now']:.0f} s now, {r['best']['previous']:.0f} s at "
                      f"{a.previous} (ratio {r['best_ratio']:.3f}); all: now "
                      f"{', '.join(f'{w:.0f}' for w in r['walls']['now'])} s, {a.previous} "
                      f"{', '.join(f'{w:.0f}' for w in r['walls']['previous'])} s."]
        else:
            r = sweep_1000(os.path.join(a.out, "benchmark_sweep"))
            lines += ["", f"1000-run sweep (experiment 1, 3 s, (12), a 10 x 10 x 10 grid of "
                      f"stiffness, K_v, damping; scripts/sweep.py, {os.cpu_count()} workers): "
                      f"{r['wall']:.0f} s wall, {r['runs_per_min']:.0f} runs per minute, "
                      f"largest process {r['max_rss_mib']:.0f} MiB."]
        print(lines[-1], flush=True)
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "benchmark.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
