#!/usr/bin/env python3
"""Makes the textures, the textured OBJ mesh and the glTF model that scenes/ ships.

Standard library only, deterministic: running it again writes the same bytes.

    python3 scripts/make-assets.py        # from the repository root

Writes scenes/textures/{photo,planet,crate,parquet}.png, scenes/meshes/crate.obj and
scenes/still-life.glb (rendered by `traco render scenes/still-life.glb`).
"""

import argparse
import json
import math
import os
import struct
import zlib

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def write_png(path, width, height, pixel):
    """An 8-bit RGB PNG whose texel (x, y), row 0 at the top, is pixel(x, y) in 0..=255."""
    rows = bytearray()
    for y in range(height):
        rows.append(0)
        for x in range(width):
            rows.extend(max(0, min(255, int(round(c)))) for c in pixel(x, y))
    data = png_bytes(width, height, bytes(rows))
    with open(path, "wb") as f:
        f.write(data)
    return data


def png_bytes(width, height, raw):
    def chunk(kind, body):
        return (struct.pack(">I", len(body)) + kind + body
                + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
            + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def hash01(*k):
    """A deterministic value in [0, 1) for integer coordinates."""
    h = 2166136261
    for v in k:
        h = ((h ^ (v & 0xFFFFFFFF)) * 16777619) & 0xFFFFFFFF
        h ^= h >> 13
        h = (h * 0x5BD1E995) & 0xFFFFFFFF
    return (h & 0xFFFFFF) / float(1 << 24)


def value_noise(x, y, period=None):
    """Smooth noise in [0, 1]; wraps in x every `period` cells when given."""
    x0, y0 = math.floor(x), math.floor(y)
    fx, fy = x - x0, y - y0
    sx, sy = fx * fx * (3 - 2 * fx), fy * fy * (3 - 2 * fy)

    def at(i, j):
        if period:
            i %= period
        return hash01(i, j)

    a = at(x0, y0) + (at(x0 + 1, y0) - at(x0, y0)) * sx
    b = at(x0, y0 + 1) + (at(x0 + 1, y0 + 1) - at(x0, y0 + 1)) * sx
    return a + (b - a) * sy


def fbm(x, y, octaves=5, period=None):
    total, amp, norm = 0.0, 1.0, 0.0
    for o in range(octaves):
        p = period * (1 << o) if period else None
        total += amp * value_noise(x * (1 << o), y * (1 << o), p)
        norm += amp
        amp *= 0.5
    return total / norm


def mix(a, b, t):
    return [a[i] + (b[i] - a[i]) * t for i in range(3)]


def photo(x, y):
    """A landscape at dusk in a white mat: sky, sun, two mountain ranges and a lake."""
    w, h, mat = 256, 160, 12
    if x < mat or y < mat or x >= w - mat or y >= h - mat:
        return [236, 232, 224]
    u, v = (x - mat) / (w - 2 * mat), (y - mat) / (h - 2 * mat)
    horizon = 0.62
    if v < horizon:
        sky = mix([40, 60, 140], [250, 170, 90], (v / horizon) ** 1.6)
        sun = math.hypot(u - 0.68, v - 0.45)
        if sun < 0.06:
            sky = mix([255, 240, 190], sky, (sun / 0.06) ** 4)
        far = 0.40 + 0.10 * fbm(u * 6, 1.0, 4)
        near = 0.50 + 0.09 * fbm(u * 9 + 7, 3.0, 4)
        if v > near:
            return mix([30, 36, 52], [60, 52, 70], fbm(u * 40, v * 40, 3))
        if v > far:
            return mix([90, 80, 120], sky, 0.35)
        return sky
    # The lake mirrors the sky, darker, with ripples.
    mirrored = 2 * horizon - v
    ripple = 0.04 * math.sin(v * 220 + 6 * fbm(u * 8, v * 30, 3))
    c = photo(mat + int((u + ripple) % 1.0 * (w - 2 * mat)),
              mat + int(max(0.0, min(horizon, mirrored)) * (h - 2 * mat) * 0.999))
    return [c[0] * 0.55, c[1] * 0.6, c[2] * 0.75]


def planet(x, y):
    """An equirectangular world map, 256 × 128, wrapping in longitude."""
    w, h = 256, 128
    u, v = x / w, y / h
    lat = abs(v - 0.5) * 2
    n = fbm(u * 8, v * 4, 6, period=8)
    if lat > 0.86 - 0.08 * n:
        return [235, 240, 245]
    if n > 0.57:
        height = (n - 0.57) / 0.43
        land = mix([70, 140, 60], [150, 120, 70], min(1.0, height * 2.2))
        return mix(land, [120, 110, 100], lat * 0.5)
    depth = (0.57 - n) / 0.57
    return mix([40, 110, 180], [10, 30, 90], depth ** 0.7)


def crate(x, y):
    """Planks of a wooden crate with a darker frame, 128 × 128."""
    frame = x < 12 or y < 12 or x >= 116 or y >= 116 or abs(x - y) < 8
    grain = fbm(x / 6.0, y / 40.0, 4)
    base = [150, 100, 55] if not frame else [105, 66, 35]
    plank = (y // 26) % 2
    return [c * (0.8 + 0.35 * grain) * (1.0 - 0.08 * plank) for c in base]


def parquet(x, y):
    """Herring-free parquet: alternating blocks of strips, 128 × 128."""
    bx, by = x // 32, y // 32
    horizontal = (bx + by) % 2 == 0
    along, across = (x, y) if horizontal else (y, x)
    strip = (across % 32) // 8
    tone = hash01(bx, by, strip)
    grain = fbm(along / 24.0 + tone * 10, across / 3.0, 3)
    base = mix([170, 120, 75], [120, 80, 45], tone)
    edge = 0.75 if across % 8 == 0 else 1.0
    return [c * (0.85 + 0.3 * grain) * edge for c in base]


def cube_obj(path):
    """A unit cube about the origin with texture coordinates per face (each face the image)."""
    faces = [  # (normal axis, sign)
        (0, 1), (0, -1), (1, 1), (1, -1), (2, 1), (2, -1)]
    lines = ["# A unit crate: 24 vertices with vt, 12 triangles (scripts/make-assets.py)"]
    vts = []
    for axis, sign in faces:
        # (a, b) with a × b along +axis: counter-clockwise seen from outside.
        a, b = [(1, 2), (2, 0), (0, 1)][axis]
        if sign < 0:
            a, b = b, a
        for (s, t) in [(0, 0), (1, 0), (1, 1), (0, 1)]:
            p = [0.0, 0.0, 0.0]
            p[axis] = 0.5 * sign
            p[a] = s - 0.5
            p[b] = t - 0.5
            lines.append("v %g %g %g" % tuple(p))
            vts.append("vt %g %g" % (s, t))
    lines.extend(vts)
    for f in range(6):
        i = 4 * f + 1
        lines.append("f %d/%d %d/%d %d/%d" % (i, i, i + 1, i + 1, i + 2, i + 2))
        lines.append("f %d/%d %d/%d %d/%d" % (i, i, i + 2, i + 2, i + 3, i + 3))
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


class Glb:
    """A glTF 2.0 document with one binary buffer, written as a .glb."""

    def __init__(self):
        self.doc = {"asset": {"version": "2.0", "generator": "traco scripts/make-assets.py"},
                    "scene": 0, "scenes": [{"nodes": []}], "nodes": [], "meshes": [],
                    "accessors": [], "bufferViews": [], "materials": []}
        self.bin = bytearray()

    def add(self, key, value):
        self.doc.setdefault(key, []).append(value)
        return len(self.doc[key]) - 1

    def view(self, data):
        while len(self.bin) % 4:
            self.bin.append(0)
        offset = len(self.bin)
        self.bin.extend(data)
        return self.add("bufferViews", {"buffer": 0, "byteOffset": offset, "byteLength": len(data)})

    def floats(self, rows, kind):
        flat = [c for r in rows for c in r]
        view = self.view(struct.pack("<%df" % len(flat), *flat))
        acc = {"bufferView": view, "componentType": 5126, "count": len(rows), "type": kind}
        if kind == "VEC3":
            acc["min"] = [min(r[i] for r in rows) for i in range(3)]
            acc["max"] = [max(r[i] for r in rows) for i in range(3)]
        return self.add("accessors", acc)

    def mesh(self, name, positions, normals, uvs, indices, material):
        attributes = {"POSITION": self.floats(positions, "VEC3"),
                      "NORMAL": self.floats(normals, "VEC3")}
        if uvs:
            attributes["TEXCOORD_0"] = self.floats(uvs, "VEC2")
        view = self.view(struct.pack("<%dH" % len(indices), *indices))
        acc = self.add("accessors", {"bufferView": view, "componentType": 5123,
                                     "count": len(indices), "type": "SCALAR"})
        return self.add("meshes", {"name": name, "primitives": [
            {"attributes": attributes, "indices": acc, "material": material}]})

    def image(self, png):
        view = self.view(png)
        return self.add("images", {"bufferView": view, "mimeType": "image/png"})

    def root(self, node):
        i = self.add("nodes", node)
        self.doc["scenes"][0]["nodes"].append(i)
        return i

    def write(self, path):
        while len(self.bin) % 4:
            self.bin.append(0)
        self.doc["buffers"] = [{"byteLength": len(self.bin)}]
        text = json.dumps(self.doc, separators=(",", ":"), sort_keys=True).encode()
        text += b" " * (-len(text) % 4)
        total = 12 + 8 + len(text) + 8 + len(self.bin)
        with open(path, "wb") as f:
            f.write(b"glTF" + struct.pack("<II", 2, total))
            f.write(struct.pack("<I", len(text)) + b"JSON" + text)
            f.write(struct.pack("<I", len(self.bin)) + b"BIN\x00" + bytes(self.bin))


def box(sx, sy, sz):
    """An axis-aligned box on y = 0: 24 vertices with normals and per-face uvs."""
    p, n, t, idx = [], [], [], []
    for axis in range(3):
        for sign in (1, -1):
            a, b = [(1, 2), (2, 0), (0, 1)][axis]
            if sign < 0:
                a, b = b, a
            base = len(p)
            for (s, u) in [(0, 0), (1, 0), (1, 1), (0, 1)]:
                v = [0.0, 0.0, 0.0]
                v[axis] = 0.5 * sign
                v[a] = s - 0.5
                v[b] = u - 0.5
                p.append([v[0] * sx, (v[1] + 0.5) * sy, v[2] * sz])
                nn = [0.0, 0.0, 0.0]
                nn[axis] = float(sign)
                n.append(nn)
                t.append([float(s), float(1 - u)])
            idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    return p, n, t, idx


def smooth(profile, steps):
    """The profile through its points as a Catmull-Rom curve, `steps` points per span."""
    out = []
    for i in range(len(profile) - 1):
        p0 = profile[max(0, i - 1)]
        p1, p2 = profile[i], profile[i + 1]
        p3 = profile[min(len(profile) - 1, i + 2)]
        for k in range(steps):
            t = k / steps
            out.append(tuple(
                0.5 * (2 * p1[c] + (p2[c] - p0[c]) * t
                       + (2 * p0[c] - 5 * p1[c] + 4 * p2[c] - p3[c]) * t * t
                       + (3 * p1[c] - p0[c] - 3 * p2[c] + p3[c]) * t * t * t)
                for c in range(2)))
    out.append(profile[-1])
    return out


def lathe(profile, segments):
    """A surface of revolution about y: profile [(radius, y)], smooth normals."""
    p, n, idx = [], [], []
    for i in range(segments):
        a = 2 * math.pi * i / segments
        ca, sa = math.cos(a), math.sin(a)
        for j, (r, y) in enumerate(profile):
            # The profile's normal: perpendicular to its tangent, pointing out.
            r0, y0 = profile[max(0, j - 1)]
            r1, y1 = profile[min(len(profile) - 1, j + 1)]
            dr, dy = r1 - r0, y1 - y0
            length = math.hypot(dr, dy) or 1.0
            nr, ny = dy / length, -dr / length
            p.append([r * ca, y, r * sa])
            n.append([nr * ca, ny, nr * sa])
    m = len(profile)
    for i in range(segments):
        k = (i + 1) % segments
        for j in range(m - 1):
            a, b, c, d = i * m + j, k * m + j, k * m + j + 1, i * m + j + 1
            idx += [a, c, b, a, d, c]
    return p, n, idx


def uv_sphere(rings, segments):
    p, n, idx = [], [], []
    for i in range(rings + 1):
        th = math.pi * i / rings
        for j in range(segments + 1):
            ph = 2 * math.pi * j / segments
            v = [math.sin(th) * math.cos(ph), math.cos(th), math.sin(th) * math.sin(ph)]
            p.append(v)
            n.append(v)
    w = segments + 1
    for i in range(rings):
        for j in range(segments):
            a, b = i * w + j, (i + 1) * w + j
            if i > 0:
                idx += [a, a + 1, b]
            if i < rings - 1:
                idx += [a + 1, b + 1, b]
    return p, n, idx


def octahedron():
    tips = [[0, 1, 0], [0, -1, 0]]
    ring = [[1, 0, 0], [0, 0, 1], [-1, 0, 0], [0, 0, -1]]
    p, n, idx = [], [], []
    for t in tips:
        for k in range(4):
            a, b = ring[k], ring[(k + 1) % 4]
            tri = [t, b, a] if t[1] > 0 else [t, a, b]
            e1 = [tri[1][i] - tri[0][i] for i in range(3)]
            e2 = [tri[2][i] - tri[0][i] for i in range(3)]
            nn = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                  e1[0] * e2[1] - e1[1] * e2[0]]
            ln = math.sqrt(sum(c * c for c in nn))
            for v in tri:
                idx.append(len(p))
                p.append([float(c) for c in v])
                n.append([c / ln for c in nn])
    return p, n, idx


def still_life(path, parquet_png):
    g = Glb()
    floor_tex = g.add("textures", {"source": g.image(parquet_png), "sampler": g.add(
        "samplers", {"magFilter": 9729, "wrapS": 10497, "wrapT": 10497})})
    mats = {
        "parquet": {"pbrMetallicRoughness": {"baseColorTexture": {"index": floor_tex},
                                             "metallicFactor": 0.0, "roughnessFactor": 0.7}},
        "stone": {"pbrMetallicRoughness": {"baseColorFactor": [0.75, 0.74, 0.7, 1.0],
                                           "metallicFactor": 0.0, "roughnessFactor": 0.9}},
        "gold": {"pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.78, 0.34, 1.0],
                                          "metallicFactor": 0.8, "roughnessFactor": 0.3}},
        "plaster": {"pbrMetallicRoughness": {"baseColorFactor": [0.62, 0.58, 0.52, 1.0],
                                             "metallicFactor": 0.0, "roughnessFactor": 1.0}},
        "glass": {"pbrMetallicRoughness": {"baseColorFactor": [0.92, 1.0, 0.96, 1.0],
                                           "metallicFactor": 0.0, "roughnessFactor": 0.0},
                  "extensions": {"KHR_materials_transmission": {"transmissionFactor": 0.9},
                                 "KHR_materials_ior": {"ior": 1.5}}},
        "ceramic": {"pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.12, 0.08, 1.0],
                                             "metallicFactor": 0.0, "roughnessFactor": 0.4}},
    }
    m = {}
    for name in ["parquet", "stone", "gold", "glass", "ceramic", "plaster"]:
        body = dict(mats[name])
        body["name"] = name
        m[name] = g.add("materials", body)
    g.doc["extensionsUsed"] = ["KHR_lights_punctual", "KHR_materials_ior",
                               "KHR_materials_transmission"]

    s = 6.0
    floor = g.mesh("floor", [[-s, 0, -s], [s, 0, -s], [s, 0, s], [-s, 0, s]],
                   [[0, 1, 0]] * 4, [[0, 0], [6, 0], [6, 6], [0, 6]], [0, 2, 1, 0, 3, 2],
                   m["parquet"])
    wall = g.mesh("wall", [[-s, 0, -2.5], [s, 0, -2.5], [s, 4, -2.5], [-s, 4, -2.5]],
                  [[0, 0, 1]] * 4, None, [0, 1, 2, 0, 2, 3], m["plaster"])
    bp, bn, bt, bi = box(0.7, 0.9, 0.7)
    pedestal = g.mesh("pedestal", bp, bn, bt, bi, m["stone"])
    sp, sn, si = uv_sphere(24, 48)
    orb = g.mesh("orb", [[c * 0.32 for c in v] for v in sp], sn, None, si, m["gold"])
    op, on, oi = octahedron()
    gem = g.mesh("gem", [[v[0] * 0.3, v[1] * 0.42, v[2] * 0.3] for v in op], on, None, oi,
                 m["glass"])
    profile = [(0.22, 0.0), (0.3, 0.12), (0.32, 0.28), (0.22, 0.5), (0.12, 0.62),
               (0.14, 0.72), (0.18, 0.78)]
    vp, vn, vi = lathe(smooth(profile, 4), 48)
    vase = g.mesh("vase", vp, vn, None, vi, m["ceramic"])

    g.root({"name": "floor", "mesh": floor})
    g.root({"name": "wall", "mesh": wall})
    # Three pedestals share one mesh; what stands on each is its child.
    items = [(orb, [0.0, 0.32, 0.0]), (gem, [0.0, 0.42, 0.0]), (vase, [0.0, 0.0, 0.0])]
    children = []
    for k, (mesh, lift) in enumerate(items):
        thing = g.add("nodes", {"name": "item-%d" % k, "mesh": mesh,
                                "translation": [0.0, 0.9 + lift[1], 0.0]})
        angle = math.radians(20 * (k - 1))
        children.append(g.add("nodes", {
            "name": "pedestal-%d" % k, "mesh": pedestal, "children": [thing],
            "translation": [1.3 * (k - 1), 0.0, -0.3 * abs(k - 1)],
            "rotation": [0.0, math.sin(angle / 2), 0.0, math.cos(angle / 2)]}))
    g.root({"name": "display", "children": children, "scale": [1.1, 1.1, 1.1]})

    g.add("cameras", {"type": "perspective",
                      "perspective": {"yfov": 0.62, "znear": 0.05, "aspectRatio": 1.5}})
    # At (0, 2.2, 4.6), looking down by 17°.
    pitch = math.radians(-17)
    g.root({"name": "camera", "camera": 0, "translation": [0.0, 2.2, 4.6],
            "rotation": [math.sin(pitch / 2), 0.0, 0.0, math.cos(pitch / 2)]})
    g.doc["extensions"] = {"KHR_lights_punctual": {"lights": [
        {"type": "point", "name": "key", "color": [1.0, 0.92, 0.82], "intensity": 22.0},
        {"type": "point", "name": "fill", "color": [0.7, 0.8, 1.0], "intensity": 7.0}]}}
    for light, at in [(0, [2.5, 4.0, 2.5]), (1, [-3.0, 2.5, 2.0])]:
        g.root({"name": "light-%d" % light, "translation": at,
                "extensions": {"KHR_lights_punctual": {"light": light}}})
    g.write(path)


def main():
    # No options: `--help` says what it writes instead of writing it.
    argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog="It takes no arguments and writes into scenes/ of the repository it sits in.",
    ).parse_args()
    textures = os.path.join(ROOT, "scenes", "textures")
    os.makedirs(textures, exist_ok=True)
    os.makedirs(os.path.join(ROOT, "scenes", "meshes"), exist_ok=True)
    write_png(os.path.join(textures, "photo.png"), 256, 160, photo)
    write_png(os.path.join(textures, "planet.png"), 256, 128, planet)
    write_png(os.path.join(textures, "crate.png"), 128, 128, crate)
    parquet_png = write_png(os.path.join(textures, "parquet.png"), 128, 128, parquet)
    cube_obj(os.path.join(ROOT, "scenes", "meshes", "crate.obj"))
    still_life(os.path.join(ROOT, "scenes", "still-life.glb"), parquet_png)


if __name__ == "__main__":
    main()
