"""`vls-diagram`: inspect the walking diagram of a scenario.

    vls-diagram --scenario NAME_OR_FILE --out DIR [--force] [--max-depth N]

Builds the walking diagram exactly as ``vls-walk`` does
(:func:`diagrams.walking.build_walking_diagram`, no Meshcat), then writes

- ``DIR/diagram.dot``: ``diagram.GetGraphvizString()``;
- ``DIR/diagram.svg``: rendered by Graphviz's ``dot`` when it is installed
  (otherwise the command says so and writes the .dot only);
- ``DIR/ports.txt``: the listing printed on stdout, each system with its
  type, input and output ports (name, vector size or "abstract") and, for
  inputs, the output port each one is connected to.

Bad input (unknown scenario, an existing DIR without ``--force``) prints one
``error: ...`` line and exits with status 2, writing nothing: the files are
written into a temporary folder next to DIR and renamed into place at the end.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

__all__ = ["main", "describe_diagram", "render_svg", "OutputDirError", "staged_output_dir",
           "OneLineArgumentParser"]


class OutputDirError(ValueError):
    """The output folder cannot be used (exists without --force, or is a file)."""


class OneLineArgumentParser(argparse.ArgumentParser):
    """argparse that reports bad arguments as one ``error: ...`` line, exit 2."""

    def error(self, message):
        sys.stderr.write(f"error: {message}\n")
        raise SystemExit(2)


def check_output_dir(out, *, force: bool) -> Path:
    """Refuses an existing ``out`` unless ``force`` (and a non-folder always)."""
    out = Path(out)
    if out.exists() or out.is_symlink():
        if not out.is_dir():
            raise OutputDirError(f"output '{out}' exists and is not a folder")
        if not force:
            raise OutputDirError(f"output folder '{out}' exists (use --force to replace it)")
    return out


@contextlib.contextmanager
def staged_output_dir(out, *, force: bool):
    """Yields a fresh temporary folder next to ``out``; on success renames it
    to ``out`` (replacing an old one when ``force``), on any error deletes it,
    so that ``out`` is either complete or untouched."""
    out = check_output_dir(out, force=force)
    parent = out.absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=parent))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(stage, 0o777 & ~umask)  # mkdtemp makes 0700
    try:
        yield stage
        if out.exists():
            trash = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=parent))
            out.rename(trash / out.name)
            stage.rename(out)
            shutil.rmtree(trash, ignore_errors=True)
        else:
            stage.rename(out)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise


def _port_text(port) -> str:
    from pydrake.systems.framework import PortDataType

    if port.get_data_type() == PortDataType.kVectorValued:
        return f"{port.get_name()} [{port.size()}]"
    return f"{port.get_name()} [abstract]"


def _is_empty(port) -> bool:
    from pydrake.systems.framework import PortDataType

    return port.get_data_type() == PortDataType.kVectorValued and port.size() == 0


def describe_diagram(diagram) -> str:
    """One block per subsystem: its name and type, its input ports (with the
    output each is wired to) and its output ports. Zero-sized vector ports
    (the plant's per-model-instance ports of instances without joints) are
    counted, not listed."""
    sources = {}
    for (in_system, in_index), (out_system, out_index) in diagram.connection_map().items():
        sources[(in_system.get_name(), int(in_index))] = (
            f"{out_system.get_name()}.{out_system.get_output_port(int(out_index)).get_name()}")
    lines = [f"diagram {diagram.get_name()!r}: {len(diagram.GetSystems())} systems"]
    for system in diagram.GetSystems():
        lines.append(f"{system.get_name()} ({type(system).__name__})")
        empty = 0
        for i in range(system.num_input_ports()):
            port = system.get_input_port(i)
            if _is_empty(port):
                empty += 1
                continue
            source = sources.get((system.get_name(), i), "(not connected)")
            lines.append(f"  in : {_port_text(port)} <- {source}")
        for i in range(system.num_output_ports()):
            port = system.get_output_port(i)
            if _is_empty(port):
                empty += 1
                continue
            lines.append(f"  out: {_port_text(port)}")
        if empty:
            lines.append(f"  ({empty} zero-sized ports not listed)")
    return "\n".join(lines) + "\n"


def render_svg(dot_path: Path, svg_path: Path) -> str | None:
    """Renders ``dot_path`` with Graphviz; returns None on success, else why not."""
    dot = shutil.which("dot")
    if dot is None:
        return "the Graphviz 'dot' program is not installed"
    result = subprocess.run([dot, "-Tsvg", str(dot_path), "-o", str(svg_path)],
                            capture_output=True, text=True, timeout=120)
    if result.returncode != 0:
        first = (result.stderr or result.stdout).strip().splitlines()
        return f"dot failed: {first[0] if first else result.returncode}"
    return None


def _parser() -> argparse.ArgumentParser:
    parser = OneLineArgumentParser(
        prog="vls-diagram",
        description="Write the walking diagram of a scenario as Graphviz (diagram.dot, "
                    "diagram.svg when 'dot' is installed) and list its systems and ports.")
    parser.add_argument("--scenario", default="default",
                        help="scenario name (diagrams/scenarios/NAME.yaml) or a YAML file")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--force", action="store_true", help="replace an existing output folder")
    parser.add_argument("--max-depth", type=int, default=None,
                        help="nesting depth of sub-diagrams in the drawing (default: all)")
    return parser


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    from diagrams.scenario import ScenarioError, load_scenario

    try:
        if args.max_depth is not None and args.max_depth < 0:
            raise ValueError(f"--max-depth must be >= 0, got {args.max_depth}")
        scenario = load_scenario(args.scenario)
        with staged_output_dir(args.out, force=args.force) as stage:
            from diagrams.walking import build_walking_diagram

            diagram, _ = build_walking_diagram(scenario)
            dot_text = diagram.GetGraphvizString(max_depth=args.max_depth)
            (stage / "diagram.dot").write_text(dot_text)
            listing = describe_diagram(diagram)
            (stage / "ports.txt").write_text(listing)
            why_not = render_svg(stage / "diagram.dot", stage / "diagram.svg")
    except (ScenarioError, OutputDirError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    sys.stdout.write(listing)
    out = Path(args.out)
    print(f"wrote {out / 'diagram.dot'}, {out / 'ports.txt'}")
    if why_not is None:
        print(f"wrote {out / 'diagram.svg'}")
    else:
        print(f"no diagram.svg: {why_not}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
