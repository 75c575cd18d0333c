"""``vls-sweep``: map where the walker walks: a parameter sweep of vls-walk runs on Dask.

    vls-sweep --base SCENARIO [--set KEY=VALUE]... [--grid KEY=V1,V2,...]...
              [--random KEY=LO:HI]... [--samples N] [--seed S] [--study NAME]
              --duration S --out DIR [--workers N | --scheduler ADDRESS]
              [--resume] [--force] [--quiet]
    vls-sweep --base SCENARIO [--set KEY=VALUE]... --alone KEY=V1,V2,...|KEY=+-P% ...
              --duration S --out DIR [...]

KEY is a dotted scenario key, a list element by index: ``controller.kp[2]``,
``pose_sensor.sample_period_s``, ``ground_friction`` (diagrams/sweep.py).
``--set`` fixes a key for every run; ``--grid`` keys form a full grid (in the
order given, the last varying fastest); ``--random`` keys are drawn uniformly
in [LO, HI] (integers inclusive), ``--samples`` draws, seeded by ``--seed``
(default 0; the same seed gives the same runs). ``--study NAME`` fills the
spec with one of the studies of diagrams/studies.py (``gains``,
``feedforward``, ``camera``, ``push``, ``terrain``, ``payload``): ``--grid``
or ``--random`` of a key the study sweeps replaces that axis (a coarser grid,
say), ``--set`` of a key it fixes replaces that value, other keys add to it.
``--alone`` is the one-key-at-a-time sweep that checks a walker's region
along each of its values: run 0 is the base itself (the centre), then each
value of each ``--alone`` key with only that key changed; ``KEY=+-10%``
gives the base's value x 0.9 and x 1.1 (it excludes ``--grid``, ``--random``
and ``--study``; ``--set`` keys apply to every run, the centre too).
Every key and value, and every run's scenario (diagrams/scenario.py's
validation), is checked before any run starts: a bad one is one ``error:``
line naming it, exit status 2, nothing written.

Engine (diagrams/engine.py): by default a Dask LocalCluster of ``--workers``
processes (default: one per core), one thread each; ``--scheduler
tcp://HOST:PORT`` runs on an existing Dask cluster instead (docs/sweep.md).
Each task carries only the run's scenario as YAML text; each worker builds
its own diagram and walks it (diagrams/simulate.py, the walk of vls-walk).

Output in DIR (a folder this program marks as its own; docs/sweep.md):

- ``runs.parquet``: one row per run: ``run_id``, ``overrides`` (JSON text of
  the run's --set, --grid, --random and --alone values), one column per
  swept key named by the key (a key varied alone holds the base's value in
  the runs that leave it alone), then ``fell``, ``fell_at_s``, ``fall_reason``,
  ``survival_s`` (the fall's time, or the simulated time when it did not
  fall), ``steps``, ``mean_step_length_m``, ``mean_speed_kmh``,
  ``cycle_fraction``, ``cycle_subsequence_fraction``,
  ``neck_limit_cycle_rms_m``, ``mean_waist_height_m``,
  ``mean_knee_flexion_rad`` (support knee), ``wall_s``, ``error`` (empty when
  the run finished; the outcome columns are then empty), and with the DRM
  monitor on ``drmsi_mean``, ``rmsi_mean``, ``rmsi_mean_step_range``. The
  definitions are vls-walk's; the means are over the samples after the first
  5 leg exchanges (diagrams/sweep.py);
- ``runs.jsonl``: the same rows, one JSON line appended (and flushed to disk)
  as each run finishes: what ``--resume`` reads;
- ``sweep.json``: the command, the spec, the number of runs, finished,
  failed (with their errors), still to run, the wall time, the workers, and
  the status (``running``, ``interrupted``, ``complete``);
- figures (diagrams/sweep_figures.py): for two grid keys, heat maps of
  survival time, steps, step length and speed over the two values (the last
  three where it walks), the base scenario's point (or the study's own)
  marked; for one grid key, each outcome against it; for random keys, each
  outcome against each key; for keys varied alone, each outcome against each
  key's values, the centre among them (``outcomes_alone.png``); and
  ``table.md``, the runs as a table (for keys varied alone, first the region
  along each key: how far each side of the base it walks).

A run that raises is a row with its ``error``, never the end of the sweep.
Each finished run is on disk at once, so ``--resume`` (same spec, or no spec
arguments at all: the spec is read from sweep.json) after a crash or Ctrl-C
repeats none of them; Ctrl-C cancels what is pending, keeps what finished,
writes the table and exits with status 130 (SIGTERM the same). A progress line on stderr shows
runs done / total, failures and the time left (``--quiet``: none).

Exit status: 0 when the sweep is complete (failed runs are rows), 2 on bad
input, 130 when interrupted.
"""

