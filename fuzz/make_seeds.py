#!/usr/bin/env python3
"""Makes the seed corpora in fuzz/corpus/ (small valid files; rerun to regenerate them).

audio:   0.05 s of a 440 Hz tone at 8 kHz in every container/encoding libsndfile reads, made with sox.
rig:     ../shared/rigs/SimpleSkin.gltf when present, a minimal triangle .gltf, and small GLBs: the
         same triangle, and a skinned triangle with morph targets (targetNames), a STEP, a LINEAR and a
         CUBICSPLINE animation and a sparse accessor, so every branch of the reader has a start; and a
         .gltf whose clip is EXT_meshopt_compression-coded (NONE and EXPONENTIAL filters).
profile: profiles/*.json and hand-written profiles using each controller form.
schedule: what --schedule-out writes for 6 s of the example (needs a built promanim) and a 2 s cut of it.
"""
import base64, json, math, os, shutil, struct, subprocess, sys

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.dirname(here)
corpus = os.path.join(here, "corpus")


def out(target, name, data):
    d = os.path.join(corpus, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def glb(doc, bin_bytes):
    j = json.dumps(doc, separators=(",", ":")).encode()
    j += b" " * (-len(j) % 4)
    chunks = struct.pack("<II", len(j), 0x4E4F534A) + j
    if bin_bytes is not None:
        b = bin_bytes + b"\0" * (-len(bin_bytes) % 4)
        chunks += struct.pack("<II", len(b), 0x004E4942) + b
    return struct.pack("<III", 0x46546C67, 2, 12 + len(chunks)) + chunks


def floats(*v):
    return struct.pack("<%df" % len(v), *v)


# --- audio ---
shutil.rmtree(corpus, ignore_errors=True)
tmp = os.path.join(corpus, "tmp")
os.makedirs(tmp)
fmt = ["-r", "8000", "-c", "1"]
gen = ["synth", "0.05", "sine", "440", "vol", "0.5"]
for name, opts in [("pcm16.wav", ["-b", "16"]), ("u8.wav", ["-b", "8", "-e", "unsigned"]),
                   ("pcm24.wav", ["-b", "24"]), ("float.wav", ["-e", "floating-point", "-b", "32"]),
                   ("double.wav", ["-e", "floating-point", "-b", "64"]), ("ulaw.wav", ["-e", "u-law"]),
                   ("alaw.wav", ["-e", "a-law"]), ("imaadpcm.wav", ["-e", "ima-adpcm"]),
                   ("msadpcm.wav", ["-e", "ms-adpcm"]), ("gsm.wav", ["-e", "gsm-full-rate"]),
                   ("tone.flac", []), ("tone.ogg", []), ("tone.aiff", []), ("tone.au", []),
                   ("tone.caf", []), ("tone.w64", []), ("tone.voc", []), ("tone.sph", []),
                   ("tone.mp3", []), ("tone.wv", []), ("tone.ircam", []), ("tone.htk", [])]:
    path = os.path.join(tmp, name)
    r = subprocess.run(["sox", "-n"] + fmt + opts + [path] + gen, capture_output=True)
    if r.returncode == 0:
        with open(path, "rb") as f:
            out("audio", name, f.read())
subprocess.run(["sox", "-n", "-b", "16", "-r", "8000", "-c", "2", os.path.join(tmp, "stereo.wav"), "synth",
                "0.03", "sine", "440", "sine", "660"], check=True)
with open(os.path.join(tmp, "stereo.wav"), "rb") as f:
    out("audio", "stereo.wav", f.read())
shutil.rmtree(tmp)

# --- rig ---
shared = os.path.join(os.path.dirname(root), "shared", "rigs", "SimpleSkin.gltf")
if os.path.exists(shared):
    with open(shared, "rb") as f:
        out("rig", "SimpleSkin.gltf", f.read())

tri = floats(0, 0, 0, 1, 0, 0, 0, 1, 0)
minimal = {
    "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                   "min": [0, 0, 0], "max": [1, 1, 0]}],
    "bufferViews": [{"buffer": 0, "byteLength": 36}],
    "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64," +
                 base64.b64encode(tri).decode()}],
}
out("rig", "triangle.gltf", json.dumps(minimal, indent=1))
tri_glb = json.loads(json.dumps(minimal))
del tri_glb["buffers"][0]["uri"]
out("rig", "triangle.glb", glb(tri_glb, tri))

