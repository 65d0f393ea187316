#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets into fuzz/corpus/<target>/: valid inputs, and a few
near-valid ones, that show each fuzzer the formats it is to mutate. Run it again after a format
changes; scripts/fuzz runs the fuzzers on copies, so the seeds stay as written here (plus any input
that once found a bug, added by hand under a name saying what it found)."""

import json
import pathlib
import struct

HERE = pathlib.Path(__file__).resolve().parent
CORPUS = HERE / "corpus"
SCENES = HERE.parent / "pathtracer" / "scenes"


def write(target, name, data):
    folder = CORPUS / target
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_bytes(data if isinstance(data, bytes) else data.encode())


def u64(*values):
    return b"".join(struct.pack("<Q", v) for v in values)


def text(s):
    return u64(len(s)) + s.encode()


def rng(first, count):
    return u64(first, count)


# Command lines, one argv word per line.
for name, words in {
    "defaults": [],
    "help": ["--help"],
    "size": ["--width", "64", "--height", "48", "--spp", "4", "--checksum"],
    "strategy": ["--strategy", "work_stealing", "--threads", "2", "--seed", "7"],
    "chunk": ["--strategy", "master_worker", "--chunk", "wf:1,2", "--prefetch", "2"],
    "serial": ["--strategy", "serial", "--output", "out.ppm"],
    "resume": ["--checkpoint", "run.wqj", "--resume", "--checkpoint-interval", "0.5"],
    "observe": ["--trace", "t.json", "--costs", "c.csv", "--stats", "s.json", "--quiet"],
    "delays": ["--slowdown", "1=3,2=0.5", "--random-delay", "0.01", "--delay-seed", "3"],
    "modes": ["--coordinator", "dedicated", "--threading", "funneled", "--integrator", "nee",
              "--kernel", "scalar", "--grain", "4"],
    "equals": ["--width=10", "--spp=1", "--scene=pathtracer/scenes/cornell.json"],
    "bad_value": ["--width", "-3"],
    "repeated": ["--spp", "1", "--spp", "2"],
}.items():
    write("options", name, "\n".join(words))

# Chunk policies: worker count - 1, items (u16), then the specification.
for i, spec in enumerate(["ss", "fixed:4", "fsc:1", "gss", "tss", "fac2", "wf:1,2,3", "wf:0.5,2",
                          "awf-b", "awf-c", "af", "fixed:", "wf:1,,2", "gss:3"]):
    workers = 3 if spec.startswith("wf:1,2") else 2
    write("chunk_policy", f"seed_{i}", bytes([workers - 1]) + struct.pack("<H", 100 + 37 * i) + spec.encode())

# Wire messages: the decoder's number (wire_fuzz.cpp), then the payload as the encoders write it.
hello = text("") + u64(2) + text("strategy") + text("master_worker") + text("items") + text("100")
done_stats = struct.pack("<i", 1) + u64(10, 2) + struct.pack("<dd", 0.5, 0.1) + u64(3, 80, 40, 1 << 20) \
    + struct.pack("<dd", 0.7, 0.6)
event = struct.pack("<qqQQiiiiB7x", 100, 50, 0, 4, 1, 0, -1, -1, 0)
cost = u64(3) + struct.pack("<d", 0.01)
wire = {
    "hello": (0, hello),
    "config_problem": (1, text("the ranks disagree")),
    "result_piece": (2, struct.pack("<dd", 1.0, 2.0) + u64(7) + rng(4, 2) + u64(8)),
    "done": (3, done_stats + u64(1) + event + u64(1) + cost),
    "done_empty": (3, done_stats + u64(0) + u64(0)),
    "failure": (4, struct.pack("<i", 2) + text("boom")),
    "item_failed": (5, rng(4, 3) + u64(5) + b"\x01" + text("boom")),
    "retry": (6, rng(4, 3) + u64(6)),
    "chunk_ask": (7, u64(3) + struct.pack("<dd", 0.5, 0.01)),
    "chunk_grant": (8, rng(10, 5)),
    "steal_reply": (9, rng(10, 5) + u64(7)),
    "release_ask": (10, u64(9)),
    "range_list": (11, u64(2) + rng(0, 2) + rng(5, 3)),
    "go": (12, u64(20) + u64(3) + rng(0, 2) + rng(5, 3) + rng(10, 10)),
    "raw": (13, u64(2) + struct.pack("<dd", 1.5, -2.0)),
    "raw_vectors": (14, u64(2) + u64(2) + struct.pack("<ff", 1, 2) + u64(0)),
    # Boost binary archives (no header) of std::string: the string's length, then its characters.
    "archive_string": (15, u64(2) + u64(11) + u64(3) + b"abc" + u64(8) + u64(0)),
    "tasks": (17, u64(3) + u64(4, 5, 6)),
    "tasks_vectors": (18, u64(1) + u64(2) + struct.pack("<ii", 1, 2)),
    "outcome": (19, u64(8) + struct.pack("<d", 2.5) + u64(2) + u64(7, 8)),
    "outcome_archive": (20, u64(19) + u64(11) + u64(3) + b"abc" + u64(1) + u64(1) + struct.pack("<i", 9)),
    "batch_ask": (21, u64(1) + struct.pack("<i", 2) + u64(3) + struct.pack("<dd", 0.5, 0.01)),
    "group_ask": (22, b"\x01" + u64(3) + struct.pack("<dd", 0.5, 0.01)),
    # A leader's hellos: its own (rank 4), then rank 5's as "the same as the leader's" (empty).
    "copy_ask": (24, rng(10, 9) + u64(2) + rng(11, 1) + rng(13, 2)),
    "relay_bundle": (23, u64(2) + struct.pack("<ii", 4, 1) + u64(len(hello)) + hello + struct.pack("<ii", 5, 1) + u64(0)),
}
for name, (which, payload) in wire.items():
    write("wire", name, bytes([which]) + payload)

# Journals in the structured form of journal_fuzz.cpp (odd first byte): records of u16 first item,
# u8 item count, u8 byte count and the bytes; the last two bytes pick a byte to flip (none if past
# the end).
def record(first, count, payload):
    return struct.pack("<HBB", first, count, len(payload)) + payload

write("journal", "records", b"\x01" + record(0, 2, b"\x00" * 16) + record(2, 1, b"\x11" * 8) + b"\xff\xff")
write("journal", "overlap", b"\x01" + record(0, 4, b"\x00" * 32) + record(2, 1, b"\x11" * 8) + b"\xff\xff")
write("journal", "outside", b"\x01" + record(999, 2, b"\x00" * 16) + b"\xff\xff")
write("journal", "flipped", b"\x01" + record(0, 2, b"\x00" * 16) + b"\x40\x00")
write("journal", "raw_header", b"\x00" + b"WQJRNL01" + u64(1000, 4) + b"fuzz")

# Scene files: smallpt's, and a few small ones near the limits.
for path in sorted(SCENES.glob("*.json")):
    write("scene", path.stem, path.read_bytes())
small = {"spheres": [{"name": "light", "radius": 1, "position": [0, 0, 0], "emission": [1, 1, 1],
                      "colour": [0, 0, 0], "material": "diffuse"}]}
write("scene", "small", json.dumps(small))
small["camera"] = {"position": [0, 0, 100], "direction": [0, 0, -1], "film_scale": 0.5}
write("scene", "camera", json.dumps(small))
write("scene", "syntax_error", '{"spheres": [ {"radius": 1e400, }')
