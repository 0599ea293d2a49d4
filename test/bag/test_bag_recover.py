"""Recovery of killed recordings: every message of every complete chunk comes back."""

from __future__ import annotations

import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from bag_helpers import write_positions
from mcap.reader import make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import breakup_chunk
from ros_fixtures import (
    base_env,
    complete_chunk_messages,
    doctor_errors,
    run_cli,
)

from ipmc_motor_ros.bag import BagReader, BagReadError
from ipmc_motor_ros.bag.recover import recover_bag

TEST_DIR = Path(__file__).resolve().parents[1]     # the shared helpers (ros_fixtures)

pytestmark = pytest.mark.usefixtures('ament_env')


def positions(bag) -> list[float]:
    with BagReader(bag) as r:
        return [m.position[0] for _, m in r.decoded(['/joint_states'])]


@pytest.mark.parametrize('fraction', [0.15, 0.5, 0.93])
def test_truncated_file_recovers_every_complete_chunk(tmp_path, fraction):
    full = tmp_path / 'full'
    write_positions(full, 2000)
    data = (full / 'full_0.mcap').read_bytes()
    with open(full / 'full_0.mcap', 'rb') as f:
        summary = make_reader(f).get_summary()
    cut = int(len(data) * fraction)
    # expected, from the intact file's chunk index: the messages of chunks ending before the cut
    expected = 0
    with open(full / 'full_0.mcap', 'rb') as f:
        for ci in summary.chunk_indexes:
            if ci.chunk_start_offset + ci.chunk_length <= cut:
                f.seek(ci.chunk_start_offset + 9)
                from mcap.data_stream import ReadDataStream
                chunk = Chunk.read(ReadDataStream(f))
                expected += sum(isinstance(r, Message) for r in breakup_chunk(chunk))
    assert 0 < expected <= 2000  # 0.93 cuts into the summary: every chunk is complete
    bag = tmp_path / 'cut'
    bag.mkdir()
    (bag / 'cut_0.mcap').write_bytes(data[:cut])
    with pytest.raises(BagReadError, match='recover'):
        BagReader(bag)
    report = recover_bag(bag)
    assert report.messages == expected
    assert report.files[0].status == 'recovered'
    assert positions(bag) == [float(i) for i in range(expected)]
    assert (bag / 'cut_0.mcap.truncated').exists()
    assert doctor_errors(bag / 'cut_0.mcap') == []
    from rosbags.highlevel import AnyReader
    with AnyReader([bag]) as r:
        assert sum(c.msgcount for c in r.connections) == expected
    # a second recovery finds the bag intact
    again = recover_bag(bag)
    assert [f.status for f in again.files] == ['intact'] and again.messages == expected


WRITER = r'''
import sys, time
sys.path.insert(0, sys.argv[2])
from ros_fixtures import JS, T0, cdr, joint_state
from ipmc_motor_ros.bag import BagWriter
w = BagWriter(sys.argv[1], chunk_size=4096, chunk_interval=0.05)
tid = w.add_topic('/joint_states', JS)
i = 0
while True:
    t = T0 + i * 1_000_000
    w.write(tid, cdr(joint_state(t, ['rotor_joint'], [float(i)], [0.0], [0.0]), JS), t, t)
    i += 1
    if i % 50 == 0:
        w.flush_due()
        time.sleep(0.002)
    if i == 1000:                  # (flushed: at least 500 in complete chunks, still writing)
        print('running', flush=True)
'''


@pytest.mark.slow        # a writer process killed mid-run (about 10 s)
def test_sigkill_then_recover(tmp_path):
    bag = tmp_path / 'killed'
    proc = subprocess.Popen([sys.executable, '-c', WRITER, str(bag), str(TEST_DIR)],
                            stdout=subprocess.PIPE, text=True, env=base_env())
    try:
        assert proc.stdout.readline().strip() == 'running'
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    mcap_file = bag / 'killed_0.mcap'
    expected = complete_chunk_messages(mcap_file)
    assert expected >= 500
    assert not (bag / 'metadata.yaml').exists()
    out = tmp_path / 'recovered'
    result = run_cli('bag', 'recover', str(bag), '--out', str(out))
    assert result.returncode == 0, result.stderr
    assert f'{expected} messages' in result.stdout
    assert positions(out) == [float(i) for i in range(expected)]
    assert doctor_errors(out / 'recovered_0.mcap') == []
    # in place as well
    result = run_cli('bag', 'recover', str(bag))
    assert result.returncode == 0, result.stderr
    assert positions(bag) == [float(i) for i in range(expected)]


