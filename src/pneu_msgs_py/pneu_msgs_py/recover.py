"""Recover a rosbag2 MCAP bag whose writer was killed (no summary, no footer, no ``metadata.yaml``).

``python -m pneu_msgs_py.recover BAG [--json]``

The recorder writes MCAP in chunks (``rosbags``' writer), closing one at least
every :data:`pneu_msgs_py.parameters.FLUSH_EVERY_S` (0.25 s; or at 1 MiB); a chunk
reaches the file whole when it closes, and the schemas and channels travel in
the first chunk.  After a SIGKILL the file holds the header and every closed
chunk, then perhaps part of the next one.  This reads the file record by
record (``mcap``'s stream reader) up to the first incomplete or damaged record,
keeps every message of the complete chunks, and writes a new, whole bag
(:class:`pneu_msgs_py.bag.BagWriter`, same topics, log times and CDR bytes)
in its place.  The damaged original is kept beside it as ``BAG.partial``.
At most the chunk being filled when the process died is lost: for the
recorder, the last 0.25 s or so.

A bag that already opens is left alone, and so is one whose file a process
still holds open (a live recorder).  Exit code 2 with one line for a path
that is not a bag directory; 1 if it cannot be recovered.
"""
from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from .topics import TOPICS


class RecoverError(Exception):
    """The bag cannot be recovered (message says why)."""


@dataclass
class Recovery:
    """What :func:`recover` did."""

    bag: Path
    needed: bool
    messages: dict[str, int] = field(default_factory=dict)
    skipped_topics: list[str] = field(default_factory=list)
    stopped_at: str = ""
    kept_original: Path | None = None


def bag_opens(path: Path) -> bool:
    """True if ``path`` is a rosbag2 directory that ``rosbags`` opens."""
    from rosbags.rosbag2 import Reader

    try:
        with Reader(path):
            return True
    except Exception:  # noqa: BLE001 - any failure means "does not open"
        return False


def read_partial_mcap(path: Path) -> tuple[list[tuple[str, int, bytes]], str]:
    """``(topic, log_time_ns, data)`` of every message before the first incomplete record, and why it stopped."""
    from mcap.exceptions import McapError
    from mcap.records import Channel, Footer, Message
    from mcap.stream_reader import StreamReader

    channels: dict[int, str] = {}
    out: list[tuple[str, int, bytes]] = []
    why = "end of file"
    with open(path, "rb") as fh:
        reader = StreamReader(fh, validate_crcs=False, record_size_limit=1 << 30)
        try:
            for rec in reader.records:
                if isinstance(rec, Channel):
                    channels[rec.id] = rec.topic
                elif isinstance(rec, Message) and rec.channel_id in channels:
                    out.append((channels[rec.channel_id], rec.log_time, bytes(rec.data)))
                elif isinstance(rec, Footer):
                    why = "footer (the file was complete)"
                    break
        except (McapError, EOFError, ValueError, OSError, MemoryError) as exc:
            why = f"{type(exc).__name__}: {exc}"[:200]
    return out, why


def writers_of(path: Path) -> list[int]:
    """PIDs of processes holding ``path`` open (from /proc; empty where /proc cannot be read)."""
    target = path.resolve()
    pids = []
    for fd_dir in Path("/proc").glob("[0-9]*/fd"):
        try:
            for fd in fd_dir.iterdir():
                try:
                    if Path(fd.readlink()).resolve() == target:
                        pids.append(int(fd_dir.parent.name))
                        break
                except OSError:
                    continue
        except OSError:
            continue
    return pids


def recover(bag: str | Path) -> Recovery:
    """Make ``bag`` open again; returns what was done.  See the module notes."""
    from .bag import BagWriter

    bag = Path(bag)
    if not bag.is_dir():
        raise FileNotFoundError(f"{bag}: not a bag directory")
    if bag_opens(bag):
        return Recovery(bag, needed=False)
    files = sorted(bag.glob("*.mcap"))
    if len(files) != 1:
        raise RecoverError(f"{bag}: expected one .mcap file, found {len(files)}")
    busy = writers_of(files[0])
    if busy:
        raise RecoverError(f"{files[0]} is still open in process {', '.join(map(str, busy))}; stop it first")
    msgs, why = read_partial_mcap(files[0])
    if not msgs:
        raise RecoverError(f"{files[0]}: no complete chunk to recover ({why})")
    known = [t for t in dict.fromkeys(t for t, _, _ in msgs) if t in TOPICS]
    skipped = sorted({t for t, _, _ in msgs if t not in TOPICS})
    partial = bag.with_name(bag.name + ".partial")
    rebuilt = bag.with_name(bag.name + ".recovered")
    for p in (partial, rebuilt):
        if p.exists():
            raise RecoverError(f"{p} exists; move it away first")
    # the rebuilt bag is written beside the original under a visible name, then the two are swapped:
    # if this is interrupted, BAG (or BAG.partial) and BAG.recovered are both there, named for what they are
    tmp = Path(tempfile.mkdtemp(prefix=f".{bag.name}.recover.", dir=bag.parent)) / bag.name
    counts: dict[str, int] = {}
    try:
        with BagWriter(tmp, known) as writer:
            for topic, t, data in sorted((m for m in msgs if m[0] in TOPICS), key=lambda m: m[1]):
                writer.write(topic, t, data)
                counts[topic] = counts.get(topic, 0) + 1
        tmp.rename(rebuilt)
    except (ValueError, OSError) as exc:
        raise RecoverError(f"{bag}: cannot write the recovered bag: {exc}") from None
    finally:
        shutil.rmtree(tmp.parent, ignore_errors=True)
    # the rebuilt bag carries the original's directory name inside (its .mcap file is named after it)
    bag.rename(partial)
    rebuilt.rename(bag)
    return Recovery(bag, True, counts, skipped, why, partial)


def command(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pneu_msgs_py.recover", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", metavar="BAG")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    try:
        r = recover(args.bag)
    except FileNotFoundError as exc:
        print(f"error: argument BAG: {exc}", file=sys.stderr)
        return 2
    except RecoverError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps({"bag": str(r.bag), "needed": r.needed, "messages": r.messages,
                          "skipped_topics": r.skipped_topics, "stopped_at": r.stopped_at,
                          "kept_original": None if r.kept_original is None else str(r.kept_original)}))
    elif not r.needed:
        print(f"{r.bag} opens; nothing to do")
    else:
        print(f"recovered {sum(r.messages.values())} messages on {len(r.messages)} topics into {r.bag} "
              f"(read up to: {r.stopped_at}); the damaged original is {r.kept_original}")
    return 0


def main(argv: list[str] | None = None) -> None:
    sys.exit(command(argv))


if __name__ == "__main__":
    main()
