#!/usr/bin/env python3
"""Writes the malformed-FBX corpus beside this script and its EXPECTED table.

Each file is a small hand-made FBX (ASCII, or a binary header) broken in one way; EXPECTED
gives the message fragment its error must carry (ufbx's own error text: the file is refused
as a whole, so the place is '-'). valid.fbx, the base the others change, must load.
"""
import os

HERE = os.path.dirname(os.path.abspath(__file__))

VALID = """; FBX 7.4.0 project file
FBXHeaderExtension:  {
\tFBXHeaderVersion: 1003
\tFBXVersion: 7400
}
Objects:  {
\tModel: 1, "Model::Tri", "Mesh" {
\t\tVersion: 232
\t}
\tGeometry: 2, "Geometry::Tri", "Mesh" {
\t\tVertices: *9 {
\t\t\ta: 0,0,0,1,0,0,0,1,0
\t\t}
\t\tPolygonVertexIndex: *3 {
\t\t\ta: 0,1,-3
\t\t}
\t}
}
Connections:  {
\tC: "OO",1,0
\tC: "OO",2,1
}
"""

BINARY_MAGIC = b"Kaydara FBX Binary  \x00\x1a\x00"

CASES = [
    ("empty.fbx", b"", "-", "Empty file"),
    ("not_fbx.fbx", b"hello, this is not an FBX file\n" * 3, "-", "Unrecognized file format"),
    ("binary_header_only.fbx", BINARY_MAGIC, "-", "Unsupported version"),
    (
        "binary_truncated.fbx",
        BINARY_MAGIC + (7400).to_bytes(4, "little") + b"\xff" * 64,
        f"byte {len(BINARY_MAGIC) + 4 + 64}",
        "Truncated file",
    ),
    (
        "index_past_the_vertices.fbx",
        VALID.replace("a: 0,1,-3", "a: 0,1,-8").encode(),
        "RootNode/Tri",
        "geometry (polygon indices or layers) is broken",
    ),
    (
        "negative_index.fbx",
        VALID.replace("a: 0,1,-3", "a: 0,-5,2,-3").replace("*3 {", "*4 {", 1).encode(),
        "RootNode/Tri",
        "geometry (polygon indices or layers) is broken",
    ),
]


def main():
    with open(os.path.join(HERE, "valid.fbx"), "w") as f:
        f.write(VALID)
    rows = ["# file<TAB>place<TAB>message fragment (written by generate.py)"]
    for name, data, place, fragment in CASES:
        with open(os.path.join(HERE, name), "wb") as f:
            f.write(data)
        rows.append(f"{name}\t{place}\t{fragment}")
    with open(os.path.join(HERE, "EXPECTED"), "w") as f:
        f.write("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
