"""The peer of the benchmark: the paper's world in IR-SIM, headless (run by ``run.py``).

IR-SIM (``pip install ir-sim==2.12.0``, an optional extra, not in requirements.txt) is a
general-purpose 2D robot simulator. The same world as the paper's scenario: the leader, a
square of 0.13 m, driven by the paper's (v, omega) profile; two followers of radius 0.065 m,
each with six beams of 0.30 m over -75..75 deg, driven by the commands of our own cooperative
run, for the same 3001 samples of 0.01 s. IR-SIM moves them and casts their beams each step;
it does not detect the leader nor run the controller, which our engine also does.

Usage: ``python peer_irsim.py COMMANDS.npz REPEATS`` with the leader's and followers'
commands and start poses in the .npz; prints one JSON line: seconds and CPU seconds per run,
per repeat.
This file needs numpy, PyYAML and irsim only, so it can run in an environment of its own.
"""

import json
import os
import sys
import tempfile
import time

import numpy as np

WORLD = """
world:
  height: 10
  width: 10
  step_time: {dt}
  sample_time: {dt}
  offset: [-3, -3]
  collision_mode: 'unobstructed'
  control_mode: 'auto'

robot:
  - number: 1
    kinematics: {{name: 'diff'}}
    shape: {{name: 'rectangle', length: {side}, width: {side}}}
    state: [{lx}, {ly}, {lth}, 0]
    vel_max: [1.0, 1.0]
    vel_min: [-1.0, -1.0]
    acce: [1000.0, 1000.0]
  - number: 2
    distribution: {{name: 'manual'}}
    kinematics: {{name: 'diff'}}
    shape: {{name: 'circle', radius: {radius}}}
    state: [[{x0}, {y0}, {th0}, 0], [{x1}, {y1}, {th1}, 0]]
    vel_max: [1.0, 1.0]
    vel_min: [-1.0, -1.0]
    acce: [1000.0, 1000.0]
    sensors:
      - name: 'lidar2d'
        range_min: 0
        range_max: {reach}
        angle_range: {angle_range}
        number: 6
        noise: False
"""


def _make(irsim, yaml_path):
    """IR-SIM's environment, headless: IR-SIM 2.12 takes ``headless``, irsim-x (1.1) only
    ``display`` and ``disable_all_plot``."""
    try:
        return irsim.make(yaml_path, display=False, headless=True, log_level="ERROR")
    except TypeError:
        return irsim.make(yaml_path, display=False, disable_all_plot=True, log_level="ERROR")


def _hits(lidar) -> int:
    """The beams of ``lidar`` that hit something in the last step (IR-SIM 2.12 keeps a mask,
    irsim-x only the scan)."""
    if hasattr(lidar, "valid"):
        return int(np.count_nonzero(lidar.valid))
    scan = lidar.get_scan()
    return int(np.count_nonzero(np.asarray(scan["ranges"]) < float(scan["range_max"]) - 1e-9))


def main(path, repeats):
    import irsim

    data = np.load(path)
    dt = float(data["dt"])
    leader = data["leader_cmd"]  # (T, 2) v, omega
    cmds = data["robot_cmd"]  # (T, N, 2)
    p0, l0 = data["poses0"], data["leader0"]
    world = WORLD.format(
        dt=dt, side=float(data["side"]), radius=float(data["radius"]),
        lx=l0[0], ly=l0[1], lth=l0[2],
        x0=p0[0, 0], y0=p0[0, 1], th0=p0[0, 2], x1=p0[1, 0], y1=p0[1, 1], th1=p0[1, 2],
        # the beams start at the robot's centre here, so they reach the rim plus the range
        reach=float(data["radius"] + data["max_range"]), angle_range=float(np.deg2rad(150.0)),
    )  # fmt: skip
    fd, yaml_path = tempfile.mkstemp(suffix=".yaml")
    with os.fdopen(fd, "w") as fh:
        fh.write(world)
    times, cpu, hits = [], [], 0
    try:
        for _ in range(repeats):
            env = _make(irsim, yaml_path)
            t0, c0 = time.perf_counter(), time.process_time()
            for k in range(len(leader)):
                actions = [leader[k].reshape(2, 1)] + [cmds[k, i].reshape(2, 1) for i in range(cmds.shape[1])]
                env.step(actions)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            hits = sum(_hits(r.lidar) for r in env.robot_list if r.lidar is not None)
            env.end(0)
    finally:
        os.unlink(yaml_path)
    print(
        json.dumps(
            {"seconds": times, "cpu": cpu, "steps": len(leader), "version": irsim.__version__, "hits": hits}
        )
    )


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
