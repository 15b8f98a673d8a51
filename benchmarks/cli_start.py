"""Start-up of the one-pose commands: wall and CPU time of a fresh ``stiffpose fk`` / ``stiffpose ik`` process,
against ``python -c "import stiffpose"`` and a bare interpreter in the same run (like against like).

    python benchmarks/cli_start.py [--repeats 9] [--top 15] [--json] [--src DIR ...]

Each command runs ``--repeats`` times in a fresh interpreter (``from stiffpose.cli import main; main()``, what
the ``stiffpose`` script runs, with this tree's ``src/`` — or each ``--src DIR``, e.g. another checkout's, to
compare a before and an after in the same run, interleaved — first on PYTHONPATH) after one discarded warm-up run
(a warm disk, numba's kernel cache filled, and the bytecode cache written: PYTHONDONTWRITEBYTECODE is
removed from the children's environment, as a pip install compiles the sources to ``.pyc``); reported are the median and the minimum of the wall time and
of the child's CPU time (user + sys: less sensitive to other work on the machine than the wall). Then the
heavy libraries each command leaves in ``sys.modules`` and the top importers of ``stiffpose fk`` by
``python -X importtime`` (cumulative and self time, µs).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: the documented one-pose invocations (README, docs/robots.md) on the bundled robot
COMMANDS = {
    "stiffpose fk": ["fk", "0,0,0,0,0,0"],
    "stiffpose fk --json": ["fk", "0.1,0.2,-0.3,0.4,0.5,0.6", "--json"],
    "stiffpose ik": ["ik", "0.8,0,0.9", "--abg", "0,180,0", "--deg"],
    "stiffpose ik --json": ["ik", "0.8,0,0.9", "--abg", "0,180,0", "--deg", "--json"],
}
ENTRY = "import sys; from stiffpose.cli import main; sys.argv[0] = 'stiffpose'; main()"
#: libraries a one-pose command does not need (numba: the compiled kernels of the batched hot paths)
HEAVY = ("numba", "llvmlite", "scipy", "scipy.stats", "scipy.optimize", "scipy.spatial", "trimesh", "fcl", "cvxpy",
         "casadi", "matplotlib", "plotly", "ortools", "ompl", "ruckig", "yourdfpy", "dask", "pydantic")
PROBE = ("import contextlib, io, json, sys\n"
         "from stiffpose.cli import main\n"
         "with contextlib.redirect_stdout(io.StringIO()):\n"
         "    try:\n"
         "        main(sys.argv[1:])\n"
         "    except SystemExit:\n"
         "        pass\n"
         "print(json.dumps(sorted(sys.modules)))\n")


def _env(src: Path = ROOT / "src") -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    return {**env, "PYTHONPATH": str(src) + os.pathsep + os.environ.get("PYTHONPATH", "")}


def run_once(argv: list[str], src: Path = ROOT / "src") -> tuple[float, float]:
    """Wall and CPU (user + sys) seconds of one fresh child ``argv`` with ``src`` first on its path."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run(argv, env=_env(src), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _label(name: str, src: Path, srcs: list) -> str:
    return name if len(srcs) == 1 else f"{name} [{src.parent.name}]"


def measure(repeats: int, srcs: list = (ROOT / "src",)) -> dict:
    """Every case (of every source tree in ``srcs``) run ``repeats`` times, interleaved (case by case within
    a round, so a burst of load from elsewhere falls on all of them):
    ``{name: {wall_median, wall_min, cpu_median, cpu_min}}`` [s]."""
    py = sys.executable
    base = {"python -c pass": [py, "-c", "pass"], 'python -c "import stiffpose"': [py, "-c", "import stiffpose"]}
    base.update({name: [py, "-c", ENTRY, *args] for name, args in COMMANDS.items()})
    cases = {(_label(name, src, srcs) if name != "python -c pass" else name): (argv, src)
             for name, argv in base.items() for src in srcs}
    for argv, src in cases.values():               # warm-up: the disk cache, numba's kernel cache
        run_once(argv, src)
    samples = {name: [] for name in cases}
    for _ in range(repeats):
        for name, (argv, src) in cases.items():
            samples[name].append(run_once(argv, src))
    return {name: {"wall_median": statistics.median(w for w, _ in s), "wall_min": min(w for w, _ in s),
                   "cpu_median": statistics.median(c for _, c in s), "cpu_min": min(c for _, c in s)}
            for name, s in samples.items()}


