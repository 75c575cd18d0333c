"""Golden walks: short walks whose logged arrays must not change by a refactoring.

A refactoring of the controller, the gait-state system or the diagram keeps
these walks bit for bit. ``tests/test_golden.py`` compares the SHA-256 of
each logged array with ``tests/golden/walks.json``; the references are kept
per Drake version (different Drake releases may round differently), and
every version's entry also stores each walk's final state, so that on a
Drake release without hashes of its own the walk is still compared, to a
stated tolerance.

A change that is meant to change the walks updates the references in the
same commit, and says so:

    python tests/golden_walks.py --update
"""

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

# The walks: scenario name -> simulated seconds. `compensated` is the default
# until 18 December 2026 (high_gain with the DRM monitor), kept so that the
# old walker keeps its bit-for-bit guard: its references are the old
# default's, unchanged.
GOLDEN_WALKS = {"default": 2.0, "compensated": 2.0, "paper_exact": 2.0, "paper_contact": 2.0}
# The logged series whose bytes are hashed (logger names of WalkingHandles.loggers).
GOLDEN_LOGS = ("state", "gait_vector", "actuation", "net_actuation")
REFERENCE_FILE = Path(__file__).with_name("golden") / "walks.json"


def drake_version() -> str:
    from importlib.metadata import version
    return version("drake")


def simulate_golden_walk(name: str, duration_s: float) -> dict:
    """{log name: (sample times, data)} of scenario `name` walked `duration_s` (fall monitor on)."""
    from pydrake.systems.analysis import Simulator

    from diagrams.scenario import load_scenario
    from diagrams.walking import FallMonitor, build_walking_diagram

    scenario = load_scenario(name)
    diagram, handles = build_walking_diagram(scenario)
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    handles.set_initial_state(root)
    simulator.set_monitor(FallMonitor(diagram, handles, root, scenario.fall))
    simulator.Initialize()
    simulator.AdvanceTo(duration_s)
    logs = {}
    for log_name in GOLDEN_LOGS:
        log = handles.loggers[log_name].FindLog(root)
        logs[log_name] = (np.array(log.sample_times()), np.array(log.data()))
    return logs


def array_digest(times: np.ndarray, data: np.ndarray) -> str:
    """SHA-256 of the float64 bytes of the sample times and the data (C order)."""
    digest = hashlib.sha256()
    for array in (times, data):
        array = np.ascontiguousarray(array, dtype=np.float64)
        digest.update(str(array.shape).encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


def golden_record(logs: dict) -> dict:
    """What the reference file keeps of one walk."""
    times, state = logs["state"]
    return {
        "sha256": {name: array_digest(*logs[name]) for name in GOLDEN_LOGS},
        "samples": int(len(times)),
        "final_time_s": float(times[-1]),
        "final_state": [float(v) for v in state[:, -1]],
    }


def load_references() -> dict:
    if not REFERENCE_FILE.exists():
        return {}
    return json.loads(REFERENCE_FILE.read_text())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--update", action="store_true",
                        help="write this Drake version's references (otherwise only compare)")
    args = parser.parse_args(argv)
    version = drake_version()
    references = load_references()
    current = {name: golden_record(simulate_golden_walk(name, duration))
               for name, duration in GOLDEN_WALKS.items()}
    mine = references.get(version, {})
    for name, record in current.items():
        same = mine.get(name, {}).get("sha256") == record["sha256"]
        print(f"{name}: {'identical' if same else 'DIFFERENT' if name in mine else 'new'}")
        for other, walks in sorted(references.items()):
            if other != version and name in walks:
                difference = np.max(np.abs(np.subtract(record["final_state"],
                                                       walks[name]["final_state"])))
                print(f"  largest |final state - Drake {other}'s| = {difference:.3g}")
    if args.update:
        references[version] = current
        REFERENCE_FILE.parent.mkdir(parents=True, exist_ok=True)
        REFERENCE_FILE.write_text(json.dumps(references, indent=1, sort_keys=True) + "\n")
        print(f"wrote Drake {version}'s references to {REFERENCE_FILE}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    sys.exit(main())
