"""Parameter sweeps of the walking scenario: keys, the run list, one run, the table row.

A sweep is a base scenario, a few *dotted keys* set to fixed values
(``--set``), a full grid over other keys (``--grid``) and seeded uniform
samples of others (``--random``); ``vls-sweep`` (diagrams/sweep_cli.py) runs
it on the engine (diagrams/engine.py). This module is the part that does not
need a cluster:

- :func:`resolve_key` checks a key such as ``controller.kp[2]`` against the
  typed scenario (diagrams/scenario.py) and names what is wrong with it
  (:func:`resolve_keys` checks a sweep's keys together, so that keys may add
  several list elements, ``pushes[0]`` and ``pushes[1]``);
  :func:`parse_value` reads a value of the key's type;
- :class:`SweepSpec` holds the sweep and :meth:`SweepSpec.runs` lists its
  runs (the grid in row-major order of the keys as given, then, for random
  keys, one seeded sample per run), each with a ``run_id`` (its position);
- :func:`scenario_for_run` applies a run's overrides to the base and
  validates the result (:func:`diagrams.scenario.validate_scenario`);
- :func:`run_task` is what a worker process runs: the scenario (as YAML
  text), the walk, and the table row of :data:`OUTCOME_COLUMNS`.

Key syntax: field names joined by dots, a list element by ``[index]``
(``controller.kp[2]``, ``target.position_m[0]``), an entry of a map by its
name (``joint_pd.gains.knees.kp``; the entry must be in the base). A key
of the old flat controller section (``controller.knee_pd_kp``) is refused
with its new place (diagrams.scenario.MOVED_KEYS). A key must name one
number, integer, boolean or string. In a list of groups (a list of pushes,
say) the index one past the end adds an element with its default values, so
``--set disturbances.pushes[0].time_s=2`` works on a scenario with no push.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import json
import math
import re
import typing
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "KeyError_", "SweepError", "ResolvedKey", "SweepSpec", "resolve_key", "resolve_keys", "parse_value",
    "alone_values",
    "apply_override", "scenario_for_run", "run_task", "OUTCOME_COLUMNS", "DRM_COLUMNS",
    "row_from_walk", "error_row", "step_length_alternation",
]

# Table columns after run_id, overrides and the swept keys (see vls-sweep's
# doc for their definitions).
OUTCOME_COLUMNS = (
    "fell", "fell_at_s", "fall_reason", "survival_s", "steps", "mean_step_length_m",
    "mean_speed_kmh", "cycle_fraction", "cycle_subsequence_fraction", "neck_limit_cycle_rms_m",
    "mean_waist_height_m", "mean_knee_flexion_rad", "step_length_alternation_m", "wall_s",
    "error")
# Added when the runs have the DRM monitor on.
DRM_COLUMNS = ("drmsi_mean", "rmsi_mean", "rmsi_mean_step_range")

_SEGMENT = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[[0-9]+\])*)$")


class SweepError(ValueError):
    """A bad sweep: a key, a value, a range or a combination; the message names it."""


KeyError_ = SweepError  # the name tests and callers may use for a bad key


@dataclass(frozen=True)
class ResolvedKey:
    """A checked dotted key: its path and the type of the value it names."""

    # The key as written (the table's column name).
    key: str
    # Path: field names (str) and list indices (int), in order.
    path: tuple
    # float, int, bool or str.
    value_type: type
    # Its value in the base scenario (None when the key adds a list element).
    base_value: typing.Any


def _fields_of(schema) -> dict | None:
    """{field name: type} of a dataclass or of a Drake config struct (``__fields__``); else None."""
    if dataclasses.is_dataclass(schema):
        return dict(typing.get_type_hints(schema))
    drake_fields = getattr(schema, "__fields__", None)
    if isinstance(drake_fields, tuple) and all(hasattr(f, "name") for f in drake_fields):
        return {f.name: f.type for f in drake_fields}
    return None


def _split(key: str) -> tuple:
    path = []
    for segment in key.split("."):
        match = _SEGMENT.match(segment)
        if not match:
            raise SweepError(f"key '{key}': '{segment}' is not a field name (letters, digits, _, "
                             f"optional [index])")
        path.append(match.group(1))
        path.extend(int(i) for i in re.findall(r"\[([0-9]+)\]", match.group(2)))
    return tuple(path)


def resolve_key(key: str, base) -> ResolvedKey:
    """Checks ``key`` against the type of ``base`` (a Scenario); SweepError names the problem."""
    if not key:
        raise SweepError("empty key")
    path = _split(key)
    from diagrams.scenario import moved_key_message

    moved = moved_key_message(key)
    if moved is not None:
        raise SweepError(f"key '{key}' {moved}")
    schema, value = type(base), base
    walked = ""
    for step in path:
        if isinstance(step, str) and typing.get_origin(schema) is dict:
            # An entry of a map (joint_pd.gains.<joint or group>): it must exist.
            entries = value if value is not None else {}
            if step not in entries:
                listed = ", ".join(sorted(entries)) or "none"
                raise SweepError(f"key '{key}': '{walked}' has no entry '{step}' (entries: "
                                 f"{listed})")
            schema = typing.get_args(schema)[1]
            value = entries[step]
            walked = f"{walked}.{step}"
        elif isinstance(step, str):
            fields = _fields_of(schema)
            if fields is None:
                raise SweepError(f"key '{key}': '{walked}' is a value, it has no field '{step}'")
            if step not in fields:
                close = difflib.get_close_matches(step, list(fields), n=3)
                hint = (f"did you mean {' or '.join(repr(c) for c in close)}?" if close
                        else f"known: {', '.join(sorted(fields))}" if len(fields) <= 12
                        else f"{len(fields)} keys, see diagrams/scenario.py")
                raise SweepError(f"key '{key}': unknown key '{step}'"
                                 + (f" in '{walked}'" if walked else "") + f" ({hint})")
            schema = fields[step]
            value = getattr(value, step) if value is not None else None
            walked = f"{walked}.{step}" if walked else step
        else:
            if typing.get_origin(schema) is not list:
                raise SweepError(f"key '{key}': '{walked}' is not a list, it takes no index")
            (item,) = typing.get_args(schema)
            length = len(value) if value is not None else 0
            appendable = dataclasses.is_dataclass(item) and step == length
            if step >= length and not appendable:
                raise SweepError(f"key '{key}': index {step} out of range ('{walked}' has "
                                 f"{length} element{'s' if length != 1 else ''})")
            schema = item
            # A new element (one past the end) is looked up in its defaults.
            value = value[step] if step < length else item()
            walked = f"{walked}[{step}]"
    if _fields_of(schema) is not None:
        names = list(_fields_of(schema))
        listed = ", ".join(names[:8]) + (", ..." if len(names) > 8 else "")
        raise SweepError(f"key '{key}' is a group; name one of its fields ({listed})")
    if typing.get_origin(schema) is list:
        raise SweepError(f"key '{key}' is a list; name one element, e.g. '{key}[0]'")
    if typing.get_origin(schema) is dict:
        raise SweepError(f"key '{key}' is a map; name one entry and its field, e.g. "
                         f"'{key}.{next(iter(value), 'NAME')}.kp'")
    if schema not in (float, int, bool, str):
        raise SweepError(f"key '{key}': values of type {schema} cannot be swept")
    return ResolvedKey(key=key, path=path, value_type=schema, base_value=value)


def resolve_keys(keys, base) -> dict:
    """{key: ResolvedKey} of a sweep's keys, checked together against ``base``.

    Checked together because keys can add list elements that other keys
    then address: with a base without pushes, ``pushes[0].phase`` and
    ``pushes[1].phase`` together add two pushes (in any order), while
    ``pushes[1].phase`` alone is refused (index 1 out of range: element 0
    would be a push no key describes). The first key that stays unresolved
    raises its own SweepError.
    """
    keys = list(dict.fromkeys(keys))
    grown = copy.deepcopy(base)
    resolved, pending = {}, keys
    while pending:
        errors, still = {}, []
        for key in pending:
            try:
                r = resolve_key(key, grown)
            except SweepError as e:
                errors[key] = e
                still.append(key)
                continue
            resolved[key] = r
            if _adds_an_element(r, grown):
                # Let the keys after it address the element it adds (defaults).
                apply_override(grown, r, r.base_value)
        if len(still) == len(pending):
            raise errors[still[0]]
        pending = still
    return {key: resolved[key] for key in keys}


def _adds_an_element(resolved: ResolvedKey, scenario) -> bool:
    """True when the key's path goes one past the end of a list in ``scenario``."""
    value = scenario
    for step in resolved.path:
        if isinstance(step, int):
            if step >= len(value):
                return True
            value = value[step]
        elif isinstance(value, dict):
            value = value[step]
        else:
            value = getattr(value, step)
    return False


