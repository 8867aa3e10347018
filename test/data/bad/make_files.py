#!/usr/bin/env python3
"""Writes the small static files of the bad-input corpus: test/data/bad/pcd (8 x 6 clouds),
test/data/bad/img (images) and test/data/bad/datasets (one dataset file per static case).

Run from anywhere: python3 test/data/bad/make_files.py. The output is deterministic (no
randomness, no time stamps); the files are stored in the repository, this script only documents
how they were made. Standard library only (no numpy, no PCL): binary_compressed data is written as
LZF literal runs, which every LZF decoder (PCL's included) reads.
"""
import math
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
PCD = os.path.join(HERE, "pcd")
IMG = os.path.join(HERE, "img")
DATASETS = os.path.join(HERE, "datasets")
W, H = 8, 6  # every cloud is an 8 x 6 organized grid


def grid(nan=False, inf_at=()):
    """x y z intensity of the 8 x 6 grid: a flat patch 400 mm away, intensity a ramp."""
    pts = []
    for v in range(H):
        for u in range(W):
            x, y, z = (u - 4) * 2.0, (v - 3) * 2.0, 400.0 + 0.1 * u
            if nan:
                x = y = z = float("nan")
            if (u, v) in inf_at:
                z = float("inf")
            pts.append((x, y, z, float(u + W * v)))
    return pts


def header(fields, sizes, types, counts, width, height, points, data):
    return (
        "# .PCD v0.7 - Point Cloud Data file format\n"
        "VERSION 0.7\n"
        f"FIELDS {fields}\nSIZE {sizes}\nTYPE {types}\nCOUNT {counts}\n"
        f"WIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {points}\nDATA {data}\n"
    ).encode()


XYZI = ("x y z intensity", "4 4 4 4", "F F F F", "1 1 1 1")


def ascii_body(pts):
    def f(a):
        return "nan" if math.isnan(a) else ("inf" if math.isinf(a) else f"{a:g}")
    return "".join(" ".join(f(a) for a in p) + "\n" for p in pts).encode()


def binary_body(pts, width=4):
    return b"".join(struct.pack("<" + "f" * width, *p[:width]) for p in pts)


def lzf_literal(raw):
    out = bytearray()
    for i in range(0, len(raw), 32):
        chunk = raw[i:i + 32]
        out.append(len(chunk) - 1)  # control byte < 32: a literal run of (byte + 1) bytes
        out += chunk
    return bytes(out)


def compressed_body(pts):
    # binary_compressed stores the fields one after another (all x, then all y, ...), LZF packed.
    raw = b"".join(struct.pack("<" + "f" * len(pts), *[p[k] for p in pts]) for k in range(4))
    packed = lzf_literal(raw)
    return struct.pack("<II", len(packed), len(raw)) + packed


def write(name, data, folder=PCD):
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data)


def png(name, width, height, bits, value):
    """A flat grey PNG (8 or 16 bit), written with zlib only."""
    sample = struct.pack(">H", value) if bits == 16 else bytes([value])
    rows = b"".join(b"\x00" + sample * width for _ in range(height))

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", width, height, bits, 0, 0, 0, 0)
    data = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(rows, 9)) + chunk(b"IEND", b"")
    write(name, data, IMG)


def ply_header(fmt, n, props, grid_lines=True, extra=""):
    """A PLY header of n vertices (props: the vertex property lines), 8 x 6 obj_info lines."""
    text = f"ply\nformat {fmt} 1.0\ncomment bad-input corpus\n"
    if grid_lines:
        text += f"obj_info num_cols {W}\nobj_info num_rows {H}\n"
    return (text + f"element vertex {n}\n" + props + extra + "end_header\n").encode()


PLY_XYZI = "property float x\nproperty float y\nproperty float z\nproperty uchar intensity\n"


def ply_body(pts):
    return b"".join(struct.pack("<fffB", p[0], p[1], p[2], int(p[3]) % 256) for p in pts)


