"""The stop flag and the compile guard (ros/signals.py), in processes of their own."""

import subprocess
import sys
import textwrap

from ros_fixtures import REPO

GUARD = textwrap.dedent('''
    import os, signal, threading, time
    from ipmc_motor_ros.ros import signals
    signals.install()
    lock = threading.Lock()                # as rclpy's Context.try_shutdown holds one

    def cleanup():
        with lock:
            os.kill(os.getpid(), signal.SIGTERM)   # the second signal, inside the cleanup
            time.sleep(0.3)                        # (its handler runs here, if any)
        print('cleaned up', flush=True)

    with signals.interruptible(cleanup=cleanup, what='the test'):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(10)
    print('not stopped', flush=True)
''')


def test_a_second_signal_during_the_guards_cleanup_does_not_hang_it():
    proc = subprocess.run([sys.executable, '-c', GUARD], capture_output=True, text=True,
                          timeout=10, cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count('cleaned up') == 1 and 'not stopped' not in proc.stdout
    assert 'stopped during the test (signal)' in proc.stderr