_TRUE = {"true", "yes", "on", "1"}
_FALSE = {"false", "no", "off", "0"}


def parse_value(resolved: ResolvedKey, text: str):
    """The value ``text`` for the key's type; SweepError names the key and the value."""
    t = resolved.value_type
    raw = text.strip()
    try:
        if t is bool:
            if raw.lower() in _TRUE:
                return True
            if raw.lower() in _FALSE:
                return False
            raise ValueError
        if t is int:
            return int(raw)
        if t is float:
            value = float(raw)
            if not math.isfinite(value):
                raise ValueError
            return value
        if raw == "":
            raise ValueError
        return raw
    except ValueError:
        kind = {bool: "true or false", int: "an integer", float: "a finite number",
                str: "a non-empty string"}[t]
        raise SweepError(f"key '{resolved.key}': '{text}' is not {kind}") from None


_RELATIVE = re.compile(r"^(?:\+-|±)\s*([0-9]*\.?[0-9]+)\s*%$")


def alone_values(resolved: ResolvedKey, text: str) -> list:
    """The values of ``--alone KEY=TEXT``: ``V1,V2,...`` or ``+-P%`` (also ``±P%``) of the base value.

    ``+-10%`` is [base x 0.9, base x 1.1] (rounded to 10 significant digits,
    so 0.2 x 1.1 is 0.22; an integer key rounded to the nearest integer). A
    value equal to the base's is refused (it is the centre, run 0), as are a
    repeated value, a percentage of a key that is not a number, of a zero base
    value, or outside (0, 100).
    """
    raw = text.strip()
    match = _RELATIVE.match(raw)
    key, base = resolved.key, resolved.base_value
    if match:
        percent = float(match.group(1))
        if resolved.value_type not in (float, int):
            raise SweepError(f"--alone '{key}={text}': key '{key}' is a "
                             f"{resolved.value_type.__name__}; give its values, not a percentage")
        if base is None or base == 0:
            raise SweepError(f"--alone '{key}={text}': the base value of '{key}' is "
                             f"{base}, a percentage of it is no change; give values")
        if not 0.0 < percent < 100.0:
            raise SweepError(f"--alone '{key}={text}': the percentage must be in (0, 100)")
        values = [base * (1.0 - percent / 100.0), base * (1.0 + percent / 100.0)]
        if resolved.value_type is int:
            values = [int(round(v)) for v in values]
        else:
            values = [float(f"{v:.10g}") for v in values]
    else:
        items = raw.split(",")
        if not raw or any(not v.strip() for v in items):
            raise SweepError(f"--alone '{key}={text}': expected KEY=V1,V2,... (no empty value) "
                             f"or KEY=+-P%")
        values = [parse_value(resolved, v) for v in items]
    if len(set(map(repr, values))) != len(values):
        raise SweepError(f"--alone '{key}={text}': a value is repeated")
    for value in values:
        if base is not None and repr(value) == repr(base):
            raise SweepError(f"--alone '{key}={text}': {value!r} is the base value (the centre, "
                             f"run 0, has it)")
    return values