from __future__ import annotations

import json
import math
import os
import shlex
import signal
import sys
import time
from pathlib import Path

from diagrams.cli import StopRequests
from diagrams.diagram_cli import OneLineArgumentParser
from diagrams.sweep import (
    DRM_COLUMNS, OUTCOME_COLUMNS, SweepError, SweepSpec, alone_values, overrides_json, parse_value,
    resolve_key, resolve_keys, scenario_for_run)

__all__ = ["main", "build_spec", "read_rows", "SWEEP_FILE", "RUNS_FILE", "JOURNAL_FILE"]

SWEEP_FILE = "sweep.json"
RUNS_FILE = "runs.parquet"
JOURNAL_FILE = "runs.jsonl"
# runs.parquet is rewritten at most this often while runs finish (and at the end).
TABLE_REWRITE_PERIOD_S = 5.0


def _parser() -> OneLineArgumentParser:
    p = OneLineArgumentParser(
        prog="vls-sweep",
        description="A parameter sweep of vls-walk runs on Dask: where the walker walks.")
    p.add_argument("--base", help="base scenario: a name in diagrams/scenarios/ or a YAML file")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="fix a scenario key for every run (repeatable)")
    p.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2,...",
                   help="a grid axis (repeatable; the axes form a full grid)")
    p.add_argument("--random", action="append", default=[], metavar="KEY=LO:HI",
                   help="a key drawn uniformly in [LO, HI] (repeatable)")
    p.add_argument("--alone", action="append", default=[], metavar="KEY=V1,V2,...|KEY=+-P%",
                   help="vary this key alone from the base (repeatable; +-10%% = the base's "
                        "value x 0.9 and x 1.1); excludes --grid, --random and --study")
    p.add_argument("--samples", type=int, default=None, help="random draws (with --random)")
    p.add_argument("--seed", type=int, default=None, help="seed of the random draws (default 0)")
    p.add_argument("--study", default=None, help="a named study that fills the spec (docs/sweep.md)")
    p.add_argument("--duration", type=float, default=None, help="simulated time of each run [s]")
    p.add_argument("--out", required=True, help="output folder")
    engine = p.add_mutually_exclusive_group()
    engine.add_argument("--workers", type=int, default=None,
                        help="worker processes of the local Dask cluster (default: one per core)")
    engine.add_argument("--scheduler", default=None,
                        help="address of an existing Dask scheduler, tcp://HOST:PORT")
    p.add_argument("--resume", action="store_true",
                   help="go on with the sweep in DIR, running only what has no row yet")
    p.add_argument("--force", action="store_true",
                   help="replace an existing output folder written by this project")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    return p


def _split_assignment(text: str, option: str) -> tuple[str, str]:
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise SweepError(f"{option} '{text}': expected KEY=VALUE")
    return key.strip(), value


