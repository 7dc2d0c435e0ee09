#!/usr/bin/env python3
"""Writes the committed seed corpora of the mesh fuzz targets (tests/fuzz/corpus/fuzz_mesh_*).

Two kinds of seeds: small hand-made files exercising each reader's syntax (every PLY encoding,
OFF variants, ascii and binary STL, bobj with and without normals), and crops of real frames
from ../shared/data (the first 48 triangles of a splash-flip-32 frame and of an ocean frame,
re-indexed) written in every format, so the fuzzer starts from what simulators write.
Run once when the readers gain syntax; the output is committed (a few KB per target).
Usage: tests/fuzz/make_seeds.py [SHARED_DATA]   (default: ../shared/data beside the checkout)
"""
import gzip
import os
import struct
import sys

here = os.path.dirname(os.path.abspath(__file__))
shared = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", "..", "..", "shared", "data")
corpus = os.path.join(here, "corpus")


def write(target, name, data):
    d = os.path.join(corpus, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def read_bobj(path):
    b = gzip.open(path).read()
    o = 0
    (nv,) = struct.unpack_from("<i", b, o); o += 4
    pos = [struct.unpack_from("<3f", b, o + 12 * i) for i in range(nv)]; o += 12 * nv
    (nn,) = struct.unpack_from("<i", b, o); o += 4 + 12 * nn
    (nt,) = struct.unpack_from("<i", b, o); o += 4
    tris = [struct.unpack_from("<3i", b, o + 12 * i) for i in range(nt)]
    return pos, tris


def read_ocean_ply(path):
    """The ocean frames: binary little endian, float x y z, uchar/int list faces (quads)."""
    b = open(path, "rb").read()
    end = b.index(b"end_header\n") + len(b"end_header\n")
    header = b[:end].decode().split("\n")
    nv = int(next(l for l in header if l.startswith("element vertex")).split()[2])
    props = [l.split()[2] for l in header if l.startswith("property float")]
    assert props[:3] == ["x", "y", "z"], props
    stride = 4 * len(props)
    pos = [struct.unpack_from("<3f", b, end + stride * i) for i in range(nv)]
    o = end + stride * nv
    faces = []
    for _ in range(64):
        n = b[o]; o += 1
        idx = struct.unpack_from("<%di" % n, b, o); o += 4 * n
        for k in range(1, n - 1):
            faces.append((idx[0], idx[k], idx[k + 1]))
    return pos, faces


def crop(pos, tris, count=48):
    tris = tris[:count]
    remap = {}
    for t in tris:
        for v in t:
            remap.setdefault(v, len(remap))
    p = [None] * len(remap)
    for old, new in remap.items():
        p[new] = pos[old]
    return p, [tuple(remap[v] for v in t) for t in tris]


def obj(p, t):
    return "".join("v %.9g %.9g %.9g\n" % v for v in p) + "".join("f %d %d %d\n" % (a + 1, b + 1, c + 1) for a, b, c in t)


def ply(p, t, fmt):
    head = "ply\nformat %s 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n" \
           "element face %d\nproperty list uchar int vertex_indices\nend_header\n" % (fmt, len(p), len(t))
    if fmt == "ascii":
        return (head + "".join("%.9g %.9g %.9g\n" % v for v in p) + "".join("3 %d %d %d\n" % f for f in t)).encode()
    e = "<" if fmt == "binary_little_endian" else ">"
    return head.encode() + b"".join(struct.pack(e + "3f", *v) for v in p) + b"".join(struct.pack(e + "B3i", 3, *f) for f in t)


def off(p, t):
    return "OFF\n%d %d 0\n" % (len(p), len(t)) + "".join("%.9g %.9g %.9g\n" % v for v in p) + "".join("3 %d %d %d\n" % f for f in t)


def stl_ascii(p, t):
    s = "solid crop\n"
    for f in t:
        s += "facet normal 0 0 1\nouter loop\n" + "".join("vertex %.9g %.9g %.9g\n" % p[i] for i in f) + "endloop\nendfacet\n"
    return s + "endsolid crop\n"


def stl_binary(p, t):
    return b"\0" * 80 + struct.pack("<I", len(t)) + b"".join(
        struct.pack("<3f", 0, 0, 1) + b"".join(struct.pack("<3f", *p[i]) for i in f) + b"\0\0" for f in t)


def bobj(p, t, normals=True, compress=True):
    b = struct.pack("<i", len(p)) + b"".join(struct.pack("<3f", *v) for v in p)
    b += struct.pack("<i", len(p) if normals else 0) + (b"".join(struct.pack("<3f", 0, 0, 1) for _ in p) if normals else b"")
    b += struct.pack("<i", len(t)) + b"".join(struct.pack("<3i", *f) for f in t)
    return gzip.compress(b, mtime=0) if compress else b


def all_formats(stem, p, t):
    write("fuzz_mesh_obj", stem + ".obj", obj(p, t))
    for fmt in ("ascii", "binary_little_endian", "binary_big_endian"):
        write("fuzz_mesh_ply", "%s-%s.ply" % (stem, fmt), ply(p, t, fmt))
    write("fuzz_mesh_off", stem + ".off", off(p, t))
    write("fuzz_mesh_stl", stem + "-ascii.stl", stl_ascii(p, t))
    write("fuzz_mesh_stl", stem + "-binary.stl", stl_binary(p, t))
    write("fuzz_mesh_bobj", stem + ".bobj.gz", bobj(p, t))
    # The stream alone: fuzz_mesh_bobj also reads each input gzip-compressed.
    write("fuzz_mesh_bobj", stem + ".bobj", bobj(p, t, compress=False))


# Hand-made syntax seeds.
for target in os.listdir(corpus) if os.path.isdir(corpus) else []:
    if target.startswith("fuzz_mesh_"):
        for f in os.listdir(os.path.join(corpus, target)):
            os.remove(os.path.join(corpus, target, f))
quad_p = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0.5, 0.5, 1)]
quad_t = [(0, 1, 2), (0, 2, 3), (0, 1, 4)]
all_formats("tiny", quad_p, quad_t)
write("fuzz_mesh_obj", "syntax.obj",
      "# comment\r\nmtllib x.mtl\no thing\nv 0 0 0\nv 1 0 0 1\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
      "g group\ns off\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -4//1 -2//1 -1//1\nf 1 2 2\nl 1 2\n")