def apply_override(scenario, resolved: ResolvedKey, value) -> None:
    """Sets the key's value in ``scenario`` (in place), adding list elements as needed.

    A run's keys are applied in the spec's order, so a key into
    ``pushes[1]`` may come before the one into ``pushes[0]``: every missing
    element up to the index is added with its defaults, the later key's
    values filling element 0.
    """
    target, schema = scenario, type(scenario)
    path = resolved.path
    for i, step in enumerate(path[:-1]):
        if isinstance(step, str) and typing.get_origin(schema) is dict:
            schema = typing.get_args(schema)[1]
            child = target[step]
        elif isinstance(step, str):
            schema = _fields_of(schema)[step]
            child = getattr(target, step)
        else:
            schema = typing.get_args(schema)[0]
            child = target[step]
        nxt = path[i + 1]
        while isinstance(nxt, int) and nxt >= len(child):
            # Past the end of a list of groups: new elements with their defaults
            # (resolve_keys has checked that a key of the run names each of them).
            child.append(typing.get_args(schema)[0]())
        target = child
    last = path[-1]
    if isinstance(last, str):
        setattr(target, last, value)
    else:
        target[last] = value


@dataclass
class SweepSpec:
    """A sweep: the base scenario, fixed keys, a grid, random keys, the duration.

    ``sets``, ``grid`` and ``random`` are ordered lists of
    (key, value), (key, [values]) and (key, (lo, hi)); ``samples`` random
    samples drawn with ``numpy.random.default_rng(seed)`` (uniform in
    [lo, hi], integers inclusive), one per run, for the whole grid: with both
    a grid and random keys every grid point gets its own ``samples`` draws.

    ``alone`` ((key, [values]), ...) is the other kind of sweep, one key at a
    time: the base point itself (run 0, the centre), then each value of each
    key with only that key changed from the base (and the fixed keys). It is
    how a walker's region is checked along each of its values (each value
    +-10 % alone still walks, say); it excludes ``grid`` and ``random``.
    """

    base: str
    duration_s: float
    sets: list = field(default_factory=list)
    grid: list = field(default_factory=list)
    random: list = field(default_factory=list)
    samples: int = 0
    seed: int = 0
    study: str = ""
    alone: list = field(default_factory=list)

    def swept_keys(self) -> list[str]:
        """The keys that vary, in column order: grid keys, random keys, then the keys varied alone."""
        return [k for k, _ in self.grid] + [k for k, _ in self.random] + [k for k, _ in self.alone]

    def to_json(self) -> dict:
        return {"base": self.base, "duration_s": self.duration_s, "study": self.study,
                "set": [[k, v] for k, v in self.sets],
                "grid": [[k, list(v)] for k, v in self.grid],
                "random": [[k, list(v)] for k, v in self.random],
                "samples": self.samples, "seed": self.seed,
                "alone": [[k, list(v)] for k, v in self.alone]}

    @classmethod
    def from_json(cls, data: dict) -> "SweepSpec":
        return cls(base=data["base"], duration_s=data["duration_s"], study=data.get("study", ""),
                   sets=[(k, v) for k, v in data["set"]],
                   grid=[(k, list(v)) for k, v in data["grid"]],
                   random=[(k, tuple(v)) for k, v in data["random"]],
                   samples=data["samples"], seed=data["seed"],
                   alone=[(k, list(v)) for k, v in data.get("alone", [])])

    def runs(self) -> list[dict]:
        """[{"run_id": i, "overrides": {key: value, ...}}, ...]: sets, then grid, then random.

        With ``alone`` keys: the centre (the fixed keys only), then one run
        per value of each key in the order given, the key's value added to the
        fixed keys (``overrides`` holds only what the run changes).
        """
        fixed = {k: v for k, v in self.sets}
        if self.alone:
            if self.grid or self.random:
                raise SweepError("keys varied alone exclude --grid and --random")
            runs = [{"run_id": 0, "overrides": dict(fixed)}]
            for key, values in self.alone:
                for value in values:
                    runs.append({"run_id": len(runs), "overrides": {**fixed, key: value}})
            return runs
        grid_points = [dict()]
        for key, values in self.grid:
            grid_points = [{**point, key: v} for point in grid_points for v in values]
        draws = max(self.samples, 1) if self.random else 1
        rng = np.random.default_rng(self.seed)
        runs = []
        for point in grid_points:
            for _ in range(draws):
                sample = {}
                for key, (lo, hi) in self.random:
                    if isinstance(lo, int) and isinstance(hi, int) and not isinstance(lo, bool):
                        sample[key] = int(rng.integers(lo, hi, endpoint=True))
                    else:
                        sample[key] = float(rng.uniform(lo, hi))
                runs.append({"run_id": len(runs), "overrides": {**fixed, **point, **sample}})
        return runs


