"""A disk that fills up mid-recording: a clear error, a clean stop, what was written kept."""

from __future__ import annotations

import errno
import os

import pytest
from ros_fixtures import JS, T0, cdr, joint_state

from ipmc_motor_ros.bag import BagReader, BagWriteError, BagWriter
from ipmc_motor_ros.bag import writer as writer_mod
from ipmc_motor_ros.bag.recover import recover_bag

pytestmark = pytest.mark.usefixtures('ament_env')


def disk_of(nbytes):
    """Return an ``os.write`` for a "disk" that takes ``nbytes``, then ENOSPC."""
    budget = {'bytes': nbytes}
    real_write = os.write

    def limited_write(fd, data):
        if budget['bytes'] <= 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        n = real_write(fd, bytes(data[:budget['bytes']]))
        budget['bytes'] -= n
        return n
    return limited_write


def test_disk_full_stops_cleanly_and_keeps_the_complete_chunks(tmp_path, monkeypatch):
    real_write = os.write
    limited_write = disk_of(40_000)

    bag = tmp_path / 'full'
    w = BagWriter(bag, chunk_size=4096, chunk_interval=0.0)
    tid = w.add_topic('/joint_states', JS)
    monkeypatch.setattr(writer_mod.os, 'write', limited_write)
    written = 0
    with pytest.raises(BagWriteError) as info:
        for i in range(100_000):
            t = T0 + i * 10_000_000
            w.write(tid, cdr(joint_state(t, ['rotor_joint'], [i * 1e-3], [0.0], [0.0]), JS),
                    t, t, sequence=i)
            written += 1
    assert 'disk full' in str(info.value) and 'bag recover' in str(info.value)
    with pytest.raises(BagWriteError, match='closed'):
        w.write(tid, b'', T0, T0)                  # nothing more goes into the damaged file
    size = (bag / 'full_0.mcap').stat().st_size
    monkeypatch.setattr(writer_mod.os, 'write', real_write)   # space again for metadata
    w.close()                                                  # never raises
    assert (bag / 'full_0.mcap').stat().st_size == size       # left as it was
    assert (bag / 'metadata.yaml').is_file()
    report = recover_bag(bag)
    assert report.files[0].status != 'intact'
    with BagReader(bag) as r:
        got = [m.sequence for m in r.messages()]
    # every message of every chunk that reached the disk, in order, from the first one
    assert report.messages == len(got) > 0
    assert got == list(range(len(got)))
    assert 0 < len(got) <= written


def test_recover_out_onto_a_full_disk_leaves_no_output(tmp_path, monkeypatch):
    from bag_helpers import write_positions
    bag = tmp_path / 'bag'
    write_positions(bag, 3000)
    monkeypatch.setattr(writer_mod.os, 'write', disk_of(20_000))
    with pytest.raises(BagWriteError) as info:
        recover_bag(bag, out=tmp_path / 'out')
    assert 'cannot write the recovered bag' in str(info.value) or 'disk full' in str(info.value)
    assert not (tmp_path / 'out').exists()          # no half-written bag, no empty file
