#!/usr/bin/env python3
"""Writes the scene docs/BENCHMARKS.md times in "One glTF file imported many times": a glTF grid
of 101,250 triangles (grid.gltf, grid.bin) and forest.toml, which imports it 50 times.
usage: scripts/import-forest.py OUTDIR"""
import json, math, os, struct, sys

out = sys.argv[1] if len(sys.argv) > 1 else "forest"
os.makedirs(out, exist_ok=True)
n = 225  # n × n quads, two triangles each
pos = []
for j in range(n + 1):
    for i in range(n + 1):
        x, z = i / n - 0.5, j / n - 0.5
        pos += [x, 0.05 * math.sin(10 * x) * math.cos(10 * z), z]
idx = []
for j in range(n):
    for i in range(n):
        a = j * (n + 1) + i
        b, c = a + 1, a + n + 1
        idx += [a, c, b, b, c, c + 1]
pb = struct.pack("<%df" % len(pos), *pos)
ib = struct.pack("<%dI" % len(idx), *idx)
with open(os.path.join(out, "grid.bin"), "wb") as f:
    f.write(pb + ib)
axes = [pos[k::3] for k in range(3)]
gltf = {
    "asset": {"version": "2.0"},
    "scene": 0,
    "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0}],
    "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.6, 0.4, 1.0],
                                            "metallicFactor": 0.0, "roughnessFactor": 0.5}}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
    "buffers": [{"uri": "grid.bin", "byteLength": len(pb) + len(ib)}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": len(pb)},
                    {"buffer": 0, "byteOffset": len(pb), "byteLength": len(ib)}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": len(pos) // 3, "type": "VEC3",
                   "min": [min(a) for a in axes], "max": [max(a) for a in axes]},
                  {"bufferView": 1, "componentType": 5125, "count": len(idx), "type": "SCALAR"}],
}
with open(os.path.join(out, "grid.gltf"), "w") as f:
    json.dump(gltf, f)
scene = ("[render]\nwidth = 64\nheight = 36\n[camera]\nposition = [0.0, 8.0, 12.0]\n"
         "look_at = [0.0, 0.0, 0.0]\n[[lights]]\nposition = [0.0, 10.0, 5.0]\n")
for k in range(50):
    scene += ('[[imports]]\nfile = "grid.gltf"\ntransform = [{ translate = [%f, 0.0, %f] }]\n'
              % (k % 10 - 4.5, k // 10 - 2.0))
with open(os.path.join(out, "forest.toml"), "w") as f:
    f.write(scene)
print(f"{out}/forest.toml: {len(idx) // 3} triangles imported 50 times")
