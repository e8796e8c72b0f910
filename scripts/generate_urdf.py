"""Regenerate the bundled URDF files from their DH tables.

Usage::

    python scripts/generate_urdf.py            # writes robots/<name>.urdf for each robots/*.yaml
    python scripts/generate_urdf.py --check    # exit 1 if a committed URDF is out of date
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from offsetik.description import load_dh_table

ROBOTS = Path(__file__).resolve().parents[1] / "robots"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only compare, write nothing")
    args = parser.parse_args(argv)
    stale = []
    for yaml_path in sorted(ROBOTS.glob("*.yaml")):
        table = load_dh_table(yaml_path)
        urdf_path = yaml_path.with_suffix(".urdf")
        text = table.to_urdf_string()
        if args.check:
            if not urdf_path.exists() or urdf_path.read_text() != text:
                stale.append(urdf_path)
        else:
            urdf_path.write_text(text)
            print(f"wrote {urdf_path}")
    for p in stale:
        print(f"out of date: {p} (run python scripts/generate_urdf.py)", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    raise SystemExit(main())