# Skinned, morphed and animated, in one BIN chunk.
b = bytearray()
def view(data, **extra):
    while len(b) % 4:
        b.append(0)
    off = len(b)
    b.extend(data)
    views.append(dict(buffer=0, byteOffset=off, byteLength=len(data), **extra))
    return len(views) - 1
views, acc = [], []
def accessor(data, ctype, count, typ, **extra):
    acc.append(dict(bufferView=view(data), componentType=ctype, count=count, type=typ, **extra))
    return len(acc) - 1
pos = accessor(tri, 5126, 3, "VEC3", min=[0, 0, 0], max=[1, 1, 0])
t1 = accessor(floats(0, 0.1, 0), 5126, 3, "VEC3", min=[0, 0, 0], max=[0, 0.1, 0])
t2 = accessor(floats(0.1, 0, 0) * 3, 5126, 3, "VEC3", min=[0.1, 0, 0], max=[0.1, 0, 0])
joints = accessor(struct.pack("<12B", 0, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0), 5121, 3, "VEC4")
weights = accessor(floats(1, 0, 0, 0) * 3, 5126, 3, "VEC4")
ibm = accessor(floats(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1) * 2, 5126, 2, "MAT4")
times = accessor(floats(0, 0.5, 1), 5126, 3, "SCALAR", min=[0], max=[1])
rot = accessor(struct.pack("<12h", 0, 0, 0, 32767, 0, 0, 23170, 23170, 0, 0, 0, 32767), 5122, 3, "VEC4",
               normalized=True)
w = accessor(struct.pack("<6B", 0, 0, 255, 128, 0, 0), 5121, 6, "SCALAR", normalized=True)
cubic = accessor(floats(*([0, 0, 0] + [0, 1, 0] + [0, 0, 0]) * 3), 5126, 9, "VEC3")
sparse_idx = view(struct.pack("<H", 1))
sparse_val = view(floats(0, 2, 0))
acc.append({"componentType": 5126, "count": 3, "type": "VEC3",
            "sparse": {"count": 1, "indices": {"bufferView": sparse_idx, "componentType": 5123},
                       "values": {"bufferView": sparse_val}}})
