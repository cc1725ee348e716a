"""Damaged recordings (issue 18 items 5 and 10): a corrupt zstd chunk costs only its own messages,
and a file with nothing but the MCAP magic is bad input (exit 2, one line), never a traceback or a
full table of zeros."""
from __future__ import annotations

import struct
import subprocess

import pytest

from wolfnav.errors import InputError
from wolfnav.logs.reader import MAGIC, read_log
from tests.procs import REPO, wolfnav_cmd

DATA = REPO / "tests" / "data" / "paper-s1.mcap"
CHUNK = 0x06  # MCAP opcode


def chunk_offsets(data: bytes) -> list[int]:
    """Byte offsets of the Chunk records in the data section."""
    pos, out = len(MAGIC), []
    while pos + 9 <= len(data):
        op, length = data[pos], struct.unpack_from("<Q", data, pos + 1)[0]
        if op == CHUNK:
            out.append(pos)
        if op == 0x02:  # Footer
            break
        pos += 9 + length
    return out


@pytest.fixture(scope="module")
def corrupt(tmp_path_factory):
    """tests/data/paper-s1.mcap with bytes of its last chunk's zstd frame scrambled."""
    data = bytearray(DATA.read_bytes())
    offsets = chunk_offsets(bytes(data))
    assert len(offsets) >= 2, "the test recording needs two chunks"
    at = offsets[-1] + 9 + 8 + 8 + 8 + 4  # opcode, length, start/end time, uncompressed size, CRC
    at += 4 + struct.unpack_from("<I", data, at)[0] + 8  # the compression name, the records' length
    for i in range(at + 20, at + 60):
        data[i] ^= 0x5A
    path = tmp_path_factory.mktemp("damaged") / "corrupt.mcap"
    path.write_bytes(bytes(data))
    return path


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(wolfnav_cmd(*args), cwd=REPO, capture_output=True, text=True, timeout=120)


def test_a_corrupt_chunk_is_skipped_and_the_rest_read(corrupt):
    whole, log = read_log(DATA), read_log(corrupt)
    assert log.recovered and "1 of" in log.note and "ZstdError" in log.note and str(corrupt) in log.note
    assert 0 < len(log.messages) < len(whole.messages)
    assert [m.data for m in log.messages] == [m.data for m in whole.messages[:len(log.messages)]]


@pytest.mark.parametrize("command", [["report"], ["report", "--json"], ["view", "-o", "{tmp}/v.rrd"]])
def test_report_and_view_of_a_corrupt_chunk_say_so_and_succeed(corrupt, command, tmp_path):
    r = run(command[0], str(corrupt), *[a.format(tmp=tmp_path) for a in command[1:]])
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr[-2000:]
    assert "chunks unreadable" in r.stderr


def test_replay_of_a_corrupt_chunk_reads_it_without_a_traceback(corrupt):
    r = run("replay", str(corrupt), "--topic", "no_such_key")  # exits before any bus: nothing to play
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr[-2000:]
    assert "chunks unreadable" in r.stderr and "no messages to replay" in r.stderr


def test_a_file_of_only_the_magic_is_bad_input(tmp_path):
    path = tmp_path / "magic.mcap"
    path.write_bytes(MAGIC)
    with pytest.raises(InputError, match="nothing readable after the MCAP magic"):
        read_log(path)
    r = run("report", str(path))
    assert r.returncode == 2 and r.stdout == "", r.stdout
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "no message could be read" in lines[0]
