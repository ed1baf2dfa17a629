#!/usr/bin/env python3
"""Writes the malformed-M3D corpus from ../data/tiny.m3d.

Each case changes the valid file in one place. The expected error line and message
fragment come from where the change was made (this script), not from the reader.
Run from this folder: python3 generate.py  (writes *.m3d and EXPECTED).
"""
import os

base = open(os.path.join(os.path.dirname(__file__), "..", "data", "tiny.m3d")).read()
lines = base.split("\n")


def line_of(needle, nth=1):
    """1-based line number of the nth line containing needle."""
    k = 0
    for i, l in enumerate(lines):
        if needle in l:
            k += 1
            if k == nth:
                return i + 1
    raise SystemExit(f"not found: {needle}")


def replace_on(needle, old, new, nth=1):
    ln = line_of(needle, nth)
    out = list(lines)
    assert old in out[ln - 1], (needle, old)
    out[ln - 1] = out[ln - 1].replace(old, new, 1)
    return "\n".join(out), ln


def truncate_after(needle, nth=1):
    """Keeps the file up to and including the line with needle; the error is at the end."""
    ln = line_of(needle, nth)
    text = "\n".join(lines[:ln]) + "\n"
    return text, ln + 1  # end of file is on the line after the last newline


cases = []


def case(name, text, line, fragment):
    cases.append((name, text, line, fragment))


