"""The closed loop's reaction to each injected fault: survived, detected, or stopped.

paper_stepping, closed loop in position mode (the shipped gains), target STAGES stages
ahead, control ticks of 10 ms (driver_node's 100 Hz) with 10 physics substeps, the
encoder at the shipped 4096 counts, encoder_timeout 0.5 s and stall_timeout 10 s
(driver_node's defaults). Each fault is injected at FAULT_AT_S and the loop runs to
T_END_S; two runs without a fault carry a load the drive cannot take to the target.
Printed per fault: the stages made (the healthy run's for comparison), the
final error, the drive's last state, when (after the fault) it declared a stall or lost
the encoder, and the deepest penetration of the run. As open-loop reference, the paper's
open-loop drive under the same fault (it cannot detect anything).

Usage: python benchmarks/fault_reactions.py [--quick]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from ipmc_motor_ros.model import drive as dr
from ipmc_motor_ros.model import faults as fl
from ipmc_motor_ros.model import motor as mm
from ipmc_motor_ros.model.loop import run_closed_loop

STAGES = 6
FAULT_AT_S = 10.0
T_END_S = 80.0
#: (label, the --fault texts; actuator 1 is a pusher of the first stage)
SCENARIOS = (
    ('healthy', ()),
    ('actuator 1 electrode resistance x5', ('1:resistance=5',)),
    ('actuator 1 electrode resistance x50', ('1:resistance=50',)),
    ('actuator 1 open circuit', ('1:open',)),
    ('actuator 1 short circuit', ('1:short',)),
    ('actuator 1 drying at 0.05/s', ('1:dehydration=0.05',)),
    ('all actuators drying at 0.05/s', tuple(f'{k}:dehydration=0.05' for k in (1, 2, 3, 4))),
    ('actuator 1 stuck', ('1:stuck',)),
    ('actuators 1 and 2 stuck', ('1:stuck', '2:stuck')),
    ('encoder dropout', ('encoder:dropout',)),
    ('encoder frozen', ('encoder:frozen',)),
    ('encoder noise +20 counts', ('encoder:noise=20',)),
    ('command delay 0.5 s', ('command:delay=0.5',)),
    ('command delay 3 s', ('command:delay=3',)),
    # no fault, a load the drive cannot carry to the target: a stall it holds against
    ('healthy, load 1.5e-7 N m', (), 1.5e-7),
    ('healthy, load 4e-7 N m', (), 4e-7),
)


def first_after(t, states, wanted, t0):
    idx = np.flatnonzero((t >= t0) & np.isin(states.astype(str), wanted))
    return float(t[idx[0]] - t0) if idx.size else math.nan


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--quick', action='store_true', help='the first five scenarios')
    args = ap.parse_args()
    cfg = mm.load_motor_config('paper_stepping')
    sim = mm.MotorSimulator(cfg)
    stage = cfg.stage_angle_rad
    settings = dr.DriveSettings.from_config(cfg, mode='closed_loop', command='position',
                                            direction=1, ramp_s=0.0, encoder_timeout_s=0.5,
                                            stall_timeout_s=10.0)
    print(f'# {cfg.name}: closed loop to {STAGES} stages ({math.degrees(STAGES * stage):g} '
          f'deg), fault at {FAULT_AT_S:g} s, {T_END_S:g} s, stall_timeout '
          f'{settings.stall_timeout_s:g} s, encoder_timeout {settings.encoder_timeout_s:g} s')
    print(f'{"fault":<38} {"stages":>6} {"error":>7} {"last state":<20} {"stall at":>8} '
          f'{"enc lost":>8} {"pen um":>6} {"open loop":>9}')
    wall = time.perf_counter()
    deepest = 0.0
    for label, texts, *load in (SCENARIOS[:5] if args.quick else SCENARIOS):
        timed = [fl.parse_fault(f'{t}@{FAULT_AT_S:g}', cfg.n_actuators) for t in texts]
        sim.set_faults(fl.Faults())
        sim.reset()
        sim.load_torque_nm = load[0] if load else 0.0
        drive = dr.MotorDrive(cfg, settings)
        drive.set_position(STAGES * stage)
        tr = run_closed_loop(sim, drive, dr.Encoder(4096, velocity_filter_s=0.05), T_END_S,
                             timed=timed)
        pen = float(np.max(tr['penetration_m']))
        made = tr['rotor_angle_rad'][-1] / stage
        stall = first_after(tr['time_s'], tr['drive_state'], ['stalled'], FAULT_AT_S)
        lost = first_after(tr['time_s'], tr['drive_state'], ['encoder timed out'], FAULT_AT_S)
        # the open-loop drive (eq 7) under the same fault, for comparison
        sim.set_faults(fl.Faults())
        sim.reset()
        sim.load_torque_nm = load[0] if load else 0.0
        n = int(round(T_END_S / cfg.time_step_s))
        ol = fl.run_with_faults(sim, dr.OpenLoopDrive.from_config(cfg).series(
            n, cfg.time_step_s), cfg.time_step_s, timed)
        pen = max(pen, float(np.max(ol['penetration_m'])))
        deepest = max(deepest, pen)
        print(f'{label:<38} {made:6.2f} {STAGES - made:7.2f} {tr["drive_state"][-1]:<20} '
              f'{stall:8.1f} {lost:8.1f} {pen * 1e6:6.3f} '
              f'{ol["rotor_angle_rad"][-1] / stage:9.2f}')
    sim.set_faults(fl.Faults())
    sim.load_torque_nm = 0.0
    print(f'(stages: made by the closed loop at {T_END_S:g} s; error: target less made; stall '
          f'at / enc lost: s after the fault that the drive declared it (nan: never); open '
          f'loop: stages the eq (7) drive made in the same time under the same fault; '
          f'deepest penetration of all runs {deepest * 1e6:.3f} um; '
          f'{time.perf_counter() - wall:.0f} s)')


if __name__ == '__main__':
    main()
