"""Malformed bags: every one gives exit 2 and one line, quickly, and leaves nothing behind."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
import yaml
from bag_helpers import write_positions
from ros_fixtures import base_env

from ipmc_motor_ros.bag.metadata import METADATA_FILE

pytestmark = pytest.mark.usefixtures('ament_env')


def cli(*args):
    """Run ``ipmc-motor ARGS`` in this process (the same main() as the console script).

    Return what a CompletedProcess holds: returncode, stdout, stderr.
    """
    import contextlib
    import io
    from types import SimpleNamespace

    from ipmc_motor_ros.cli import main
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(args))
    return SimpleNamespace(returncode=code, stdout=out.getvalue(), stderr=err.getvalue())


def cli_process(*args, timeout=120):
    """Run ``ipmc-motor ARGS`` as its own process (where a hang must end in a timeout)."""
    return subprocess.run([sys.executable, '-m', 'ipmc_motor_ros.cli', *args],
                          capture_output=True, text=True, timeout=timeout, env=base_env())


def edit_metadata(bag, change):
    path = bag / METADATA_FILE
    doc = yaml.safe_load(path.read_text())
    change(doc['rosbag2_bagfile_information'])
    path.write_text(yaml.safe_dump(doc))


@pytest.mark.parametrize('field, value, words', [
    ('relative_file_paths', 5, 'relative_file_paths must be a list of file names, got 5'),
    ('relative_file_paths', None, 'relative_file_paths must be a list of file names'),
    ('relative_file_paths', [5], 'relative_file_paths must be a list of file names, got [5]'),
    ('compression_mode', ['zstd'], "compression_mode must be a string, got ['zstd']"),
    ('topics_with_message_count', 7, 'topics_with_message_count must be a list'),
])
def test_malformed_metadata_is_one_line_in_every_command(tmp_path, field, value, words):
    bag = tmp_path / 'bag'
    write_positions(bag, 50)
    edit_metadata(bag, lambda info: info.__setitem__(field, value))
    for command in (['bag', 'info', str(bag)], ['plot', str(bag), '--out', str(tmp_path)],
                    ['replay', str(bag)]):
        proc = cli(*command)
        assert proc.returncode == 2, (command, proc.stderr[-1500:])
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and words in lines[0], (command, proc.stderr)
    # recover rebuilds it from the files: the bag reads again
    proc = cli('bag', 'recover', str(bag))
    assert proc.returncode == 0, proc.stderr
    assert cli('bag', 'info', str(bag)).returncode == 0


def test_a_fifo_in_place_of_the_file_is_refused_not_opened(tmp_path):
    bag = tmp_path / 'bag'
    write_positions(bag, 10)
    mcap = next(bag.glob('*.mcap'))
    mcap.unlink()
    os.mkfifo(mcap)                      # opening it would block forever
    for k, command in enumerate((['bag', 'info', str(bag)], ['bag', 'recover', str(bag)],
                                 ['plot', str(bag), '--out', str(tmp_path)],
                                 ['bag', 'info', str(mcap)])):
        # the first in a process of its own: a reader that opened the fifo would hang, and
        # only a process ends in a timeout; then, that one refused, the rest in this one
        proc = cli_process(*command, timeout=60) if k == 0 else cli(*command)
        assert proc.returncode == 2, (command, proc.stderr[-1500:])
        assert 'not a regular file' in proc.stderr and 'Traceback' not in proc.stderr
    assert not list(bag.glob('.recover-*'))


def test_an_absurd_summary_offset_is_one_line(tmp_path):
    bag = tmp_path / 'bag'
    write_positions(bag, 50)
    mcap = next(bag.glob('*.mcap'))
    data = bytearray(mcap.read_bytes())
    # the footer (the last record before the closing magic): opcode, length, then the
    # summary_start u64
    footer = len(data) - 8 - (1 + 8 + 20)
    data[footer + 9:footer + 17] = (1 << 62).to_bytes(8, 'little')
    mcap.write_bytes(bytes(data))
    for command in (['bag', 'info', str(bag)], ['plot', str(bag), '--out', str(tmp_path)]):
        proc = cli(*command)
        assert proc.returncode == 2, (command, proc.stderr[-1500:])
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and 'Traceback' not in proc.stderr, proc.stderr
        assert 'figure' not in lines[0]          # a bag problem, named as one


def test_bag_info_into_a_closed_pipe_is_quiet(tmp_path):
    bag = tmp_path / 'bag'
    write_positions(bag, 50)
    proc = subprocess.run(f'{sys.executable} -m ipmc_motor_ros.cli bag info {bag} | head -1',
                          shell=True, capture_output=True, text=True, timeout=30,
                          env=base_env())
    assert proc.stdout.strip() and 'Traceback' not in proc.stderr and \
        'BrokenPipe' not in proc.stderr, proc.stderr


def test_a_flipped_chunk_byte_is_named_by_info_and_plot_points_to_recover(tmp_path):
    from mcap.reader import make_reader
    bag = tmp_path / 'bag'
    write_positions(bag, 1000)
    path = bag / 'bag_0.mcap'
    with open(path, 'rb') as f:
        victim = make_reader(f).get_summary().chunk_indexes[2]
    data = bytearray(path.read_bytes())
    data[victim.chunk_start_offset + victim.chunk_length - 20] ^= 0xFF
    path.write_bytes(bytes(data))
    proc = cli('bag', 'info', str(bag))
    assert proc.returncode == 1, proc.stderr
    assert f'DAMAGED: bag_0.mcap: chunk 2 at byte {victim.chunk_start_offset}' in proc.stdout
    assert 'Topics:     1' in proc.stdout                  # the rest still described
    assert proc.stderr.count('\n') == 1 and 'try: ipmc-motor bag recover' in proc.stderr
    proc = cli('plot', str(bag), '--out', str(tmp_path / 'fig'))
    assert proc.returncode == 2 and 'try: ipmc-motor bag recover' in proc.stderr, proc.stderr
    assert cli('bag', 'recover', str(bag)).returncode == 0
    proc = cli('bag', 'info', str(bag))
    assert proc.returncode == 0 and 'every chunk reads and its CRC checks' in proc.stdout


@pytest.mark.parametrize('listed', [['/dev/zero'], ['..'], ['bag_0.mcap', 'gone_1.mcap']])
def test_recover_rebuilds_metadata_that_lists_odd_or_missing_files(tmp_path, listed):
    bag = tmp_path / 'bag'
    write_positions(bag, 50)
    edit_metadata(bag, lambda info: info.__setitem__('relative_file_paths', listed))
    assert cli('bag', 'info', str(bag)).returncode == 2
    proc = cli('bag', 'recover', str(bag))
    assert proc.returncode == 0 and 'metadata.yaml unchanged' not in proc.stdout, proc.stdout
    proc = cli('bag', 'info', str(bag))
    assert proc.returncode == 0 and 'Messages:   50' in proc.stdout, proc.stderr


def test_recover_out_of_an_intact_bag_says_copied(tmp_path):
    bag = tmp_path / 'bag'
    write_positions(bag, 50)
    proc = cli('bag', 'recover', str(bag), '--out', str(tmp_path / 'copy'))
    assert proc.returncode == 0 and 'bag_0.mcap: intact, 50 messages copied' in proc.stdout


@pytest.mark.slow                       # (a 1 GiB scan)
def test_the_chunk_scan_of_a_huge_file_reads_it_through_a_window(tmp_path):
    # 1 GiB, sparse (no disk): reading it whole would need 1 GiB of memory
    import resource

    from ipmc_motor_ros.bag.recover import _scan_chunks
    path = tmp_path / 'huge.mcap'
    with open(path, 'wb') as f:
        f.write(b'\x89MCAP0\r\n')
        f.truncate(1 << 30)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    assert _scan_chunks(path) == []
    grew_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
    assert grew_kib < 200_000, grew_kib


def _chunk_index_offsets(path):
    """Return the byte positions of each chunk index record's chunk_start_offset field."""
    import struct
    data = path.read_bytes()
    summary_start = struct.unpack_from('<Q', data, len(data) - 37 + 9)[0]
    p, out = summary_start, []
    while p < len(data) - 37:
        op, length = data[p], struct.unpack_from('<Q', data, p + 1)[0]
        if op == 0x08:                          # ChunkIndex: start, end, chunk_start_offset
            out.append(p + 9 + 16)
        p += 9 + length
    return out