case("empty", "", 1, "section banner, found end of file")
cases.append(("garbage", bytes(range(256)) * 3, 1, "section banner"))
t, l = truncate_after("#Vertices"); case("truncated_header", t, l, "expected '#Triangles', found end of file")
t, l = truncate_after("Roughness: 0.8"); case("truncated_materials", t, l, "expected 'AlphaClip:', found end of file")
t, l = truncate_after("SubsetID: 0"); case("truncated_subsets", t, l, "expected 'SubsetID:', found end of file")
t, l = truncate_after("Tex-Coords: 1 0"); case("truncated_vertices", t, l, "expected 'BlendWeights:', found end of file")
t, l = truncate_after("0 2 1"); case("truncated_triangles", t, l, "expected a triangle vertex index, found end of file")
t, l = truncate_after("BoneOffset0"); case("truncated_offsets", t, l, "expected 'BoneOffset1', found end of file")
t, l = truncate_after("ParentIndexOfBone0"); case("truncated_hierarchy", t, l, "expected 'ParentIndexOfBone1:', found end of file")
t, l = truncate_after("Time: 0 Pos: 0 1 0"); case("truncated_clip", t, l, "expected 'Time:', found end of file")
t, l = replace_on("Position: 1 0 0", "Position:", "Positon:"); case("wrong_label", t, l, "expected 'Position:', found 'Positon:'")
t, l = replace_on("Normal: 0 0 -1", "Normal: ", "", 2); case("missing_label", t, l, "expected 'Normal:', found '0'")
t, l = replace_on("Time: 1 Pos: 0 0.5 0", "0.5", "abc"); case("non_number", t, l, "expected a translation component (a finite number), found 'abc'")
t, l = replace_on("Position: 0 1 0", "Position: 0 1", "Position: 0 nan"); case("nan", t, l, "found 'nan'")
t, l = replace_on("BlendWeights: 0.5 0.5", "0.5 0.5", "0.5 inf"); case("infinity", t, l, "found 'inf'")
t, l = replace_on("Roughness: 0.5", "0.5", "1e39"); case("float_overflow", t, l, "out of the f32 range")
t, l = replace_on("Bone0 #Keyframes: 2", "2", "3"); case("count_larger_than_entries", t, line_of("}", 1) , "expected 'Time:', found '}'")
t, l = replace_on("Bone1 #Keyframes: 2", "2", "1"); case("count_smaller_than_entries", t, line_of("Time: 1 Pos: 0 1 0"), "expected '}', found 'Time:'")
t, l = replace_on("#Bones 2", "2", "-2"); case("negative_count", t, l, "found negative -2")
t, l = replace_on("#Vertices 4", "4", "4000000000"); case("count_4_billion", t, line_of("***Triangles***"), "expected 'Position:'")
t, l = replace_on("#Triangles 2", "2", "99999999999"); case("count_past_u32", t, l, "at most 4294967295")
t, l = replace_on("#Bones 2", "2", "2.5"); case("float_count", t, l, "(an integer), found '2.5'")
t, l = replace_on("ParentIndexOfBone1: 0", "0", "7"); case("parent_out_of_range", t, l, "parent index 7 out of range")
t, l = replace_on("ParentIndexOfBone0: -1", "-1", "1"); case("parent_cycle", t, l, "does not come before it")
t, l = replace_on("ParentIndexOfBone1: 0", "0", "1"); case("parent_self", t, l, "does not come before it")
t, l = replace_on("BlendIndices: 0 1 0 0", "0 1", "0 2"); case("blend_index_out_of_range", t, l, "blend index 2 out of range")
t, l = replace_on("BlendIndices: 1 0 0 0", "1 0 0 0", "-1 0 0 0"); case("blend_index_negative", t, l, "blend index -1 out of range")
t, l = replace_on("1 2 3", "3", "4"); case("triangle_index_out_of_range", t, l, "triangle vertex index 4 >= #Vertices 4")
t, l = replace_on("1 2 3", "3", "70000"); case("triangle_index_not_u16", t, l, "in 0..=65535, found 70000")
# Remove Bone1's whole block: the clip then closes where Bone1 was expected.
s = base.split("\tBone1 #Keyframes")
s2 = s[1].split("\t}\n", 1)[1]
t = s[0] + s2.lstrip("\n")
case("clip_missing_bone", t, t.split("\n").index("}") + 1, "expected 'Bone1', found '}'")
t, l = replace_on("Time: 1 Pos: 0 1 0", "Time: 1", "Time: -0.5"); case("keys_not_sorted", t, l, "is not after the previous key's time 0")
t, l = replace_on("Name: mat_b", "mat_b", "mat b"); case("name_with_space", t, l, "expected 'Diffuse:', found 'b'")
t, l = replace_on("Bone0 #Keyframes: 2", "2", "0"); case("zero_keyframes", t, l + 1, "has no keyframes")
t, l = replace_on("SubsetID: 1", "VertexCount: 3", "VertexCount: 4"); case("subset_out_of_range", t, l, "exceed #Vertices 4")
t, l = replace_on("***Vertices***", "Vertices", "Vertexes"); case("wrong_banner", t, l, "'***Vertices***' section banner")
t, l = replace_on("AlphaClip: 1", "1", "2"); case("alpha_clip_not_bool", t, l, "in 0..=1, found 2")
case("trailing_data", base + "surprise\n", len(lines), "expected end of file")
raw = base.encode().replace(b"Name: mat_a", b"Name: mat_\xff\xfe")
cases.append(("name_not_utf8", raw, line_of("Name: mat_a"), "non-UTF-8"))
t, l = replace_on("BoneOffset1", "BoneOffset1", "Offset1"); case("offset_label_wrong", t, l, "expected 'BoneOffset1'")
t, l = replace_on("BlendWeights: 0.75 0.25 0 0", "0.75 0.25", "1.25 -0.25"); case("negative_weight", t, l, "expected blend weights >= 0, found -0.25")
t, l = replace_on("BlendWeights: 0.5 0.5 0 0", "0.5 0.5", "3e38 3e38"); case("weight_sum_overflows", t, l, "with a finite sum")
t, l = replace_on("Time: 0 Pos: 0 0 0", "Time: 0", "Time: -3e38"); case("key_time_huge", t, l, "expected a key time within")
t, l = replace_on("Time: 1 Pos: 0 0.5 0", "Time: 1", "Time: 3e38"); case("key_time_far", t, l, "expected a key time within")
t, l = replace_on("BoneOffset1", "BoneOffset1 1 0 0 0 0 1 0 0 0 0 1", "BoneOffset1 1e-30 0 0 0 0 1e-30 0 0 0 0 1e-30"); case("offset_scale_tiny", t, l, "bone 1: the bind pose implied by this offset matrix is not finite")

here = os.path.dirname(os.path.abspath(__file__))
for f in os.listdir(here):
    if f.endswith(".m3d"):
        os.remove(os.path.join(here, f))
with open(os.path.join(here, "EXPECTED"), "w") as ex:
    ex.write("# file<TAB>line<TAB>message fragment (written by generate.py)\n")
    for name, text, line, frag in cases:
        data = text if isinstance(text, bytes) else text.encode()
        open(os.path.join(here, name + ".m3d"), "wb").write(data)
        ex.write(f"{name}.m3d\t{line}\t{frag}\n")
print(len(cases), "cases")