write("fuzz_mesh_ply", "attributes-ascii.ply",
      "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 4\nproperty double x\nproperty float y\n"
      "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n"
      "property float uv_0\nproperty float uv_1\nelement face 2\nproperty list uchar uint vertex_indices\n"
      "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n"
      "0 0 0 0 0 1 255 0 0\n1 0 0 0 0 1 0 1 0\n1 1 0 0 0 1 7 1 1\n0 1 0 0 0 1 9 0 1\n4 0 1 2 3\n3 0 1 1\n0 1\n")
write("fuzz_mesh_off", "variants-noff.off", "NOFF\n# comment\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n")
write("fuzz_mesh_off", "variants-coff.off", "COFF 4 2 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 0 0 255 255\n"
      "0 1 0 9 9 9 255\n4 0 1 2 3 1 2 3\n3 0 2 3\n")
write("fuzz_mesh_bobj", "no-normals.bobj.gz", bobj(quad_p, quad_t, normals=False))
write("fuzz_mesh_bobj", "no-normals.bobj", bobj(quad_p, quad_t, normals=False, compress=False))

# Crops of real frames.
splash = os.path.join(shared, "splash-flip-32", "fluid_mesh_0015.bobj.gz")
ocean = os.path.join(shared, "ocean-tessendorf", "frame_0001.ply")
if os.path.exists(splash):
    all_formats("splash-crop", *crop(*read_bobj(splash)))
else:
    print("make_seeds: %s missing, real-frame crops not written" % splash, file=sys.stderr)
if os.path.exists(ocean):
    all_formats("ocean-crop", *crop(*read_ocean_ply(ocean)))
else:
    print("make_seeds: %s missing, real-frame crops not written" % ocean, file=sys.stderr)
