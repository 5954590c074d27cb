#!/usr/bin/env python3
"""Writes the seed corpora of test/fuzz (test/fuzz/corpus/<target>/seed_*): small valid inputs of each reader, made
here (no data of ../shared), so that the fuzzers start from files and messages the readers accept. Standard library
only. Run from anywhere: python3 scripts/make_fuzz_seeds.py"""
import os
import struct
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CORPUS = os.path.join(ROOT, "test", "fuzz", "corpus")


def put(target, name, data):
    d = os.path.join(CORPUS, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def pack_files(files):
    """fuzz_input.h's unpackFiles: [u8 name length][name][u32 size][bytes] per file."""
    out = b""
    for name, data in files:
        data = data if isinstance(data, bytes) else data.encode()
        out += struct.pack("<B", len(name)) + name.encode() + struct.pack("<I", len(data)) + data
    return out


def png16(width, height, values):
    """A 16-bit greyscale PNG of values (row-major)."""
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)
    rows = b"".join(b"\0" + struct.pack(">%dH" % width, *values[v * width:(v + 1) * width]) for v in range(height))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 16, 0, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


def fnv1a64(data):
    # map_store.cpp's offset basis, 1469598103934665603 (FNV-1a's is 14695981039346656037: one digit fewer there;
    # kept, as the maps already saved carry it).
    h = 1469598103934665603
    for b in data:
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return "%016x" % h


CAMERA_INFO = """header:
  frame_id: camera_optical_frame
width: 16
height: 12
distortion_model: plumb_bob
D: [0.0, 0.0, 0.0, 0.0, 0.0]
K: [20.0, 0.0, 7.5, 0.0, 20.0, 5.5, 0.0, 0.0, 1.0]
R: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
P: [20.0, 0.0, 7.5, 0.0, 0.0, 20.0, 5.5, 0.0, 0.0, 0.0, 1.0, 0.0]
"""


def scene_folder_files():
    """A 16 x 12 view of a 0.6 m box face at 2 m filling the middle of the image, as cloud.pcd (ascii) and as
    depth.png, with labels.png, instances.yaml and camera_info.yaml."""
    w, h, f, cx, cy = 16, 12, 20.0, 7.5, 5.5
    lines, depth, labels = [], [], []
    for v in range(h):
        for u in range(w):
            inside = 3 <= u < 13 and 2 <= v < 10
            z = 2.0 if inside else 3.0
            lines.append("%.4f %.4f %.4f %d" % ((u - cx) * z / f, (v - cy) * z / f, z, 0x808080))
            depth.append(int(z * 1000))
            labels.append(1 if inside else 0)
    pcd = ("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
           "WIDTH %d\nHEIGHT %d\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\nDATA ascii\n" % (w, h, w * h)) + "\n".join(lines)
    instances = "- id: 1\n  class: cabinet_small\n  score: 1.0\n"
    common = [("labels.png", png16(w, h, labels)), ("instances.yaml", instances), ("camera_info.yaml", CAMERA_INFO)]
    return [("cloud.pcd", pcd)] + common, [("depth.png", png16(w, h, depth))] + common, (w, h, f, cx, cy, labels)


def map_files():
    tree = b"# Octomap OcTree binary file\nid OcTree\nsize 0\nres 0.05\ndata\n"
    yaml = """format: substation_perception/enclosure_map
version: 1
map_frame: map
resolution: 0.05
octree_file: m.1.bt
octree_bytes: %d
octree_fnv1a64: "%s"
next_id: 2
enclosures:
  - id: 1
    class: cabinet_small
    dimensions: [0.6, 0.4, 0.8]
    position: [1.0, 2.0, 0.4]
    orientation_xyzw: [0.0, 0.0, 0.0, 1.0]
    covariance: [%s]
    times_seen: 5
    first_seen: 1.0
    last_seen: 2.0
    confirmed: true
    face_counts: {"+x": 3, "-y": 2}
""" % (len(tree), fnv1a64(tree), ", ".join("0.0001" if i % 7 == 0 else "0.0" for i in range(36)))
    return [("m.yaml", yaml), ("m.1.bt", tree)], tree


def message(w, h, f, cx, cy, labels, encoding=0, fields="xyz"):
    """fuzz_messages.cpp's layout: an organized x y z float32 cloud and a mono16 label image, one detection."""
    names = {"x": 0, "y": 1, "z": 2}
    pts = b""
    for v in range(h):
        for u in range(w):
            z = 2.0 if labels[v * w + u] else 3.0
            pts += struct.pack("<fff", (u - cx) * z / f, (v - cy) * z / f, z)
    out = struct.pack("<HHBIBB", w, h, 12, 12 * w, 0, len(fields))
    for k, name in enumerate(fields):
        out += struct.pack("<BBBB", names[name], 4 * k, 7, 1)  # FLOAT32 = 7
    out += struct.pack("<HHBI", w, h, encoding, 2 * w)
    out += struct.pack("<B", 1) + struct.pack("<HBIIII", 1, 1, 0, 0, w, h)
    out += struct.pack("<I", len(pts)) + pts
    out += struct.pack("<%dH" % (w * h), *labels)
    return out


def depth_view(w, h, f, cx, cy, labels, encoding=0):
    """fuzz_depth_view.cpp's layout: a 16UC1 (millimetres) or 32FC1 (metres) depth image and its camera_info."""
    z = [2.0 if labels[k] else 3.0 for k in range(w * h)]
    if encoding == 0:
        data, step = struct.pack("<%dH" % (w * h), *[int(round(1000 * v)) for v in z]), 2 * w
    else:
        data, step = struct.pack("<%df" % (w * h), *z), 4 * w
    out = struct.pack("<HHBIB", w, h, encoding, step, 0)
    out += struct.pack("<HHffff", w, h, f, cx, f, cy)
    return out + data


def main():
    with open(os.path.join(ROOT, "config", "catalog.yaml")) as f:
        put("fuzz_catalog", "seed_catalog.yaml", f.read())
    put("fuzz_catalog", "seed_small.yaml", "classes:\n  box: {dimensions: [0.5, 0.4, 0.3]}\n")
    with open(os.path.join(ROOT, "config", "scenes", "single_box.yaml")) as f:
        put("fuzz_scene_yaml", "seed_single_box.yaml", f.read())
    with open(os.path.join(ROOT, "config", "scenes", "substation_bay.yaml")) as f:
        put("fuzz_scene_yaml", "seed_substation_bay.yaml", f.read())
    put("fuzz_camera_info", "seed_camera_info.yaml", CAMERA_INFO)
    pcd_scene, png_scene, (w, h, f, cx, cy, labels) = scene_folder_files()
    put("fuzz_scene_folder", "seed_pcd", pack_files(pcd_scene))
    put("fuzz_scene_folder", "seed_depth_png", pack_files(png_scene))
    files, tree = map_files()
    put("fuzz_map_files", "seed_map", pack_files(files))
    put("fuzz_map_files", "seed_octree", b"\xb7" + tree)
    put("fuzz_messages", "seed_cloud_labels", message(w, h, f, cx, cy, labels))
    put("fuzz_messages", "seed_16uc1", message(w, h, f, cx, cy, labels, encoding=1))
    put("fuzz_depth_view", "seed_16uc1", depth_view(w, h, f, cx, cy, labels))
    put("fuzz_depth_view", "seed_32fc1", depth_view(w, h, f, cx, cy, labels, encoding=2))


if __name__ == "__main__":
    main()