def plys(good):
    """Organized PLY captures (docs/dataset-format.md, "Other capture formats"): one good, the rest broken."""
    n = W * H
    body = ply_body(good)
    write("good_binary.ply", ply_header("binary_little_endian", n, PLY_XYZI,
                                        extra="element face 0\nproperty list uchar int vertex_indices\n") + body)
    write("ply_count.ply", ply_header("binary_little_endian", 40, PLY_XYZI) + body[: 40 * 13])
    write("ply_no_grid.ply", ply_header("binary_little_endian", n, PLY_XYZI, grid_lines=False) + body)
    write("ply_no_z.ply", ply_header("binary_little_endian", n, PLY_XYZI.replace("property float z\n", "")) +
          b"".join(struct.pack("<ffB", p[0], p[1], int(p[3])) for p in good))
    write("ply_type.ply", ply_header("binary_little_endian", n, PLY_XYZI.replace("uchar intensity", "half intensity")) + body)
    write("ply_list.ply", ply_header("binary_little_endian", n, PLY_XYZI + "property list uchar int neighbours\n") + body)
    write("ply_truncated.ply", ply_header("binary_little_endian", n, PLY_XYZI) + body[: len(body) // 2])
    write("ply_gigabytes.ply", ply_header("binary_big_endian", 120000000000, PLY_XYZI) + body)


def main():
    os.makedirs(PCD, exist_ok=True)
    os.makedirs(IMG, exist_ok=True)
    n = W * H
    good = grid()
    # Good captures (the other captures of every file case's dataset).
    write("good_ascii.pcd", header(*XYZI, W, H, n, "ascii") + ascii_body(good))
    write("good_binary.pcd", header(*XYZI, W, H, n, "binary") + binary_body(good))
    write("good_compressed.pcd", header(*XYZI, W, H, n, "binary_compressed") + compressed_body(good))
    write("xyz_only.pcd", header("x y z", "4 4 4", "F F F", "1 1 1", W, H, n, "binary") + binary_body(good, 3))
    # Broken ones.
    write("empty.pcd", b"")
    write("not_a_pcd.pcd", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x00\x00\x08\x00\x00\x00\x06")
    write("text.pcd", b"hello world\nthis is not a point cloud\n")
    body = binary_body(good)
    write("truncated_binary.pcd", header(*XYZI, W, H, n, "binary") + body[: len(body) // 2])
    cbody = compressed_body(good)
    write("truncated_compressed.pcd", header(*XYZI, W, H, n, "binary_compressed") + cbody[:-40])
    write("size_count.pcd", header("x y z intensity", "4 4 4", "F F F F", "1 1 1 1", W, H, n, "binary") + body)
    write("type_unknown.pcd", header("x y z intensity", "4 4 4 4", "F F F Q", "1 1 1 1", W, H, n, "binary") + body)
    write("count_count.pcd", header("x y z intensity", "4 4 4 4", "F F F F", "1 1 1", W, H, n, "binary") + body)
    write("size_float3.pcd", header("x y z intensity", "4 4 4 3", "F F F F", "1 1 1 1", W, H, n, "binary") + body)
    write("points_mismatch.pcd", header(*XYZI, W, H, 40, "binary") + body)
    write("gigabytes.pcd", header(*XYZI, 400000, 300000, 120000000000, "binary") + body)
    write("gigabytes_compressed.pcd",
          header(*XYZI, 400000, 300000, 120000000000, "binary_compressed") + cbody)
    write("height1.pcd", header(*XYZI, n, 1, n, "binary") + body)
    write("all_nan.pcd", header(*XYZI, W, H, n, "binary") + binary_body(grid(nan=True)))
    write("infinities.pcd", header(*XYZI, W, H, n, "ascii") + ascii_body(grid(inf_at=((2, 2), (5, 3)))))
    # Images for the xyz-only cloud.
    png("grey8.png", W, H, 8, 120)
    png("grey16.png", W, H, 16, 40000)
    png("small.png", 5, 4, 8, 120)
    # Depth maps (z = 400 mm): 16-bit in 0.1 mm, and one of the wrong size.
    png("depth16.png", W, H, 16, 4000)
    png("depth16_small.png", 5, 4, 16, 4000)
    plys(good)
    write("junk.png", b"this is not an image\n", IMG)
    datasets()


BOARD = "board:\n  pattern: chessboard\n  rows: 7\n  cols: 9\n  spacing: 15.0\n"
CONTACTS = ("contacts:\n  - marker: [0, 0]\n    base: [300.0, 400.0, 4.0]\n"
            "  - marker: [6, 8]\n    base: [420.0, 490.0, 4.0]\n")


def capture(cid, cloud, robot, image=None, depth=None):
    text = f"  - id: {cid}\n"
    if cloud:
        text += f"    cloud: ../pcd/{cloud}\n"
    if depth:
        text += f"    depth: ../img/{depth}\n"
    if image:
        text += f"    image: ../img/{image}\n"
    return text + f"    robot: [{robot}]\n"


def dataset(name, x_cloud="good_binary.pcd", x_image=None, board=BOARD, captures=None, contacts=CONTACTS,
            head="format: gantrycal-dataset/1\nunits: mm\nsensor:\n  cloud_units: mm\n"):
    """A dataset of three 8 x 6 captures; capture 'x' is the one under test."""
    if captures is None:
        captures = (capture("origin", "good_ascii.pcd", "270.0, 370.0, 347.0") +
                    capture("x", x_cloud, "330.0, 370.0, 347.0", x_image) +
                    capture("y", "good_compressed.pcd", "270.0, 430.0, 347.0"))
    with open(os.path.join(DATASETS, name + ".yaml"), "w") as f:
        f.write(head + board + "captures:\n" + captures + contacts)


def datasets():
    os.makedirs(DATASETS, exist_ok=True)
    dataset("good")
    # File cases: capture 'x' is the broken file.
    for name in ["empty", "not_a_pcd", "text", "truncated_binary", "truncated_compressed", "size_count",
                 "type_unknown", "count_count", "size_float3", "points_mismatch", "gigabytes",
                 "gigabytes_compressed", "height1", "all_nan", "infinities", "xyz_only"]:
        dataset("file_" + name, name + ".pcd")
    dataset("file_missing", "does_not_exist.pcd")
    dataset("image_wrong_size", "xyz_only.pcd", "small.png")
    dataset("image_16bit", "xyz_only.pcd", "grey16.png")
    dataset("image_unreadable", "xyz_only.pcd", "junk.png")
    dataset("image_missing", "xyz_only.pcd", "does_not_exist.png")
    # dataset.yaml cases.
    dataset("yaml_syntax_error", board="board:\n  pattern: chessboard\n  rows: [7, 9\n  cols: 9\n  spacing: 15.0\n")
    dataset("unknown_key", head="format: gantrycal-dataset/1\nunit: mm\n")
    dataset("wrong_type", board=BOARD.replace("rows: 7", "rows: seven"))
    dataset("key_twice", board=BOARD.replace("spacing: 15.0", "spacing: 15.0\n  spacing: 20.0"))
    dataset("spacing_absurd", board=BOARD.replace("spacing: 15.0", "spacing: 1.5e301"))
    dataset("spacing_tiny", board=BOARD.replace("spacing: 15.0", "spacing: 1.5e-301"))
    dataset("duplicate_ids", captures=(capture("origin", "good_ascii.pcd", "270.0, 370.0, 347.0") +
                                       capture("x", "good_binary.pcd", "330.0, 370.0, 347.0") +
                                       capture("x", "good_compressed.pcd", "270.0, 430.0, 347.0")))
    dataset("marker_outside_grid", contacts=CONTACTS.replace("[6, 8]", "[7, 0]"))
    dataset("two_captures", captures=(capture("origin", "good_ascii.pcd", "270.0, 370.0, 347.0") +
                                      capture("x", "good_binary.pcd", "330.0, 370.0, 347.0")))
    # Other capture formats (issue 13): PLY clouds and depth maps with intrinsics.
    for name in ["count", "no_grid", "no_z", "type", "list", "truncated", "gigabytes"]:
        dataset("ply_" + name, "ply_" + name + ".ply")
    dataset("ply_good", "good_binary.ply")
    depth_head = ("format: gantrycal-dataset/1\nunits: mm\nsensor:\n  depth_units: 0.1\n"
                  "  intrinsics: {fx: 10.0, fy: 10.0, cx: 3.5, cy: 2.5}\n")

    def depth_dataset(name, head=depth_head, cloud=None, depth="depth16.png", image="grey8.png"):
        dataset(name, head=head, captures=(capture("origin", "good_ascii.pcd", "270.0, 370.0, 347.0") +
                                           capture("x", cloud, "330.0, 370.0, 347.0", image, depth) +
                                           capture("y", "good_compressed.pcd", "270.0, 430.0, 347.0")))
    depth_dataset("depth_good")
    depth_dataset("depth_and_cloud", cloud="good_binary.pcd")
    depth_dataset("depth_no_image", image=None)
    depth_dataset("depth_no_intrinsics", head=depth_head.split("  intrinsics")[0])
    depth_dataset("depth_no_units", head=depth_head.replace("  depth_units: 0.1\n", ""))
    depth_dataset("depth_units_unknown", head=depth_head.replace("depth_units: 0.1", "depth_units: cm"))
    depth_dataset("depth_kind_unknown", head=depth_head.replace("  intrinsics", "  depth_kind: radial\n  intrinsics"))
    depth_dataset("depth_fx_zero", head=depth_head.replace("fx: 10.0", "fx: 0"))
    depth_dataset("depth_distortion_4", head=depth_head.replace("cy: 2.5}", "cy: 2.5, distortion: [0, 0, 0, 0]}"))
    depth_dataset("depth_intrinsics_key", head=depth_head.replace("cy: 2.5}", "cy: 2.5, k1: 0.1}"))
    # Absurd values (issue 26): a typo's exponent is refused with the line, not read as a depth map
    # without a usable pixel.
    depth_dataset("depth_fy_absurd", head=depth_head.replace("fy: 10.0", "fy: 1e300"))
    depth_dataset("depth_cy_absurd", head=depth_head.replace("cy: 2.5", "cy: -2.5e12"))
    depth_dataset("depth_distortion_absurd", head=depth_head.replace("cy: 2.5}", "cy: 2.5, distortion: [0, 0, 0, 0, 1e300]}"))
    depth_dataset("depth_units_absurd", head=depth_head.replace("depth_units: 0.1", "depth_units: 1e300"))
    depth_dataset("depth_units_tiny", head=depth_head.replace("depth_units: 0.1", "depth_units: 1e-300"))
    depth_dataset("depth_image_size", image="small.png")
    depth_dataset("depth_8bit", depth="grey8.png")
    depth_dataset("depth_small", depth="depth16_small.png")
    dataset("contacts_in_metres", contacts=("contacts:\n  - marker: [0, 0]\n    base: [0.3, 0.4, 0.004]\n"
                                            "  - marker: [6, 8]\n    base: [0.42, 0.49, 0.004]\n"))


if __name__ == "__main__":
    main()
