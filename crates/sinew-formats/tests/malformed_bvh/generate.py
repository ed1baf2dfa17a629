#!/usr/bin/env python3
"""Writes the malformed-BVH corpus.

Each case is a small BVH text with one fault; `@@` marks where the fault is, and the
expected error line comes from that mark (this script), not from the reader. The message
fragment is what the reader must say there. Run from this folder: python3 generate.py
(writes *.bvh and EXPECTED).
"""
import os

HEAD = "HIERARCHY\nROOT hips\n{\n  OFFSET 0 90 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
LEG = "  JOINT leg\n  {\n    OFFSET 10 -40 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n    End Site\n    {\n      OFFSET 0 -40 0\n    }\n  }\n"
TAIL = "}\n"
MOTION = "MOTION\nFrames: 2\nFrame Time: 0.033333\n0 90 0 0 0 0 10 0 0\n0 91 0 5 0 0 20 0 0\n"
GOOD = HEAD + LEG + TAIL + MOTION

cases = [
    # name, text with @@ at the fault (bytes allowed), message fragment
    ("empty", "@@", "expected 'HIERARCHY', found the end of the file"),
    ("not_bvh", "@@{\"asset\": {\"version\": \"2.0\"}}\n", "expected 'HIERARCHY'"),
    ("joint_before_root", "HIERARCHY\n@@JOINT a\n{\n}\n", "expected 'ROOT' or 'MOTION', found 'JOINT'"),
    ("root_without_name", "HIERARCHY\n@@ROOT\n{\n  OFFSET 0 0 0\n}\n", "expected a name after 'ROOT'"),
    ("bad_offset", "HIERARCHY\nROOT a\n{\n  OFFSET 0 @@x 0\n}\nMOTION\n", "an OFFSET component (a finite number), found 'x'"),
    ("offset_infinite", "HIERARCHY\nROOT a\n{\n  OFFSET 0 @@1e39 0\n}\nMOTION\n", "an OFFSET component (a finite number), found '1e39'"),
    ("seven_channels", "HIERARCHY\nROOT a\n{\n  OFFSET 0 0 0\n  CHANNELS @@7 Xposition\n}\n", "a channel count of 1 to 6, found '7'"),
    ("unknown_channel", "HIERARCHY\nROOT a\n{\n  OFFSET 0 0 0\n  CHANNELS 1 @@Wrotation\n}\n", "found 'Wrotation'"),
    ("short_channel_list", "HIERARCHY\nROOT a\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xrotation Yrotation\n@@}\n", "expected a channel (Xposition … Zrotation), found '}'"),
    ("end_site_with_channels", HEAD + "  End Site\n  {\n    OFFSET 0 10 0\n    @@CHANNELS 1 Xrotation\n  }\n" + TAIL + MOTION, "expected '}', found 'CHANNELS'"),
    ("extra_close", HEAD + LEG + TAIL + "@@}\n" + MOTION, "expected 'ROOT' or 'MOTION', found '}'"),
    ("unclosed", HEAD + LEG + "@@", "found the end of the file"),
    ("no_frames_line", HEAD + LEG + TAIL + "MOTION\n@@Frame Time: 0.1\n", "expected 'Frames:', found 'Frame'"),
    ("negative_frames", HEAD + LEG + TAIL + "MOTION\nFrames: @@-1\nFrame Time: 0.1\n", "expected a frame count, found '-1'"),
    ("frames_past_usize", HEAD + LEG + TAIL + "MOTION\nFrames: @@99999999999999999999999\nFrame Time: 0.1\n", "expected a frame count"),
    ("frames_past_the_file", HEAD + LEG + TAIL + "MOTION\nFrames: @@1000000\nFrame Time: 0.1\n0 90 0 0 0 0 10 0 0\n", "need 9000000 values, the file has 9"),
    ("zero_frame_time", HEAD + LEG + TAIL + "MOTION\nFrames: 1\nFrame Time: @@0\n0 90 0 0 0 0 10 0 0\n", "a frame time above 0"),
    ("frame_time_word", HEAD + LEG + TAIL + "MOTION\nFrames: 1\nFrame Time: @@fast\n0 90 0 0 0 0 10 0 0\n", "expected the frame time (a finite number), found 'fast'"),
    ("motion_past_max_time", HEAD + LEG + TAIL + "MOTION\nFrames: @@2\nFrame Time: 1e30\n0 90 0 0 0 0 10 0 0\n0 90 0 0 0 0 10 0 0\n", "last past"),
    ("value_nan", HEAD + LEG + TAIL + "MOTION\nFrames: 1\nFrame Time: 0.1\n0 90 0 0 @@nan 0 10 0 0\n", "a channel value (a finite number), found 'nan'"),
    ("values_short", HEAD + LEG + TAIL + "MOTION\nFrames: @@2\nFrame Time: 0.1\n0 90 0 0 0 0 10 0 0\n0 90 0 0 0 0 10 0\n", "need 18 values, the file has 17"),
    ("values_extra", HEAD + LEG + TAIL + "MOTION\nFrames: 1\nFrame Time: 0.1\n0 90 0 0 0 0 10 0 0 @@7\n", "expected the end of the file after 1 frames, found '7'"),
    ("crlf_bad_offset", ("HIERARCHY\nROOT a\n{\n  OFFSET 0 0 @@zero\n}\nMOTION\n").replace("\n", "\r\n"), "found 'zero'"),
    ("bom_then_garbage", "\ufeff@@HIERARCHI\nROOT a\n", "expected 'HIERARCHY', found 'HIERARCHI'"),
    ("not_utf8", b"HIERARCHY\nROOT a\n{\n  OFFSET 0 0 0\n}\nMOTION\nFrames: 1\n@@Frame \xff\xfe Time: 0.1\n", "expected UTF-8 text"),
]

rows = ["# file<TAB>line<TAB>message fragment (written by generate.py)"]
names = set()
for name, text, fragment in cases:
    assert name not in names, name
    names.add(name)
    data = text if isinstance(text, bytes) else text.encode("utf-8")
    mark = data.index(b"@@")
    line = data[:mark].count(b"\n") + 1
    data = data.replace(b"@@", b"", 1)
    with open(f"{name}.bvh", "wb") as f:
        f.write(data)
    rows.append(f"{name}.bvh\t{line}\t{fragment}")
with open("EXPECTED", "w") as f:
    f.write("\n".join(rows) + "\n")
# The valid base the cases are cut from, so that the test shows it loads.
with open("valid.bvh", "w") as f:
    f.write(GOOD)