def test_damaged_chunk_is_skipped(tmp_path):
    bag = tmp_path / 'damaged'
    write_positions(bag, 1000)
    path = bag / 'damaged_0.mcap'
    with open(path, 'rb') as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    victim = chunks[2]
    data = bytearray(path.read_bytes())
    middle = victim.chunk_start_offset + victim.chunk_length // 2
    data[middle:middle + 8] = b'\xff' * 8
    path.write_bytes(bytes(data))
    with open(path, 'rb') as f:
        from mcap.data_stream import ReadDataStream
        f.seek(victim.chunk_start_offset + 9)
        lost_chunk = Chunk.read(ReadDataStream(f))
        with pytest.raises(Exception):  # noqa: B017 - zstd or CRC error, by design
            breakup_chunk(lost_chunk, validate_crc=True)
    with pytest.raises(BagReadError):
        list(BagReader(bag).messages())
    report = recover_bag(bag, out=tmp_path / 'fixed')
    assert report.files[0].bad_chunks == 1
    got = positions(tmp_path / 'fixed')
    assert 0 < len(got) < 1000
    assert got == sorted(got) and len(set(got)) == len(got)
    assert len(got) == complete_chunk_messages(path)


def test_recover_refuses_non_mcap(tmp_path):
    (tmp_path / 'junk').mkdir()
    (tmp_path / 'junk' / 'junk_0.mcap').write_bytes(b'not an mcap file at all' * 10)
    with pytest.raises(BagReadError, match='not'):
        recover_bag(tmp_path / 'junk')
    with pytest.raises(BagReadError, match='no such'):
        recover_bag(tmp_path / 'missing')
    shutil.rmtree(tmp_path / 'junk')


def chunk_message_counts(path) -> list[int]:
    """Messages per chunk of a finished file, by mcap's own summary and reader."""
    from mcap.data_stream import ReadDataStream
    counts = []
    with open(path, 'rb') as f:
        for ci in make_reader(f).get_summary().chunk_indexes:
            f.seek(ci.chunk_start_offset + 9)
            counts.append(sum(isinstance(r, Message) for r in breakup_chunk(
                Chunk.read(ReadDataStream(f)), validate_crc=True)))
    return counts


def flip(path, offset):
    data = bytearray(path.read_bytes())
    data[offset] ^= 0xFF
    path.write_bytes(bytes(data))


@pytest.mark.parametrize('which', [0, 3])
def test_one_flipped_byte_in_a_chunk_is_found_and_every_other_chunk_kept(tmp_path, which):
    # chunk 0 also carries the schema and channel records: the summary's copies stand in
    bag = tmp_path / 'flipped'
    write_positions(bag, 1000)
    path = bag / 'flipped_0.mcap'
    counts = chunk_message_counts(path)
    with open(path, 'rb') as f:
        victim = make_reader(f).get_summary().chunk_indexes[which]
    flip(path, victim.chunk_start_offset + victim.chunk_length - 20)
    from ipmc_motor_ros.bag.recover import chunks_intact
    ok, why = chunks_intact(path)
    assert not ok and f'chunk {which}' in why
    report = recover_bag(bag, out=tmp_path / 'fixed')
    assert report.files[0].bad_chunks == 1 and report.files[0].chunks == len(counts) - 1
    got = positions(tmp_path / 'fixed')
    assert len(got) == sum(counts) - counts[which]
    # in place: not called intact; the bag reads again, the damaged file kept aside
    report = recover_bag(bag)
    assert report.files[0].status == 'recovered'
    assert len(positions(bag)) == sum(counts) - counts[which]
    assert (bag / 'flipped_0.mcap.truncated').is_file()


@pytest.mark.parametrize('finished', [True, False])
def test_a_damaged_header_keeps_every_intact_chunk(tmp_path, finished):
    bag = tmp_path / 'header'
    write_positions(bag, 600)
    path = bag / 'header_0.mcap'
    counts = chunk_message_counts(path)
    if not finished:          # a killed writer: no summary, no footer
        with open(path, 'rb') as f:
            summary_start = make_reader(f).get_summary().chunk_indexes[-1]
        data = path.read_bytes()
        path.write_bytes(data[:summary_start.chunk_start_offset + summary_start.chunk_length])
    flip(path, 12)            # inside the header record (its profile string)
    flip(path, 2)             # and the magic
    report = recover_bag(bag, out=tmp_path / 'fixed')
    assert len(positions(tmp_path / 'fixed')) == sum(counts), report.lines()