def scenario_for_run(base, resolved: dict, overrides: dict):
    """A validated copy of ``base`` with ``overrides`` ({key: value}) applied.

    Raises SweepError naming the run's values and the scenario key at fault.
    """
    from diagrams.scenario import ScenarioError, validate_scenario

    scenario = copy.deepcopy(base)
    for key, value in overrides.items():
        apply_override(scenario, resolved[key], value)
    try:
        validate_scenario(scenario)
    except ScenarioError as e:
        values = ", ".join(f"{k}={v}" for k, v in overrides.items())
        raise SweepError(f"run with {values}: {e}") from None
    return scenario


# ---------------------------------------------------------------- one run (worker side)
def _mean_or_none(values) -> float | None:
    values = np.asarray(values, dtype=float)
    return float(np.mean(values)) if values.size else None


TRANSIENT_STEPS = 5  # leg exchanges left out of the means (vls-walk's cycle_fraction_after_5)


def _after_transient(arrays: dict) -> np.ndarray:
    """Mask of the samples after the TRANSIENT_STEPS-th leg exchange (all when fewer)."""
    exchanges = np.round(np.asarray(arrays["gait_vector"])[:, 3]).astype(int)
    starts = np.flatnonzero(np.diff(exchanges) > 0) + 1
    keep = np.ones(len(exchanges), dtype=bool)
    if len(starts) >= TRANSIENT_STEPS:
        keep[:starts[TRANSIENT_STEPS - 1]] = False
    return keep


