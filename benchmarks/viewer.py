"""animation.html: file size and generation time (issue 17's benchmark; target for a 3 s swing-up
at 60 fps: under 3 MB and under 2 s on the 2-core machine).

    python benchmarks/viewer.py [--repeat 5]

Rows: a 3.000 s motion of Spong's Acrobot from hanging to upright (a quintic rest-to-rest blend
of q1 from pi to 0 with q2 swinging; the page's size and time do not depend on the motion being
optimal), drawn as its capsules at the page's 60 frames per second, alone and with a closed loop
overlaid (two motions); and the same 3 s for example-robot-data's UR5, whose seven DAE meshes are
embedded in the page. Time: the median of ``--repeat`` calls of ``write_animation`` (scene built
once before), size: the file's bytes.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
from _common import median_time, print_table

from planner import robots
from planner.trajectory import Trajectory
from planner.viewer import Motion, robot_scene, write_animation
from planner.viewer.html import FPS

T = 3.0


def motion(robot, q0, q1) -> Trajectory:
    t = np.linspace(0.0, T, 301)
    s = t / T
    b = 10 * s**3 - 15 * s**4 + 6 * s**5
    db = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    ddb = (60 * s - 180 * s**2 + 120 * s**3) / T**2
    d = np.asarray(q1, float) - np.asarray(q0, float)
    q = np.asarray(q0, float) + b[:, None] * d
    u = np.column_stack([np.sin(2 * t + k) for k in range(robot.nu)])
    return Trajectory.of_robot(robot, t, q, db[:, None] * d, ddb[:, None] * d, u)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    rows = []
    spong = robots.load("spong_acrobot")
    ur5 = robots.load("example-robot-data:ur5")
    swing = motion(spong, [np.pi, 0.0], [0.0, 0.0])
    cases = [
        ("spong_acrobot, plan", spong, [Motion("plan", swing)]),
        (
            "spong_acrobot, closed loop + plan",
            spong,
            [Motion("closed loop", swing), Motion("plan", swing, 0.4)],
        ),
        (
            "erd:ur5 (7 DAE meshes), plan",
            ur5,
            [Motion("plan", motion(ur5, np.zeros(6), [1, -1, 1, 0.5, 0.5, 0.5]))],
        ),
    ]
    with tempfile.TemporaryDirectory() as tmp:
        for label, robot, motions in cases:
            scene = robot_scene(robot)
            path = Path(tmp) / "animation.html"
            seconds = median_time(lambda: write_animation(path, scene, motions), args.repeat)  # noqa: B023
            size = path.stat().st_size / 1e6
            rows.append(
                [
                    label,
                    f"{T:.3f}",
                    str(FPS),
                    f"{size:.2f}",
                    f"{seconds:.2f}",
                    "yes" if size < 3 and seconds < 2 else "no",
                ]
            )
    print_table(["case", "T [s]", "fps", "size [MB]", "time [s]", "under 3 MB and 2 s"], rows)


if __name__ == "__main__":
    main()
