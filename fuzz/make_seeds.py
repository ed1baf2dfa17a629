#!/usr/bin/env python3
"""Writes the generated fuzz seeds (git-ignored, under fuzz/seeds_gen/): a large valid file of
each format, so that -max_len does not hide size-driven bugs, besides the small committed
seeds in fuzz/seeds/. Run from the repository root after `cargo build` (or --release):
python3 fuzz/make_seeds.py"""
import os, struct, subprocess, zlib

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
out = os.path.join(root, "fuzz", "seeds_gen")
models, textures = os.path.join(out, "models"), os.path.join(out, "textures")
os.makedirs(models, exist_ok=True)
os.makedirs(textures, exist_ok=True)
sinew = os.path.join(root, "target", "release", "sinew")
if not os.path.exists(sinew):
    sinew = os.path.join(root, "target", "debug", "sinew")
for name in ["demo.m3d", "demo.glb"]:
    path = os.path.join(models, name)
    if os.path.exists(path):
        os.remove(path)
    subprocess.run([sinew, "convert", path], check=True)


def png(w, h):
    raw = b"".join(b"\0" + bytes((x * 7 + y * 3) % 256 for x in range(w * 4)) for y in range(h))
    chunk = lambda t, d: struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0)) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")


def dds(w, h, fourcc, data, mips=1):
    # DDS_HEADER: size, flags (caps|height|width|pixelformat|mipcount|linearsize), ...
    flags = 0x1 | 0x2 | 0x4 | 0x1000 | 0x20000 | 0x80000
    pf = struct.pack("<II4sIIIII", 32, 0x4, fourcc, 0, 0, 0, 0, 0)
    hdr = struct.pack("<IIIIIII", 124, flags, h, w, len(data), 0, mips) + b"\0" * 44 + pf + struct.pack("<IIIII", 0x1000, 0, 0, 0, 0)
    return b"DDS " + hdr + data


open(os.path.join(textures, "large.png"), "wb").write(png(512, 512))
open(os.path.join(textures, "small.png"), "wb").write(png(8, 8))
bc1 = bytes(range(256)) * (64 * 64 * 8 // 256)
open(os.path.join(textures, "large_bc1.dds"), "wb").write(dds(256, 256, b"DXT1", bc1))
bc3 = bytes(range(256)) * (16 * 16 * 16 // 256)
open(os.path.join(textures, "bc3.dds"), "wb").write(dds(64, 64, b"DXT5", bc3))
print("seeds in", out, sorted(os.listdir(models)), sorted(os.listdir(textures)))
