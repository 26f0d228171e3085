#!/usr/bin/env python3
"""Derives the bundled sample assets from the original data (../shared/data, see ATTRIBUTION.md).

  python3 assets/make_assets.py /path/to/shared/data

ict-face/ict_face_basis.bin  the ICT-FaceKit face area (neutral + its mouth expression shapes) in one
                             little-endian binary file, units converted cm -> mm (layout in ATTRIBUTION.md).
livelink/<capture>.csv       the Live Link Face captures reduced to the columns densehead uses (Timecode,
                             BlendShapeCount, the ARKit weights that have an ICT shape, HeadYaw/Pitch/Roll);
                             every kept field is the original text, rows (including empty ones) unchanged.
../tests/data/               the real files the tests read (copied unchanged, licences beside them), the
                             ICT landmark vertex list, and the first 2 s of one MFA test recording.
"""
import csv
import io
import json
import os
import shutil
import struct
import sys
import wave

SHAPES = ["jawOpen", "mouthClose", "mouthFunnel", "mouthPucker", "mouthSmile_L", "mouthSmile_R",
          "mouthStretch_L", "mouthStretch_R", "mouthRollLower", "mouthRollUpper", "mouthShrugLower",
          "mouthShrugUpper", "mouthPress_L", "mouthPress_R", "mouthLowerDown_L", "mouthLowerDown_R",
          "mouthUpperUp_L", "mouthUpperUp_R"]


def read_obj(path):
    v, vt, faces = [], [], []
    with open(path) as f:
        for line in f:
            p = line.split()
            if not p:
                continue
            if p[0] == "v":
                v.append(tuple(float(x) for x in p[1:4]))
            elif p[0] == "vt":
                vt.append(tuple(float(x) for x in p[1:3]))
            elif p[0] == "f":
                faces.append([tuple(int(i) - 1 if i else -1 for i in (c.split("/") + ["", ""])[:2])
                              for c in p[1:]])
    return v, vt, faces


def arkit_name(ict):
    n = ict[0].upper() + ict[1:]
    if n.endswith("_L"):
        n = n[:-2] + "Left"
    elif n.endswith("_R"):
        n = n[:-2] + "Right"
    return n


def main(data):
    here = os.path.dirname(os.path.abspath(__file__))
    ict = os.path.join(data, "ict-face")
    v, vt, faces = read_obj(os.path.join(ict, "generic_neutral_mesh.obj"))
    tris, corner_uv = [], []
    for face in faces:  # fan split, (a b c d) -> (a b c), (a c d): the same split tinyobjloader makes
        for k in range(1, len(face) - 1):
            for c in (face[0], face[k], face[k + 1]):
                tris.append(c[0])
                u, w = vt[c[1]]
                corner_uv += [u, 1.0 - w]  # V top-down, as dh::Mesh stores UVs
    V, F, S = len(v), len(tris) // 3, len(SHAPES)
    out = io.BytesIO()
    out.write(b"DHFACE01")
    out.write(struct.pack("<4I", V, F, S, 0))
    for name in SHAPES:
        out.write(name.encode().ljust(32, b"\0"))
    out.write(struct.pack("<%df" % (3 * V), *[10.0 * c for p in v for c in p]))
    out.write(struct.pack("<%di" % (3 * F), *tris))
    out.write(struct.pack("<%df" % (6 * F), *corner_uv))
    for name in SHAPES:
        s, _, _ = read_obj(os.path.join(ict, name + ".obj"))
        assert len(s) == V, name
        out.write(struct.pack("<%df" % (3 * V), *[10.0 * (a - b) for p, q in zip(s, v) for a, b in zip(p, q)]))
    with open(os.path.join(here, "ict-face", "ict_face_basis.bin"), "wb") as f:
        f.write(out.getvalue())
    for name in ("LICENSE", "CREDITS.md", "SOURCE.txt"):
        shutil.copyfile(os.path.join(ict, name), os.path.join(here, "ict-face", name))

    keep = ["Timecode", "BlendShapeCount"] + [arkit_name(s) for s in SHAPES] + ["HeadYaw", "HeadPitch", "HeadRoll"]
    for capture in ("apfel", "facial"):
        with open(os.path.join(data, "livelink", capture + ".csv"), newline="") as f:
            rows = list(csv.reader(f))
        cols = [rows[0].index(k) for k in keep]
        with open(os.path.join(here, "livelink", capture + ".csv"), "w", newline="") as f:
            for r in rows:
                f.write(",".join(r[c] for c in cols if c < len(r)) + "\n")
    shutil.copyfile(os.path.join(data, "livelink", "LICENSE"), os.path.join(here, "livelink", "LICENSE"))
    test_data(data, os.path.join(here, "..", "tests", "data"))


def test_data(data, out):
    """The test fixtures: real files unchanged, plus two small derived ones (see ATTRIBUTION.md)."""
    copies = {"ict-face": ["generic_neutral_mesh.obj", "LICENSE", "CREDITS.md", "SOURCE.txt"],
              "leeperrysmith": ["LeePerrySmith.glb", "Map-COL.jpg", "LeePerrySmith_License.txt", "SOURCE.txt"],
              "mfa-english": ["LICENSE", "SOURCE.txt"]}
    for folder, names in copies.items():
        os.makedirs(os.path.join(out, folder), exist_ok=True)
        for name in names:
            shutil.copyfile(os.path.join(data, folder, name), os.path.join(out, folder, name))
    with open(os.path.join(data, "ict-face", "vertex_indices.json")) as f:
        landmarks = json.load(f)["idx_to_landmark_verts"]
    with open(os.path.join(out, "ict-face", "landmark_vertices.txt"), "w") as f:
        f.write("# iBUG-68 landmark vertex indices of the ICT-FaceKit face (idx_to_landmark_verts of "
                "vertex_indices.json), one per line, landmark 0 first\n")
        f.writelines("%d\n" % v for v in landmarks)
    with wave.open(os.path.join(data, "mfa-english", "cold_corpus3.wav")) as w:
        params, frames = w.getparams(), w.readframes(2 * w.getframerate())
    with wave.open(os.path.join(out, "mfa-english", "cold_corpus3_first2s.wav"), "wb") as o:
        o.setnchannels(params.nchannels)
        o.setsampwidth(params.sampwidth)
        o.setframerate(params.framerate)
        o.writeframes(frames)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data"))