sparse = len(acc) - 1
rig = {
    "asset": {"version": "2.0", "generator": "promanim fuzz seeds"},
    "extensionsUsed": ["KHR_materials_unlit"],
    "scene": 0, "scenes": [{"nodes": [0, 1]}],
    "nodes": [{"name": "Body", "mesh": 0, "skin": 0},
              {"name": "Hips", "children": [2], "translation": [0, 1, 0]},
              {"name": "Head", "rotation": [0, 0, 0, 1], "scale": [1, 1, 1]},
              {"name": "Matrix", "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 2, 0, 1]}],
    "meshes": [{"name": "Face", "weights": [0, 0.5], "extras": {"targetNames": ["jawOpen", "eyeBlinkLeft"]},
                "primitives": [{"attributes": {"POSITION": pos, "JOINTS_0": joints, "WEIGHTS_0": weights},
                                "targets": [{"POSITION": t1}, {"POSITION": t2}]}]}],
    "skins": [{"joints": [1, 2], "inverseBindMatrices": ibm, "skeleton": 1}],
    "animations": [
        {"name": "nod", "samplers": [{"input": times, "output": rot, "interpolation": "LINEAR"},
                                     {"input": times, "output": w, "interpolation": "STEP"}],
         "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}},
                      {"sampler": 1, "target": {"node": 0, "path": "weights"}}]},
        {"name": "bounce", "samplers": [{"input": times, "output": cubic, "interpolation": "CUBICSPLINE"},
                                        {"input": times, "output": sparse}],
         "channels": [{"sampler": 0, "target": {"node": 1, "path": "translation"}},
                      {"sampler": 1, "target": {"node": 3, "path": "scale"}}]}],
    "accessors": acc, "bufferViews": views, "buffers": [{"byteLength": len(b)}],
}
out("rig", "skinned_morph_anim.glb", glb(rig, bytes(b)))
vrm = json.loads(json.dumps(rig))
vrm["extensionsUsed"] = ["VRM"]
vrm["extensions"] = {"VRM": {"specVersion": "0.0", "humanoid": {"humanBones": [{"bone": "head", "node": 2}]}}}
out("rig", "tiny.vrm", glb(vrm, bytes(b)))

# A meshopt-compressed clip (EXT_meshopt_compression, as gltfpack/glTF-Transform write animations):
# times in a plain view, rotations attribute-coded (filter NONE), translations through the
# EXPONENTIAL filter, a fallback buffer without data. The attribute stream uses only raw-byte groups
# (header bits 3), the simplest valid bitstream of the extension's Appendix A.
def meshopt_attributes(data, count, stride):
    out = bytearray([0xA0])
    block = min((8192 // stride) & ~15, 256)
    last = bytes(data[0:stride])
    at = 0
    while at < count:
        n = min(count - at, block)
        groups = (n + 15) // 16
        for k in range(stride):
            header = bytearray((groups + 3) // 4)
            for g in range(groups):
                header[g // 4] |= 3 << ((g % 4) * 2)
            out += header
            prev = last[k]
            for i in range(groups * 16):
                v = data[(at + i) * stride + k] if i < n else prev
                d = (v - prev) & 0xFF
                out.append(((d << 1) & 0xFF) ^ (0xFF if d & 0x80 else 0))
                prev = v
        last = bytes(data[(at + n - 1) * stride:(at + n) * stride])
        at += n
    tail = max(stride, 32)
    return bytes(out + bytes(tail - stride) + bytes(data[0:stride]))

def exponential(values, e=-16):
    return b"".join(struct.pack("<I", ((e & 0xFF) << 24) | (int(round(v * 2 ** -e)) & 0xFFFFFF)) for v in values)

keys = 20
mo_times = floats(*[k / 10 for k in range(keys)])
mo_rot = b"".join(struct.pack("<4h", 0, int(12000 * math.sin(k / 3)), 0, 32767) for k in range(keys))
mo_trans = exponential([c for k in range(keys) for c in (0.01 * k, 1.0, -0.02 * k)])
mo_rot_packed = meshopt_attributes(mo_rot, keys, 8)
mo_trans_packed = meshopt_attributes(mo_trans, keys, 12)
mo_bin = mo_times + mo_rot_packed + b"\0" * (-len(mo_rot_packed) % 4) + mo_trans_packed
mo_trans_at = len(mo_times) + len(mo_rot_packed) + (-len(mo_rot_packed) % 4)
meshopt = {
    "asset": {"version": "2.0"}, "extensionsUsed": ["EXT_meshopt_compression"],
    "extensionsRequired": ["EXT_meshopt_compression"],
    "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"name": "Head"}],
    "buffers": [{"byteLength": len(mo_bin), "uri": "data:application/octet-stream;base64," +
                 base64.b64encode(mo_bin).decode()},
                {"byteLength": keys * 20, "extensions": {"EXT_meshopt_compression": {"fallback": True}}}],
    "bufferViews": [
        {"buffer": 0, "byteLength": len(mo_times)},
        {"buffer": 1, "byteLength": keys * 8, "extensions": {"EXT_meshopt_compression": {
            "buffer": 0, "byteOffset": len(mo_times), "byteLength": len(mo_rot_packed), "byteStride": 8,
            "count": keys, "mode": "ATTRIBUTES"}}},
        {"buffer": 1, "byteOffset": keys * 8, "byteLength": keys * 12, "extensions": {"EXT_meshopt_compression": {
            "buffer": 0, "byteOffset": mo_trans_at, "byteLength": len(mo_trans_packed), "byteStride": 12,
            "count": keys, "mode": "ATTRIBUTES", "filter": "EXPONENTIAL"}}}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": keys, "type": "SCALAR", "min": [0],
                   "max": [(keys - 1) / 10]},
                  {"bufferView": 1, "componentType": 5122, "normalized": True, "count": keys, "type": "VEC4"},
                  {"bufferView": 2, "componentType": 5126, "count": keys, "type": "VEC3"}],
    "animations": [{"name": "nod", "samplers": [{"input": 0, "output": 1}, {"input": 0, "output": 2}],
                    "channels": [{"sampler": 0, "target": {"node": 0, "path": "rotation"}},
                                 {"sampler": 1, "target": {"node": 0, "path": "translation"}}]}],
}
out("rig", "meshopt_anim.gltf", json.dumps(meshopt, indent=1))

# --- profile ---
for name in sorted(os.listdir(os.path.join(root, "profiles"))):
    if name.endswith(".json"):
        with open(os.path.join(root, "profiles", name), "rb") as f:
            out("profile", name, f.read())
out("profile", "empty.json", "{}")
out("profile", "nodes.json", json.dumps({
    "version": 1, "animation": {"name": "a", "fps": 24.5, "seed": 9007199254740992, "keep_rig_animations": False},
    "decode": {"analysis_rate_hz": 16000, "max_duration_s": 60},
    "controllers": {"jaw": {"node": "Jaw", "channel": "rotation", "axis": [1, 0, 0], "min": 0, "max": 15},
                    "blink_left": {"node": "LidL", "channel": "translation", "axis": [0, -1, 0], "max": 0.01},
                    "blink_right": None},
    "lipsync": {"enabled": True, "gate_db": -40, "range_db": 30, "min_open": 0.03, "silence_floor_db": -80},
    "blinks": {"enabled": False, "interval": "jtype", "close_fraction": 0.3},
    "bake": {"rotation_tolerance_deg": 0.05, "translation_tolerance": 0.0002, "weight_tolerance": 0.002},
    "analysis": {"envelope": {"hop_ms": 10, "window_ms": 30}}}, indent=1))

# --- schedule ---
# What `promanim --schedule-out` writes for 6 s of the bundled example on the bundled character (needs
# a built promanim: $PROMANIM or build/src/promanim), and a short copy of it with every kind of event
# kept but a 2 s jaw curve, which the fuzzer mutates faster.
promanim = os.environ.get("PROMANIM", os.path.join(root, "build", "src", "promanim"))
if os.access(promanim, os.X_OK):
    os.makedirs(tmp, exist_ok=True)
    wav, glb_out, sched = (os.path.join(tmp, n) for n in ("s6.wav", "s6.glb", "s6.json"))
    subprocess.run(["sox", os.path.join(root, "examples", "speech.wav"), wav, "trim", "0", "6"], check=True)
    subprocess.run([promanim, wav, "--rig", os.path.join(root, "rigs", "pim.glb"), "--profile",
                    os.path.join(root, "profiles", "pim.json"), "-o", glb_out, "--schedule-out", sched],
                   check=True, capture_output=True)
    with open(sched, "rb") as f:
        text = f.read()
    out("schedule", "pim_6s.json", text)
    short = json.loads(text)
    short["duration_s"] = 2.0
    short["jaw_open"]["values"] = short["jaw_open"]["values"][:200]
    for key in ("clips", "blinks", "brows", "mouth", "gaze"):
        short[key] = [e for e in short[key] if max(v for k, v in e.items() if k.endswith("_s") and
                                                   k not in ("close_s", "open_s", "shift_s", "blend_in_s",
                                                             "blend_out_s")) <= 2.0][:3]
    out("schedule", "pim_2s.json", json.dumps(short, indent=1))
else:
    print("make_seeds: no promanim at %s: schedule seeds not made (build first)" % promanim)
shutil.rmtree(tmp)
