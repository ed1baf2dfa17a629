#!/usr/bin/env python3
"""Writes the malformed-glTF corpus from ../data/tiny.glb (sinew's export of tiny.m3d).

Each case breaks one thing. Its expected JSON path (or place) and message fragment come
from the change made here, not from the reader. Run in this folder: python3 generate.py
"""
import copy, json, os, struct

here = os.path.dirname(os.path.abspath(__file__))
glb = open(os.path.join(here, "..", "data", "tiny.glb"), "rb").read()
jlen = struct.unpack("<I", glb[12:16])[0]
base = json.loads(glb[20:20 + jlen])
blen = struct.unpack("<I", glb[20 + jlen:24 + jlen])[0]
bin_ = glb[28 + jlen:28 + jlen + blen]


def gltf(j, bin_name="tiny.bin"):
    j = copy.deepcopy(j)
    j["buffers"][0]["uri"] = bin_name
    return j


def make_glb(j, b):
    js = json.dumps(j).encode()
    js += b" " * (-len(js) % 4)
    b = b + b"\0" * (-len(b) % 4)
    total = 12 + 8 + len(js) + 8 + len(b)
    return struct.pack("<4sII", b"glTF", 2, total) + struct.pack("<I4s", len(js), b"JSON") + js + struct.pack("<I4s", len(b), b"BIN\0") + b


def accessor_bytes_offset(j, a):
    acc = j["accessors"][a]
    view = j["bufferViews"][acc["bufferView"]]
    return view.get("byteOffset", 0) + acc.get("byteOffset", 0)


cases = [("tiny.bin", bin_, None, None)]  # (file name, bytes, path fragment, message fragment)


def add(name, data, path, frag):
    if isinstance(data, dict):
        data = json.dumps(data, indent=1).encode()
    cases.append((name, data, path, frag))


