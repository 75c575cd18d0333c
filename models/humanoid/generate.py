"""Generates humanoid.urdf from parameters.yaml.

    python -m models.humanoid.generate            # rewrites humanoid.urdf
    python -m models.humanoid.generate --check    # exit 1 if it is stale
    python -m models.humanoid.generate --params FILE --out FILE

The URDF text comes from models.humanoid.urdf.humanoid_urdf.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from models.humanoid.params import load_humanoid_params
from models.humanoid.urdf import URDF_PATH, humanoid_urdf

__all__ = ["URDF_PATH", "main"]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m models.humanoid.generate",
        description="Generate models/humanoid/humanoid.urdf from a parameter "
                    "table.")
    parser.add_argument("--params", default=None,
                        help="parameter table (default: parameters.yaml)")
    parser.add_argument("--out", default=str(URDF_PATH),
                        help="URDF to write (default: the committed file)")
    parser.add_argument("--check", action="store_true",
                        help="only compare; exit 1 if the file differs")
    args = parser.parse_args(argv)
    try:
        params = load_humanoid_params(args.params)
    except (ValueError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    text = humanoid_urdf(params)
    out = Path(args.out)
    if args.check:
        same = out.is_file() and out.read_text() == text
        print(f"{out}: {'up to date' if same else 'STALE'}")
        return 0 if same else 1
    if not out.parent.is_dir():
        print(f"error: output folder {out.parent} does not exist",
              file=sys.stderr)
        return 2
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
