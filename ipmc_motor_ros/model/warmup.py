"""Compile the motor's kernels once, into numba's on-disk cache, after an install.

The whole-strip contact kernels take several seconds to compile; without a cache the first
``sim_node`` (or ``ipmc-motor``) after an install spends them at start-up. ``python -m
ipmc_motor_ros.model.warmup`` runs every compiled path the nodes and the command line use
on the shipped default motor (and builds its reduced strip model's cache), so that later
starts load the compiled code. ``scripts/setup_venv.sh`` runs it after each install.
"""

from __future__ import annotations

import sys
import time

import numpy as np


def main() -> int:
    """Compile and cache; print what it took."""
    t0 = time.perf_counter()
    from .actuator import ActuatorSimulator
    from .motor import MotorSimulator, load_motor_config

    cfg = load_motor_config('paper_stepping')
    sim = MotorSimulator(cfg)
    n = cfg.n_actuators
    u = np.zeros(n)
    sim.advance(cfg.time_step_s, 10, u)                 # sim_node's pattern
    sim.step(cfg.time_step_s, u)
    sim.run(np.full((20, n), 1.0))                       # the CLI and benchmarks
    sim.strip_centerlines()                              # markers
    sim.strip_triangles()
    act = ActuatorSimulator(cfg.actuator, n)
    act.run(np.zeros((10, n)), cfg.time_step_s)
    print(f'ipmc_motor_ros: kernels compiled and cached in {time.perf_counter() - t0:.1f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