def step_length_alternation(step_lengths_m) -> float | None:
    """Mean |l[i+1] - l[i]| of successive step lengths after the transient [m] (a limp).

    0 for a walker whose steps are all alike; a limp that alternates long and
    short steps l1, l2, l1, ... gives |l1 - l2|. The first TRANSIENT_STEPS
    steps are left out (all are kept when the walk has fewer); None with fewer
    than two steps.
    """
    lengths = np.asarray(step_lengths_m, dtype=float)
    if len(lengths) > TRANSIENT_STEPS + 1:
        lengths = lengths[TRANSIENT_STEPS:]
    return float(np.mean(np.abs(np.diff(lengths)))) if len(lengths) >= 2 else None


def support_knee_angle(arrays: dict) -> np.ndarray:
    """The support knee's angle along the walk [rad] (0 straight, > 0 bent)."""
    names = [str(n) for n in arrays["state_names"]]
    state = np.asarray(arrays["state"])
    left = state[:, names.index("left_knee_q")]
    right = state[:, names.index("right_knee_q")]
    support_is_left = np.asarray(arrays["gait_vector"])[:, 1] > 0.5
    return np.where(support_is_left, left, right)


def drm_statistics(arrays: dict, keep: np.ndarray) -> dict:
    """DRMSI and RMSI means after the transient, and RMSI's mean range within a step."""
    names = [str(n) for n in arrays["drm_vector_names"]]
    drm = np.asarray(arrays["drm_vector"])
    drmsi, rmsi = drm[:, names.index("drmsi")], drm[:, names.index("rmsi")]
    exchanges = np.round(np.asarray(arrays["gait_vector"])[:, 3]).astype(int)
    starts = [b for b in np.flatnonzero(np.diff(exchanges) > 0) + 1 if keep[b]]
    ranges = [float(np.ptp(rmsi[a:b])) for a, b in zip(starts[:-1], starts[1:])]
    return {"drmsi_mean": _mean_or_none(drmsi[keep]), "rmsi_mean": _mean_or_none(rmsi[keep]),
            "rmsi_mean_step_range": float(np.mean(ranges)) if ranges else None}


