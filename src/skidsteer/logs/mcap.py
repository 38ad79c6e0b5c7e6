"""Message records of MCAP files, read chunk by chunk: the fast path of
:func:`skidsteer.logs.readers.read_bag` for MCAP storage.

``rosbags`` opens every bag (its connections, its metadata, ROS 1 and sqlite3 storage) and is
the reader of record. Its MCAP message iterator, though, is pure Python that wraps every
record in its own ``BytesIO`` and merges chunks through a heap: about 5 µs a message, three
quarters of the time of reading a 10-minute bag (docs/logs.md, section 1). A message record
is five fixed fields and the payload, so this module reads them itself with one
``struct.unpack_from`` each.

The layout is the MCAP specification, format version 0 (https://mcap.dev/spec): after the
8-byte magic ``\\x89MCAP0\\r\\n`` comes a sequence of records, each an opcode (uint8), a
content length (uint64) and the content; integers are little-endian and a string is a
uint32 byte length and UTF-8. The records read here:

* Channel (0x04): id (uint16), schema id (uint16), topic, message encoding, metadata (the
  message type is rosbags' to know: a channel is matched by its topic);
* Message (0x05): channel id (uint16), sequence (uint32), log time (uint64, ns), publish
  time (uint64, ns), then the payload to the record's end;
* Chunk (0x06): message start and end time (uint64 each), uncompressed size (uint64),
  uncompressed CRC-32 (uint32, 0: none), compression (string: "", "lz4" or "zstd"), records
  (uint64 length + bytes): a run of the records above, compressed as a whole;
* Data End (0x0F): the end of the data section; the summary after it is not needed (a
  Footer, 0x02, ends the scan too).

Every other record is skipped by its length. The file is read one record at a time, so at
most one chunk (the rosbags writer closes a chunk at 1 MiB) is held. Messages come out in
file order with the log time as their stamp, the stamp rosbags gives; the caller sorts by
time.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Iterator
from pathlib import Path

from .drivelog import LogError

MAGIC = b"\x89MCAP0\r\n"
_OP_LEN = struct.Struct("<BQ")
_MESSAGE = struct.Struct("<HIQQ")
_U16 = struct.Struct("<H")
_U32 = struct.Struct("<I")
_CHUNK = struct.Struct("<QQQI")
_U64 = struct.Struct("<Q")
FOOTER, CHANNEL, MESSAGE, CHUNK, DATA_END = 0x02, 0x04, 0x05, 0x06, 0x0F


def _string(buf, pos: int) -> tuple[str, int]:
    (n,) = _U32.unpack_from(buf, pos)
    return bytes(buf[pos + 4:pos + 4 + n]).decode(), pos + 4 + n


def _decompressor(where: str, compression: str):
    if compression == "":
        return lambda data: data
    if compression == "lz4":
        import lz4.frame  # a dependency of rosbags
        return lz4.frame.decompress
    if compression == "zstd":
        try:
            from compression import zstd  # Python 3.14
        except ImportError:
            try:
                from backports import zstd  # what rosbags installs before 3.14
            except ImportError:
                import zstandard as zstd
        return zstd.decompress
    raise LogError(f"{where}: MCAP chunk compression {compression!r} is not one of "
                   "'', 'lz4', 'zstd'")


class _Scan:
    """The records of one file; ``wanted`` maps a topic to what each of its messages is
    yielded with."""

    def __init__(self, where: str, wanted: dict):
        self.where, self.wanted = where, wanted
        self.channels: dict[int, object] = {}  # channel id -> the caller's connection

    def truncated(self, offset: int):
        return LogError(f"{self.where}: MCAP file truncated at byte {offset}")

    def definition(self, buf, pos: int):
        """A channel record at ``pos`` (its content): its id, schema id, topic and message
        encoding."""
        (cid,) = _U16.unpack_from(buf, pos)
        topic, q = _string(buf, pos + 4)
        encoding = _string(buf, q)[0]
        conn = self.wanted.get(topic)
        if conn is not None:
            if encoding != "cdr":
                raise LogError(f"{self.where}: topic {topic!r} is encoded as {encoding!r}, "
                               "not 'cdr' (ROS 2)")
            self.channels[cid] = conn

    def records(self, buf) -> Iterator[tuple[object, int, bytes]]:
        """The messages of the records in ``buf`` (a chunk's uncompressed content)."""
        pos, end = 0, len(buf)
        unpack, message, channels = _OP_LEN.unpack_from, _MESSAGE.unpack_from, self.channels
        while pos < end:
            if end - pos < 9:
                raise self.truncated(pos)
            op, n = unpack(buf, pos)
            body = pos + 9
            pos = body + n
            if pos > end:
                raise self.truncated(end)
            if op == MESSAGE:
                cid, _, stamp, _ = message(buf, body)
                conn = channels.get(cid)
                if conn is not None:
                    yield conn, stamp, bytes(buf[body + 22:pos])
            elif op == CHANNEL:
                self.definition(buf, body)


def mcap_files(path: Path, reader) -> list[Path]:
    """The MCAP files of a bag opened by ``rosbags`` (``reader``: its ``AnyReader``) that
    this module can read in its place: a ROS 2 bag whose storage is MCAP without rosbag2's
    file or message compression (its own chunk compression is fine), or a bare ``.mcap``
    file; otherwise ``[]``, and rosbags reads the messages."""
    if not reader.is2 or len(reader.readers) != 1:
        return []
    if getattr(reader.readers[0], "compression_mode", "unknown") not in (None, "", "none"):
        return []
    if path.is_file():
        return [path] if path.suffix == ".mcap" else []
    files = sorted(path.glob("*.mcap"))
    return files if files and not any(path.glob("*.db3")) else []


def messages(path: str | Path, wanted: dict) -> Iterator[tuple[object, int, bytes]]:
    """``(connection, log time in ns, CDR payload)`` for every message of ``path`` (an MCAP
    file) whose channel's topic is a key of ``wanted`` (the value is the ``connection``
    yielded), in file order; such a channel must be encoded as ``cdr``."""
    where = str(path)
    scan = _Scan(where, wanted)
    with open(path, "rb") as f:
        if f.read(8) != MAGIC:
            raise LogError(f"{where}: not an MCAP file (its first 8 bytes are not the magic)")
        offset = 8
        while True:
            head = f.read(9)
            if len(head) < 9:
                raise scan.truncated(offset)
            op, n = _OP_LEN.unpack(head)
            if op in (CHUNK, MESSAGE, CHANNEL):
                content = f.read(n)
                if len(content) < n:
                    raise scan.truncated(offset + 9 + len(content))
                if op == CHUNK:
                    _, _, size, crc = _CHUNK.unpack_from(content, 0)
                    compression, q = _string(content, 28)
                    (m,) = _U64.unpack_from(content, q)
                    corrupt = LogError(f"{where}: MCAP chunk at byte {offset} is corrupt "
                                       f"(it does not decompress to its stated size and "
                                       f"CRC)")
                    try:
                        raw = _decompressor(where, compression)(
                            memoryview(content)[q + 8:q + 8 + m])
                    except LogError:
                        raise
                    except Exception as e:  # each decompressor raises its own error type
                        raise corrupt from e
                    if len(raw) != size or (crc and zlib.crc32(raw) != crc):
                        raise corrupt
                    yield from scan.records(raw)
                else:
                    yield from scan.records(head + content)
            elif op in (DATA_END, FOOTER):
                return
            else:
                f.seek(n, 1)
            offset += 9 + n
