"""Speed of the rendered camera (``camera.kind: rendered``, the ``[vision]`` extra): one run of a scenario with the
rendered camera and one with the shim, each timed whole (the wall time of ``quadtrack run`` less the start-up),
the rendered camera's milliseconds per frame in each stage (render, detect, pose), and the real-time factors.
This is a shared 2-core virtual machine: figures move by +-30 % between runs minutes apart.

    python benchmarks/vision_speed.py [SCENARIO.yaml] [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from quadtrack.components.rendered import RenderedCamera
from quadtrack.loop.build import build
from quadtrack.paths import SCENARIOS
from quadtrack.scenario import load_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenario", nargs="?", type=Path, default=SCENARIOS / "paper" / "straight_1.25.yaml")
    parser.add_argument("--set", dest="overrides", action="append", default=[])
    args = parser.parse_args()
    rows = []
    for kind in ("shim", "rendered"):
        scenario = load_scenario(args.scenario, [*args.overrides, f"camera.kind={kind}"])
        t0 = time.perf_counter()
        parts = build(scenario)
        _, outcome = parts.run()
        wall = time.perf_counter() - t0
        rows.append((kind, scenario, parts, outcome, wall))
    shim_wall = rows[0][4]
    scenario, parts, outcome, wall = rows[1][1:]
    camera = parts.plant.camera
    assert isinstance(camera, RenderedCamera)
    width, height = scenario.camera.resolution_px
    n = max(camera.vision.rendered, 1)
    s = camera.vision.seconds
    print(
        f"{args.scenario.name}: {outcome.sim_time_s:g} s simulated, camera {scenario.rates_hz.camera} Hz, "
        f"{width}x{height}, {camera.vision.rendered} frames rendered, {camera.vision.detected} detected\n"
    )
    print("| stage | ms per frame |")
    print("| --- | ---: |")
    for stage in ("render", "detect", "pose"):
        print(f"| {stage} | {s[stage] / n * 1e3:.1f} |")
    print(f"| all three | {sum(s.values()) / n * 1e3:.1f} |\n")
    print("| camera | wall s | real-time factor |")
    print("| --- | ---: | ---: |")
    for kind, _, _, out, w in rows:
        print(f"| {kind} | {w:.2f} | {out.sim_time_s / w:.2f}x |")
    print(f"\nthe rendered camera costs {wall - shim_wall:.2f} s more: {(wall - shim_wall) / n * 1e3:.1f} ms a frame")


if __name__ == "__main__":
    main()