def row_from_walk(arrays: dict, summary: dict, *, drm: bool, ground_slope_rad: float = 0.0) -> dict:
    """The outcome columns of one walk (:data:`OUTCOME_COLUMNS`, and DRM's when ``drm``).

    ``summary`` is vls-walk's summary dict and ``arrays`` its logged series
    (diagrams/simulate.py). ``mean_waist_height_m`` is the waist (pelvis
    frame) origin's height above the ground under it (the scenario's
    ``ground_slope_rad``) and ``mean_knee_flexion_rad`` the support knee's
    angle (0 straight, > 0 bent); these and the DRM means are averaged over
    the samples after the transient (the first 5 leg exchanges; the whole
    walk when it has fewer). ``survival_s`` is the time of the fall, or the
    simulated time when the walker did not fall.
    """
    limit_cycle = summary.get("neck_limit_cycle") or {}
    fell = bool(summary["fell"])
    keep = _after_transient(arrays)
    row = {
        "fell": fell,
        "fell_at_s": summary["fell_at_s"],
        "fall_reason": summary.get("fall_reason") or "",
        "survival_s": float(summary["fell_at_s"]) if fell else float(summary["duration_s"]),
        "steps": int(summary["steps"]),
        "mean_step_length_m": summary["mean_step_length_m"],
        "mean_speed_kmh": summary["mean_speed_kmh"],
        "cycle_fraction": summary["cycle_fraction"],
        "cycle_subsequence_fraction": summary["cycle_subsequence_fraction"],
        "neck_limit_cycle_rms_m": limit_cycle.get("position_rms_m"),
        "mean_waist_height_m": _mean_or_none(_height_above_ground(
            np.asarray(arrays["waist_W"])[keep], ground_slope_rad)),
        "mean_knee_flexion_rad": _mean_or_none(support_knee_angle(arrays)[keep]),
        "step_length_alternation_m": step_length_alternation(summary.get("step_lengths_m", [])),
        "wall_s": summary.get("wall_s"),
        "error": summary.get("failure") or "",
    }
    if drm:
        row.update(drm_statistics(arrays, keep) if "drm_vector" in arrays
                   else {name: None for name in DRM_COLUMNS})
    return row


def _height_above_ground(p_W: np.ndarray, ground_slope_rad: float) -> np.ndarray:
    """Heights [m] of world points (rows x, y, z) above the (sloped) ground under them."""
    if ground_slope_rad == 0.0:
        return p_W[:, 2]
    return p_W[:, 2] - p_W[:, 0] * math.tan(ground_slope_rad)


def error_row(error: str, *, drm: bool) -> dict:
    """The outcome columns of a run that did not finish: everything empty but ``error``."""
    row = {name: None for name in OUTCOME_COLUMNS}
    row.update(fell=None, fall_reason="", error=error)
    if drm:
        row.update({name: None for name in DRM_COLUMNS})
    return row


def walk_arrays_with_drm(result) -> dict:
    """The walk's arrays, with the DRM vector sampled at their times when the monitor ran."""
    from diagrams.analysis import aligned

    arrays = dict(result.data)
    if "drm_vector" in result.logs and result.handles is not None:
        times, values = result.logs["drm_vector"]
        arrays["drm_vector"] = aligned(times, values, arrays["t"])
        arrays["drm_vector_names"] = list(result.handles.extras["drm_monitor"].vector_names())
    return arrays


def run_task(task: dict) -> dict:
    """One run, in a worker process: {"run_id", "scenario_yaml", "duration_s"} -> outcome row.

    The scenario travels as YAML text (:func:`diagrams.scenario.dump_scenario`),
    so a worker on another machine needs no scenario file; the worker builds
    its own diagram (:func:`diagrams.simulate.simulate_walk`). A simulation
    that raises part way is a row with its ``error`` and what it measured up
    to then; the engine turns anything else that goes wrong (the diagram
    cannot be built, the worker dies) into an error row.
    """
    import time

    from diagrams.cli import quiet_drake_notices
    from diagrams.scenario import load_scenario_from_string
    from diagrams.simulate import simulate_walk

    quiet_drake_notices()
    wall0 = time.perf_counter()
    scenario = load_scenario_from_string(task["scenario_yaml"])
    result = simulate_walk(scenario, task["duration_s"])
    row = row_from_walk(walk_arrays_with_drm(result), result.summary,
                        drm=bool(scenario.drm_monitor.enabled),
                        ground_slope_rad=scenario.ground_slope_rad)
    if result.stopped and not row["error"]:
        row["error"] = f"stopped ({result.stopped})"
    row["wall_s"] = time.perf_counter() - wall0
    row["run_id"] = task["run_id"]
    return row


def overrides_json(overrides: dict) -> str:
    """The ``overrides`` column: the run's keys and values as JSON text (keys in spec order)."""
    return json.dumps(overrides)
