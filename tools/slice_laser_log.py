"""Cut the small test slices of tests/data/laser_logs/ from the SLAM-benchmark logs.

Developer script (never imported by the package). The slices are committed; CI never reads
the originals. Usage::

    python tools/slice_laser_log.py bag SRC.bag OUT.bag [--seconds 10]
    python tools/slice_laser_log.py carmen SRC.log[.gz] OUT.log.gz [--lines 30]

``bag``: the first ``--seconds`` (record time from the bag's start) of ``/scan``, ``/odom`` and
``/tf_static`` of a ROS 1 bag, copied byte for byte (the original connections' message
definitions and md5 sums) into a new ROS 1 bag (bz2 chunks), with rosbags' ``rosbag1.Writer``.
``carmen``: the first ``--lines`` lines of a CARMEN log (plain or gzip), written as gzip.
"""

from __future__ import annotations

import argparse
import gzip
from pathlib import Path

from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Writer

TOPICS = ("/scan", "/odom", "/tf_static")


def slice_bag(src: Path, out: Path, seconds: float) -> dict[str, int]:
    """Copy the first ``seconds`` of :data:`TOPICS` of ``src`` into ``out``; counts a topic."""
    counts = dict.fromkeys(TOPICS, 0)
    out.unlink(missing_ok=True)  # the writer refuses an existing file
    writer = Writer(out)
    writer.set_compression(Writer.CompressionFormat.BZ2)
    with AnyReader([src]) as reader, writer:
        conns = [c for c in reader.connections if c.topic in TOPICS]
        targets = {
            c.id: writer.add_connection(
                c.topic, c.msgtype, msgdef=c.msgdef.data, md5sum=c.digest,
                callerid=c.ext.callerid, latching=c.ext.latching,
            )
            for c in conns
        }  # fmt: skip
        end = reader.start_time + int(seconds * 1e9)
        for conn, ns, raw in reader.messages(connections=conns):
            if ns > end:
                break
            writer.write(targets[conn.id], ns, raw)
            counts[conn.topic] += 1
    return counts


def slice_carmen(src: Path, out: Path, lines: int) -> int:
    """The first ``lines`` lines of ``src`` (plain or gzip) into ``out`` (gzip)."""
    opener = gzip.open if src.read_bytes()[:2] == b"\x1f\x8b" else open
    with opener(src, "rt", encoding="latin-1") as f:
        head = [line for _, line in zip(range(lines), f, strict=False)]
    with gzip.open(out, "wt", encoding="latin-1") as g:
        g.writelines(head)
    return len(head)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("kind", choices=("bag", "carmen"))
    parser.add_argument("src", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--lines", type=int, default=30)
    args = parser.parse_args()
    if args.kind == "bag":
        print(slice_bag(args.src, args.out, args.seconds))
    else:
        print(slice_carmen(args.src, args.out, args.lines), "lines")
    print(args.out, args.out.stat().st_size, "bytes")


if __name__ == "__main__":
    main()