add("empty.glb", b"", "byte 0", "found an empty file")
add("truncated_header.glb", glb[:10], "GLB", "invalid GLB")
add("truncated_json_chunk.glb", glb[:20 + jlen // 2], "GLB", "invalid GLB")
add("truncated_bin_chunk.glb", glb[:28 + jlen + blen // 2], "GLB", "invalid GLB")
bad = bytearray(glb); bad[0:4] = b"gLTF"; add("bad_magic.glb", bytes(bad), "byte 0", "magic 'glTF'")
bad = bytearray(glb); bad[4:8] = struct.pack("<I", 1); add("bad_version.glb", bytes(bad), "GLB header, byte 4", "version 1, expected 2")
bad = bytearray(glb); bad[8:12] = struct.pack("<I", len(glb) + 1000); add("length_past_end.glb", bytes(bad), "GLB header, byte 8", "declares")
bad = bytearray(glb); bad[8:12] = struct.pack("<I", 4); add("length_below_header.glb", bytes(bad), "GLB header, byte 8", "declares 4 bytes, less than its 12-byte header")
bad = bytearray(glb); bad[8:12] = struct.pack("<I", 13); add("length_13.glb", bytes(bad), "GLB header, byte 8", "declares 13 bytes, less than")
bad = bytearray(glb); bad[8:12] = struct.pack("<I", len(glb) - 4); add("length_short_of_file.glb", bytes(bad), "GLB header, byte 8", f"declares {len(glb) - 4} bytes, the file has {len(glb)}")
add("bad_json.gltf", b'{"asset": {"version": "2.0"}, "nodes": [ {"name": "a",, } ]}', "JSON line 1", "invalid JSON")
add("not_json.gltf", b"\x00\x01binary garbage\xff\xfe", "byte 0", "expected glTF JSON")

j = gltf(base); j["accessors"][1]["count"] = 1000
add("accessor_out_of_bounds.gltf", j, "/accessors/1", "do not fit in buffer view")
j = gltf(base); j["bufferViews"][3]["byteLength"] = 10 ** 6
add("buffer_view_out_of_buffer.gltf", j, "/bufferViews/3", "outside buffer 0")
j = gltf(base); j["skins"][0]["joints"] = [0]
add("joint_index_out_of_range.gltf", j, "/meshes/0/primitives/0/attributes/JOINTS_0", ">= the skin's joint count 1")
add("missing_buffer_file.gltf", gltf(base, "no_such_file.bin"), "/buffers/0/uri", "cannot read buffer file 'no_such_file.bin'")
j = gltf(base); j["nodes"][1]["children"] = [0]
add("cyclic_nodes.gltf", j, "/nodes/", "cyclic node graph")
j = gltf(base); j["nodes"][1]["children"] = [1]
add("node_own_child.gltf", j, "/nodes/1/children", "its own child")
j = gltf(base); j["nodes"].append({"name": "extra", "children": [1]})
j["scenes"][0]["nodes"].append(len(j["nodes"]) - 1)
add("node_two_parents.gltf", j, "/nodes/", "already has parent 0")
j = gltf(base); j["accessors"][1]["type"] = "VEC2"
add("position_wrong_type.gltf", j, "/accessors/1", "expected 3 components per element")
j = gltf(base); j["nodes"][0]["mesh"] = 99
add("mesh_index_invalid.gltf", j, "/nodes/0/mesh", "Index out of bounds")
j = gltf(base); j["buffers"][0]["byteLength"] = len(bin_) + 4096
add("buffer_shorter_than_declared.gltf", j, "/buffers/0/byteLength", "bytes, the data has")
j = gltf(base); j["buffers"][0]["uri"] = "data:application/octet-stream;base64,@@@not base64@@@"
add("bad_data_uri.gltf", j, "/buffers/0/uri", "base64")
j = gltf(base); j["bufferViews"][1]["byteStride"] = 4
add("stride_smaller_than_element.gltf", j, "/bufferViews/1", "byteStride 4 is smaller")
j = gltf(base); j["accessors"][1]["sparse"] = {"count": 100000, "indices": {"bufferView": 7, "componentType": 5125}, "values": {"bufferView": 1}}
add("sparse_accessor.gltf", j, "/accessors/1/sparse", "substitutions for")
j = gltf(base); j["accessors"][16]["count"] = 1
add("animation_output_count.gltf", j, "/animations/0/samplers/0", "values for")
j = gltf(base); j["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 999
add("position_accessor_missing.gltf", j, "/meshes/0/primitives/0/attributes/POSITION", "accessor 999 does not exist")
j = gltf(base); j["images"] = [{"name": "nothing"}]
add("image_without_source.gltf", j, "/images/0", "expected a uri or a bufferView")
j = gltf(base); j["images"] = [{"bufferView": 0}]
add("image_view_without_mime.gltf", j, "/images/0/mimeType", "required")
j = gltf(base); j["animations"][0]["channels"][1]["target"]["path"] = "colour"
add("animation_bad_path.gltf", j, "/animations/0/channels/1/target/path", "expected translation")
j = gltf(base); j["animations"][0]["samplers"][2]["interpolation"] = "SMOOTH"
add("animation_bad_interpolation.gltf", j, "/animations/0/samplers/2/interpolation", "LINEAR, STEP or CUBICSPLINE")
j = gltf(base); j["animations"][0]["channels"][0]["target"]["node"] = 77
add("animation_bad_node.gltf", j, "/animations/0/channels/0/target/node", "node 77 does not exist")
j = gltf(base); del j["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
add("missing_position.gltf", j, "/meshes/0/primitives/0", "POSITION")

# Binary changes: each case gets its own .bin next to its .gltf.
def with_bin(name, edit, path, frag):
    b = bytearray(bin_)
    edit(b)
    bname = name.replace(".gltf", ".bin")
    cases.append((bname, bytes(b), None, None))
    add(name, gltf(base, bname), path, frag)

t0 = accessor_bytes_offset(base, 15)
with_bin("nan_key_time.gltf", lambda b: b.__setitem__(slice(t0, t0 + 4), struct.pack("<f", float("nan"))), "/accessors/15", "not finite")
with_bin("key_times_not_increasing.gltf", lambda b: b.__setitem__(slice(t0 + 4, t0 + 8), struct.pack("<f", -1.0)), "/animations/0/samplers/0/input", "is not after")
i0 = accessor_bytes_offset(base, 7)
with_bin("index_out_of_range.gltf", lambda b: b.__setitem__(slice(i0, i0 + 4), struct.pack("<I", 4000)), "/accessors/7", "index 4000 >= vertex count")
p0 = accessor_bytes_offset(base, 1)
with_bin("nan_position.gltf", lambda b: b.__setitem__(slice(p0, p0 + 4), struct.pack("<f", float("inf"))), "/accessors/1", "not finite")

j = copy.deepcopy(base); j["accessors"][7]["count"] = 3 * 10 ** 9
add("huge_count.glb", make_glb(j, bin_), "/accessors/7", "3000000000 elements")
j = gltf(base); j["accessors"][1]["byteOffset"] = 2 ** 64 - 8
add("huge_byte_offset.gltf", j, "/accessors/1", "from offset 18446744073709551608 do not fit")
j = gltf(base)
j["accessors"].append({"bufferView": j["accessors"][1]["bufferView"], "componentType": 5126, "count": 1000000, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 0]})
j["meshes"].append({"primitives": [{"attributes": {"POSITION": len(j["accessors"]) - 1}}]})
first = len(j["nodes"])
j["nodes"] += [{"mesh": len(j["meshes"]) - 1} for _ in range(34)]
j["scenes"][0]["nodes"] += list(range(first, first + 34))
add("one_mesh_many_nodes.gltf", j, f"/nodes/{first + 33}/mesh", "more than the 33554432 one model may have")
j = gltf(base); j["asset"]["version"] = "1.0"
add("asset_version_1.gltf", j, "/asset/version", "expected glTF version 2.x, found '1.0'")
# References outside the model's folder are refused, never read (nor embedded on export).
j = gltf(base, "/etc/passwd")
add("buffer_uri_absolute.gltf", j, "/buffers/0/uri", "'/etc/passwd' is an absolute path")
j = gltf(base, "../../secret.bin")
add("buffer_uri_escapes.gltf", j, "/buffers/0/uri", "'../../secret.bin' leads out of the model's folder")
j = gltf(base, "sub/%2E%2E/%2E%2E/tiny.bin")
add("buffer_uri_escapes_encoded.gltf", j, "/buffers/0/uri", "leads out of the model's folder")
w0 = base["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"]
w_at = accessor_bytes_offset(base, w0)
with_bin("negative_weight.gltf", lambda b: b.__setitem__(slice(w_at, w_at + 4), struct.pack("<f", -0.5)), f"/meshes/0/primitives/0/attributes/WEIGHTS_0", "vertex 0: expected weights >= 0")
with_bin("weights_sum_overflows.gltf", lambda b: b.__setitem__(slice(w_at, w_at + 8), struct.pack("<ff", 3e38, 3e38)), f"/meshes/0/primitives/0/attributes/WEIGHTS_0", "with a finite sum")

# Morph targets: an offset count that differs from the vertices', a weight channel whose
# values do not fit its keys and the mesh's targets, more targets than supported.
mesh_node = next(i for i, n in enumerate(base["nodes"]) if "mesh" in n)
j = gltf(base)
j["meshes"][0]["primitives"][0]["targets"] = [{"POSITION": 16}]
j["meshes"][0]["primitives"][1]["targets"] = [{"POSITION": 8}]
add("morph_target_count.gltf", j, "/meshes/0/primitives/0/targets/0/POSITION", "2 elements, POSITION has 3")
j = gltf(base)
for p_ in j["meshes"][0]["primitives"]:
    p_["targets"] = [{"POSITION": 1}, {"POSITION": 8}]
j["animations"][0]["samplers"].append({"input": 15, "output": 17, "interpolation": "LINEAR"})
j["animations"][0]["channels"].append({"sampler": len(j["animations"][0]["samplers"]) - 1, "target": {"node": mesh_node, "path": "weights"}})
add("morph_weight_count.gltf", j, f"/animations/0/samplers/{len(j['animations'][0]['samplers']) - 1}/output", "with 2 morph targets (expected 4)")
j = gltf(base)
for p_ in j["meshes"][0]["primitives"]:
    p_["targets"] = [{"POSITION": 1}] * 65
add("too_many_morph_targets.gltf", j, "/meshes/0/primitives/0/targets", "65 morph targets, more than the 64")

for f in os.listdir(here):
    if f.endswith((".gltf", ".glb", ".bin")):
        os.remove(os.path.join(here, f))
with open(os.path.join(here, "EXPECTED"), "w") as ex:
    ex.write("# file<TAB>path fragment<TAB>message fragment (written by generate.py)\n")
    for name, data, path, frag in cases:
        open(os.path.join(here, name), "wb").write(data)
        if path is not None:
            ex.write(f"{name}\t{path}\t{frag}\n")
print(sum(1 for c in cases if c[2] is not None), "cases")
