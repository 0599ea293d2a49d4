"""Bags written for tests: a /joint_states topic of numbered positions."""

from ros_fixtures import JS, T0, cdr, joint_state

from ipmc_motor_ros.bag import BagWriter


def write_positions(path, n: int, chunk_size: int = 4096):
    """Write ``n`` JointStates (position i at T0 + i ms) to a bag at ``path``."""
    with BagWriter(path, chunk_size=chunk_size) as w:
        tid = w.add_topic('/joint_states', JS)
        for i in range(n):
            t = T0 + i * 1_000_000
            w.write(tid, cdr(joint_state(t, ['rotor_joint'], [float(i)], [0.0], [0.0]), JS),
                    t, t)