def build_spec(args, base_scenario) -> tuple[SweepSpec, dict]:
    """The sweep spec of the command line, and {key: ResolvedKey}; SweepError when bad."""
    from diagrams.studies import STUDIES

    sets, grid, random_ = [], [], []
    study = None
    if args.study is not None:
        if args.study not in STUDIES:
            raise SweepError(f"--study '{args.study}': unknown study (known: {', '.join(STUDIES)})")
        study = STUDIES[args.study]
        sets = [(k, v) for k, v in study.sets]
        grid = [(k, list(v)) for k, v in study.grid]
    # Every key of the command, checked together (keys may add list
    # elements that other keys address: pushes[0] and pushes[1]).
    keys = [k for k, _ in sets + grid]
    if args.alone and (args.grid or args.random or args.study):
        raise SweepError("--alone varies each key alone from the base: it cannot be combined "
                         "with --grid, --random or --study")
    for option, texts in (("--grid", args.grid), ("--random", args.random), ("--set", args.set),
                          ("--alone", args.alone)):
        keys += [_split_assignment(text, option)[0] for text in texts]
    resolved = resolve_keys(keys, base_scenario)

    def resolve(key):
        return resolved[key]

    user_grid, user_random, user_sets = [], [], []
    for text in args.grid:
        key, values_text = _split_assignment(text, "--grid")
        r = resolve(key)
        items = [v for v in values_text.split(",")]
        if not values_text.strip() or any(not v.strip() for v in items):
            raise SweepError(f"--grid '{text}': expected KEY=V1,V2,... with no empty value")
        values = [parse_value(r, v) for v in items]
        if len(set(map(repr, values))) != len(values):
            raise SweepError(f"--grid '{text}': a value is repeated")
        user_grid.append((key, values))
    for text in args.random:
        key, range_text = _split_assignment(text, "--random")
        r = resolve(key)
        if r.value_type not in (float, int):
            raise SweepError(f"--random '{text}': key '{key}' is a {r.value_type.__name__}, "
                             f"only numbers can be drawn")
        lo_text, sep, hi_text = range_text.partition(":")
        if not sep:
            raise SweepError(f"--random '{text}': expected KEY=LO:HI")
        lo, hi = parse_value(r, lo_text), parse_value(r, hi_text)
        if not lo < hi:
            raise SweepError(f"--random '{text}': LO must be below HI")
        user_random.append((key, (lo, hi)))
    user_alone = []
    for text in args.alone:
        key, values_text = _split_assignment(text, "--alone")
        user_alone.append((key, alone_values(resolve(key), values_text)))
    for text in args.set:
        key, value_text = _split_assignment(text, "--set")
        user_sets.append((key, parse_value(resolve(key), value_text)))
    for key, _ in sets + grid:
        resolve(key)

    # The user's axes replace a study's axis of the same key; other keys add.
    user_axis_keys = {k for k, _ in user_grid} | {k for k, _ in user_random}
    grid = [(k, v) for k, v in grid if k not in user_axis_keys]
    study_grid_keys = [k for k, _ in (study.grid if study else [])]
    merged = []
    for key in study_grid_keys:  # keep the study's axis order where the user replaced one
        merged += [(k, v) for k, v in user_grid if k == key] or [(k, v) for k, v in grid if k == key]
    merged += [(k, v) for k, v in user_grid if k not in study_grid_keys]
    grid = merged
    user_set_keys = {k for k, _ in user_sets}
    sets = [(k, v) for k, v in sets if k not in user_set_keys and k not in user_axis_keys] + user_sets

    seen = {}
    for option, items in (("--set", sets), ("--grid", grid), ("--random", user_random),
                          ("--alone", user_alone)):
        for key, _ in items:
            if key in seen:
                raise SweepError(f"key '{key}' is given twice ({seen[key]} and {option})")
            seen[key] = option
    if user_random:
        if args.samples is None:
            raise SweepError("--random needs --samples N")
        if args.samples < 1:
            raise SweepError(f"--samples must be >= 1, got {args.samples}")
    elif args.samples is not None:
        raise SweepError("--samples needs a --random key")
    if args.seed is not None and not user_random:
        raise SweepError("--seed needs a --random key")
    if not grid and not user_random and not user_alone:
        raise SweepError("nothing to sweep: give --grid, --random, --alone or --study")
    if args.duration is None:
        raise SweepError("--duration is required")
    if not (math.isfinite(args.duration) and args.duration > 0):
        raise SweepError(f"--duration must be a positive number of seconds, got {args.duration:g}")
    spec = SweepSpec(base=args.base, duration_s=float(args.duration), sets=sets, grid=grid,
                     random=user_random, samples=args.samples or 0,
                     seed=args.seed if args.seed is not None else 0,
                     study=args.study or "", alone=user_alone)
    return spec, resolved


def _has_spec_arguments(args) -> bool:
    return any([args.base, args.set, args.grid, args.random, args.alone, args.samples is not None,
                args.seed is not None, args.study, args.duration is not None])


