"""`aif robot fetch --out fetch.xml`: write a robot-only MJCF (standalone, loadable by MuJoCo)."""
from __future__ import annotations

import argparse

from tasks.commands import arguments as types

ROBOTS = ("fetch",)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("robot", choices=ROBOTS, help="which robot to write")
    parser.add_argument("--out", type=types.output_file(".xml", ".mjcf"), required=True,
                        help="output MJCF path, .xml or .mjcf (its folder is created)")


def run(args: argparse.Namespace) -> int:
    import robots  # noqa: F401  (chooses the GL backend before mujoco is imported)
    import mujoco
    from robots.fetch import fetch_spec

    xml = fetch_spec().to_xml()
    mujoco.MjModel.from_xml_string(xml)          # refuse to write something MuJoCo cannot load
    types.prepare_output(args.out).write_text(xml)
    print(f"wrote {args.out} ({len(xml)} bytes)")
    return 0