def test_an_absurd_chunk_offset_in_the_summary_is_one_line_and_recovers(tmp_path):
    import struct
    bag = tmp_path / 'bag'
    write_positions(bag, 1000)
    path = bag / 'bag_0.mcap'
    data = bytearray(path.read_bytes())
    field = _chunk_index_offsets(path)[1]
    struct.pack_into('<Q', data, field, 2**62)
    path.write_bytes(bytes(data))
    for command in (['bag', 'info', str(bag)], ['plot', str(bag), '--out', str(tmp_path)],
                    ['replay', str(bag)]):
        proc = cli(*command)
        assert proc.returncode == 2, (command, proc.stderr[-1500:])
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and 'chunk index points past the file' in lines[0], proc.stderr
    proc = cli('bag', 'recover', str(bag))
    assert proc.returncode == 0 and 'chunks found by a scan' in proc.stdout, proc.stderr
    proc = cli('bag', 'info', str(bag))
    assert proc.returncode == 0 and 'Messages:   1000' in proc.stdout, proc.stderr


@pytest.mark.parametrize('damage', ['byte 0', 'byte 3', 'bytes 0-8', 'a false chunk'])
def test_a_damaged_magic_keeps_every_chunk(tmp_path, damage):
    # a damaged start sends recover to a scan for chunk opcodes: a stray one whose fields
    # are garbage (a records length beyond any index) is skipped, never an OverflowError
    import struct
    bag = tmp_path / 'bag'
    write_positions(bag, 1000)
    path = bag / 'bag_0.mcap'
    data = bytearray(path.read_bytes())
    if damage == 'byte 0':
        data[0] ^= 0xFF
    elif damage == 'byte 3':
        data[3] ^= 0xFF
    elif damage == 'bytes 0-8':
        data[0:9] = bytes(x ^ 0xFF for x in data[0:9])
    else:                                   # a chunk opcode at byte 8, absurd inside
        data[0] ^= 0xFF
        fake = b'\x06' + struct.pack('<Q', 60) + struct.pack('<QQQI', 0, 0, 0, 0) \
            + struct.pack('<I', 0) + struct.pack('<Q', 2**63 + 5)
        data[8:8 + len(fake)] = fake
    path.write_bytes(bytes(data))
    proc = cli('bag', 'info', str(bag))
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    proc = cli('bag', 'recover', str(bag), '--out', str(tmp_path / 'fixed'))
    assert proc.returncode == 0, proc.stderr
    proc = cli('bag', 'info', str(tmp_path / 'fixed'))
    assert proc.returncode == 0, proc.stderr
    got = int(proc.stdout.split('Messages:')[1].split()[0])
    if damage == 'a false chunk':   # it overwrote the first chunk (schemas and channels
        assert 900 < got < 1000     # in it): the rest, by the summary's copies
    else:
        assert got == 1000, proc.stdout