# ---------------------------------------------------------------- table
def _column_names(spec: SweepSpec, drm: bool) -> list[str]:
    return ["run_id", "overrides", *spec.swept_keys(), *OUTCOME_COLUMNS,
            *(DRM_COLUMNS if drm else ())]


def read_rows(folder: Path) -> dict[int, dict]:
    """The rows of runs.jsonl by run_id (a line cut short by a crash is ignored)."""
    rows = {}
    journal = Path(folder) / JOURNAL_FILE
    if not journal.exists():
        return rows
    for line in journal.read_text().splitlines():
        try:
            row = json.loads(line)
        except ValueError:
            continue  # the last line of a killed sweep may be incomplete
        if isinstance(row, dict) and "run_id" in row:
            rows[int(row["run_id"])] = row
    return rows


def _write_table(folder: Path, rows: dict, spec: SweepSpec, resolved: dict, drm: bool) -> None:
    """runs.parquet from the rows (typed columns), written to a temporary file and renamed."""
    import pandas as pd

    columns = _column_names(spec, drm)
    ordered = [rows[k] for k in sorted(rows)]
    frame = pd.DataFrame([{c: row.get(c) for c in columns} for row in ordered], columns=columns)
    kinds = {"run_id": "int64", "overrides": "string", "fell": "boolean", "steps": "Int64",
             "fall_reason": "string", "error": "string"}
    for key in spec.swept_keys():
        t = resolved[key].value_type
        kinds[key] = {float: "float64", int: "Int64", bool: "boolean", str: "string"}[t]
    for c in columns:
        if c not in kinds:
            kinds[c] = "float64"
    frame = frame.astype(kinds)
    tmp = folder / f".{RUNS_FILE}.tmp"
    frame.to_parquet(tmp, index=False)
    os.replace(tmp, folder / RUNS_FILE)


def _write_json_atomic(path: Path, data: dict) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    os.replace(tmp, path)


# ---------------------------------------------------------------- progress
def _clock(seconds: float) -> str:
    seconds = int(round(max(seconds, 0)))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class _Progress:
    """One progress line on stderr: rewritten in place on a terminal, else at most every 10 s."""

    def __init__(self, total: int, already: int, failed: int, quiet: bool):
        self.total, self.done, self.failed = total, already, failed
        self.ran = 0
        self.quiet = quiet
        self.tty = sys.stderr.isatty()
        self.t0 = time.perf_counter()
        self.last = -math.inf

    def update(self, failed: bool, final: bool = False) -> None:
        if not final:
            self.done += 1
            self.ran += 1
            self.failed += int(failed)
        if self.quiet:
            return
        now = time.perf_counter()
        if not (self.tty or final or now - self.last >= 10.0 or self.done == self.total):
            return
        self.last = now
        elapsed = now - self.t0
        left = self.total - self.done
        eta = f"~{_clock(elapsed / self.ran * left)} left" if self.ran and left else (
            "done" if not left else "time left unknown")
        line = (f"runs {self.done}/{self.total}, {self.failed} failed, "
                f"elapsed {_clock(elapsed)}, {eta}")
        if self.tty:
            sys.stderr.write("\r" + line.ljust(70) + ("\n" if final else ""))
        else:
            sys.stderr.write(line + "\n")
        sys.stderr.flush()