def heavy_modules(src: Path = ROOT / "src") -> dict:
    """The :data:`HEAVY` libraries (and subpackages) each command leaves in ``sys.modules``, and how many
    modules it loaded in all (``"modules"``)."""
    out, count = {}, {}
    for name, args in COMMANDS.items():
        p = subprocess.run([sys.executable, "-c", PROBE, *args], env=_env(src), capture_output=True, text=True,
                           check=True)
        mods = set(json.loads(p.stdout.strip().splitlines()[-1]))
        out[name], count[name] = [h for h in HEAVY if h in mods], len(mods)
    p = subprocess.run([sys.executable, "-c", "import json, sys, stiffpose; print(json.dumps(sorted(sys.modules)))"],
                       env=_env(src), capture_output=True, text=True, check=True)
    mods = set(json.loads(p.stdout))
    out['python -c "import stiffpose"'], count['python -c "import stiffpose"'] = [h for h in HEAVY if h in mods], len(mods)
    return {"heavy": out, "modules": count}


def importtime(args: list[str], top: int, src: Path = ROOT / "src") -> dict:
    """``python -X importtime`` of one command: the ``top`` modules by cumulative and by self time [µs]."""
    p = subprocess.run([sys.executable, "-X", "importtime", "-c", ENTRY, *args], env=_env(src), capture_output=True,
                       text=True)
    rows = []
    for line in p.stderr.splitlines():
        if not line.startswith("import time:") or "self [us]" in line:
            continue
        self_us, cum_us, name = line[len("import time:"):].split("|")
        rows.append((name.rstrip(), int(self_us), int(cum_us)))
    by_cum = sorted(rows, key=lambda r: -r[2])[:top]
    by_self = sorted(rows, key=lambda r: -r[1])[:top]
    return {"total_us": sum(r[1] for r in rows), "modules": len(rows),
            "cumulative": [(n.strip(), c) for n, _, c in by_cum], "self": [(n.strip(), s) for n, s, _ in by_self]}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=9, help="fresh processes per case (after one warm-up)")
    ap.add_argument("--top", type=int, default=15, help="importers listed from -X importtime")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    ap.add_argument("--src", type=Path, action="append",
                    help="a source tree to run (repeatable: the trees' runs interleaved); default this tree's src/")
    a = ap.parse_args(argv)
    srcs = [p.resolve() for p in a.src] if a.src else [ROOT / "src"]
    times = measure(a.repeats, srcs)
    per_src = {str(src): {"heavy": heavy_modules(src), "importtime_fk": importtime(COMMANDS["stiffpose fk"], a.top, src)}
               for src in srcs}
    if a.json:
        print(json.dumps({"repeats": a.repeats, "times_s": times, "trees": per_src}, indent=1))
        return
    print(f"fresh processes, {a.repeats} runs each after a warm-up; seconds "
          f"(load average {os.getloadavg()[0]:.2f} at the end, {os.cpu_count()} cores)")
    print(f"  {'case':<46s} {'wall med':>9s} {'wall min':>9s} {'cpu med':>9s} {'cpu min':>9s}")
    for name, t in times.items():
        print(f"  {name:<46s} {t['wall_median']:9.3f} {t['wall_min']:9.3f} {t['cpu_median']:9.3f} {t['cpu_min']:9.3f}")
    for src, d in per_src.items():
        heavy, imp = d["heavy"], d["importtime_fk"]
        print(f"{src}: heavy libraries in sys.modules after the command (modules loaded in all):")
        for name, mods in heavy["heavy"].items():
            print(f"  {name:<34s} {', '.join(mods) or '—'} ({heavy['modules'][name]})")
        print(f"  python -X importtime, stiffpose fk: {imp['modules']} modules, {imp['total_us'] / 1e6:.3f} s of "
              f"imports (sum of self times); top {a.top}, µs:")
        print(f"    {'cumulative':<44s} {'':>9s}   {'self':<36s}")
        for (nc, c), (ns, s) in zip(imp["cumulative"], imp["self"]):
            print(f"    {nc:<44s} {c:9d}   {ns:<36s} {s:9d}")


if __name__ == "__main__":
    main()