# ---------------------------------------------------------------- main
def _prepare(args):
    """Everything checked before any work: returns what the run needs, or raises."""
    from diagrams.output import OutputError, check_output, is_marked
    from diagrams.scenario import ScenarioError, dump_scenario, load_scenario

    import importlib.util

    if importlib.util.find_spec("diagrams.simulate") is None:  # lands with the redesign-core work
        raise SweepError("vls-sweep needs diagrams/simulate.py (simulate_walk), not installed here")
    out = Path(args.out)
    stored = None
    if args.resume:
        if args.force:
            raise SweepError("--resume and --force exclude each other")
        if not (out / SWEEP_FILE).is_file() or not is_marked(out):
            raise SweepError(f"--resume: '{out}' holds no sweep of vls-sweep (no {SWEEP_FILE})")
        try:
            stored = json.loads((out / SWEEP_FILE).read_text())
            stored_spec = SweepSpec.from_json(stored["spec"])
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise SweepError(f"--resume: '{out / SWEEP_FILE}' cannot be read ({e})") from None
    if args.workers is not None and args.workers < 1:
        raise SweepError(f"--workers must be >= 1, got {args.workers}")
    if args.scheduler is not None and not args.scheduler.strip():
        raise SweepError("--scheduler: empty address")

    if args.resume and not _has_spec_arguments(args):
        spec = stored_spec
        base_name = spec.base
    else:
        if not args.base:
            raise SweepError("--base is required")
        base_name = args.base
        spec = None
    try:
        base = load_scenario(base_name)
    except ScenarioError as e:
        raise SweepError(f"--base: {e}") from None
    if spec is None:
        spec, resolved = build_spec(args, base)
    else:
        resolved = resolve_keys([k for k, _ in spec.sets] + spec.swept_keys(), base)
    if args.resume and spec.to_json() != stored_spec.to_json():
        raise SweepError(f"--resume: this spec differs from the one in '{out / SWEEP_FILE}' "
                         f"(give the same arguments, or none but --out and --resume)")

    runs = spec.runs()
    tasks = []
    drm = None
    for run in runs:
        scenario = scenario_for_run(base, resolved, run["overrides"])
        drm = scenario.drm_monitor.enabled if drm is None else drm
        if scenario.drm_monitor.enabled != drm:
            raise SweepError("drm_monitor.enabled differs between runs: sweep it in two sweeps")
        tasks.append({"run_id": run["run_id"], "overrides": run["overrides"],
                      "scenario_yaml": dump_scenario(scenario), "duration_s": spec.duration_s})
    if not args.resume:
        try:
            check_output(out, force=args.force)
        except OutputError as e:
            raise SweepError(str(e)) from None
    return out, spec, resolved, tasks, bool(drm), stored


def _row_for(task: dict, spec: SweepSpec, resolved: dict, outcome: dict) -> dict:
    row = {"run_id": task["run_id"], "overrides": overrides_json(task["overrides"])}
    for key in spec.swept_keys():
        # A key varied alone holds the base's value in the runs that leave it alone.
        row[key] = task["overrides"].get(key, resolved[key].base_value)
    row.update(outcome)
    row["run_id"] = task["run_id"]
    return row


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        out, spec, resolved, tasks, drm, stored = _prepare(args)
    except SweepError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    argv = sys.argv[1:] if argv is None else list(argv)
    command = "vls-sweep " + " ".join(shlex.quote(a) for a in argv)
    return _run(args, command, out, spec, resolved, tasks, drm, stored)


def _run(args, command: str, out: Path, spec: SweepSpec, resolved: dict, tasks: list, drm: bool,
         stored) -> int:
    # The table's libraries are imported whole before any run starts: a Ctrl-C
    # that lands inside a first (lazy) import of pandas would leave it half
    # initialized, and the table of what finished could not be written.
    import pandas  # noqa: F401
    import pyarrow  # noqa: F401

    from diagrams.engine import Engine, EngineError
    from diagrams.output import prepare_output
    from diagrams.sweep import error_row, run_task

    rows = {}
    sessions = []
    if args.resume:
        rows = {k: v for k, v in read_rows(out).items()
                if k < len(tasks) and v.get("overrides") == overrides_json(tasks[k]["overrides"])}
        sessions = list(stored.get("sessions", []))
    pending = [t for t in tasks if t["run_id"] not in rows]

    def sweep_json(status: str, wall_s: float, engine_info: dict | None) -> dict:
        failures = [{"run_id": r["run_id"], "overrides": r["overrides"], "error": r["error"]}
                    for r in (rows[k] for k in sorted(rows)) if r.get("error")]
        return {
            "program": "vls-sweep",
            "command": stored["command"] if stored else command,
            "commands": (stored.get("commands", [stored["command"]]) if stored else []) + (
                [command] if stored else [command]),
            "spec": spec.to_json(),
            "columns": _column_names(spec, drm),
            "status": status,
            "runs": len(tasks),
            "finished": len(rows),
            "failed": len(failures),
            "to_run": len(tasks) - len(rows),
            "failures": failures,
            "wall_s": sum(s["wall_s"] for s in sessions) + wall_s,
            "sessions": sessions + [{"started_utc": started_utc, "wall_s": wall_s,
                                     "ran": len(rows) - already, "engine": engine_info}],
            "engine": engine_info,
        }

    started_utc = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    already = len(rows)
    wall0 = time.perf_counter()
    if not args.resume:
        with prepare_output(out, force=args.force, program="vls-sweep") as folder:
            _write_json_atomic(folder / SWEEP_FILE, sweep_json("running", 0.0, None))
            (folder / JOURNAL_FILE).touch()
    with StopRequests(interrupt_at_once=True) as stop:
        engine_info = None
        status = "running"
        exit_code = 0
        last_table = -math.inf
        progress = _Progress(len(tasks), len(rows), sum(1 for r in rows.values() if r.get("error")),
                             args.quiet)
        engine = Engine(workers=args.workers, scheduler=args.scheduler)
        journal = open(out / JOURNAL_FILE, "a")
        try:
            try:
                if pending:
                    engine.start()
                    engine_info = engine.describe()
                if not args.quiet:
                    where = (f"{engine_info['workers']} workers ({engine_info['kind']} "
                             f"{engine_info['scheduler']})" if engine_info else "nothing to run")
                    print(f"vls-sweep: {len(tasks)} runs of {spec.duration_s:g} s "
                          f"({len(rows)} already in {out}), {where}", file=sys.stderr, flush=True)
                _write_json_atomic(out / SWEEP_FILE, sweep_json("running", 0.0, engine_info))
                by_id = {t["run_id"]: t for t in pending}
                payloads = [{"run_id": t["run_id"], "scenario_yaml": t["scenario_yaml"],
                             "duration_s": t["duration_s"]} for t in pending]
                for result in (engine.map_unordered(run_task, payloads, key_prefix="vls-run",
                                                    poll=stop.raise_if_requested)
                               if pending else ()):
                    task = by_id[result.payload["run_id"]]
                    outcome = result.value if not result.error else error_row(result.error, drm=drm)
                    if not result.error:
                        outcome = {k: v for k, v in outcome.items() if k != "run_id"}
                    row = _row_for(task, spec, resolved, outcome)
                    rows[task["run_id"]] = row
                    journal.write(json.dumps(row) + "\n")
                    journal.flush()
                    os.fsync(journal.fileno())
                    progress.update(failed=bool(row.get("error")))
                    stop.raise_if_requested()
                    now = time.perf_counter()
                    if now - last_table >= TABLE_REWRITE_PERIOD_S:
                        _write_table(out, rows, spec, resolved, drm)
                        _write_json_atomic(out / SWEEP_FILE,
                                           sweep_json("running", now - wall0, engine_info))
                        last_table = now
                status = "complete"
            except EngineError as e:
                print(f"error: {e}", file=sys.stderr)
                status, exit_code = "engine failed", 2
            except KeyboardInterrupt:  # SIGINT or SIGTERM (StopRequests)
                status, exit_code = "interrupted", 130
            # Keep what finished: the table, sweep.json; a second Ctrl-C waits for this.
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            journal.close()
            _write_table(out, rows, spec, resolved, drm)
            _write_json_atomic(out / SWEEP_FILE, sweep_json(status, time.perf_counter() - wall0, engine_info))
            engine.close(abort=status == "interrupted")
            if status == "complete":
                from diagrams.sweep_figures import write_figures

                write_figures(out, spec, resolved, rows, drm=drm)
        finally:
            engine.close()
    failed = sum(1 for r in rows.values() if r.get("error"))
    if not args.quiet and progress.tty:
        progress.update(failed=False, final=True)
    if status == "complete":
        print(f"{len(rows)} runs ({len(rows) - already} run now, {failed} failed) -> {out}")
    elif exit_code == 130:
        print(f"interrupted: {len(rows)} of {len(tasks)} runs kept in {out} "
              f"(go on with: vls-sweep --out {shlex.quote(str(out))} --resume)", file=sys.stderr)
    return exit_code


if __name__ == "__main__":
    sys.exit(main())
