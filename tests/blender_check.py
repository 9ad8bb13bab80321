"""Imports a promanim output in Blender, headless, the way an animator opens it, and checks what pressing
play shows. Run by tests/run_clients.sh:
  blender -b --factory-startup --python-exit-code 1 --python tests/blender_check.py -- OUT.glb \
      --animation promanim --schedule S.json [--step 0.2 --span 12] --bones Head,Hand_L --samples-out F.json
Asserts (any failure exits 1):
  - the animation named --animation is the active action on the armature and on every mesh's shape keys
    that it animates (Blender 3.4 makes the file's first animation active and stashes the rest in NLA);
  - bones and shape keys differ between the sampled times;
  - the action's frame range covers the audio.
Writes, per sampled time, the world position of each --bones joint and its world rotation relative to
the first sampled time (both in glTF's Y-up axes, so another client can be compared without Blender's
bone-axis correction), and every shape key value, to --samples-out."""
import json
import math
import sys

import warnings

import bpy
import numpy

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # numpy 1.24 warns on the lookup of the removed alias
    if "bool" not in dir(numpy) or not hasattr(numpy, "bool"):
        numpy.bool = bool  # Debian's numpy 1.24 dropped the alias that Blender 3.4's glTF importer uses


def fail(message):
    print("blender_check: FAIL: " + message)
    sys.exit(1)


def option(argv, name, default=None):
    return argv[argv.index(name) + 1] if name in argv else default


argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
if not argv:
    fail("usage: blender -b --python blender_check.py -- FILE --animation NAME --audio-seconds S --times T,...")
path = argv[0]
animation = option(argv, "--animation", "promanim")
schedule_path = option(argv, "--schedule")
if not schedule_path:
    fail("--schedule S.json (from --schedule-out) is required: it gives the audio's duration")
with open(schedule_path) as f:
    audio_s = json.load(f)["duration_s"]
# Sampled every --step seconds over the first --span seconds (three.js samples the same times).
step = float(option(argv, "--step", "0.2"))
span = min(float(option(argv, "--span", "12")), audio_s)
times = [round(i * step, 6) for i in range(int(span / step) + 1)]
bone_names = [b for b in option(argv, "--bones", "").split(",") if b]
samples_out = option(argv, "--samples-out")

bpy.ops.wm.read_factory_settings(use_empty=True)
result = bpy.ops.import_scene.gltf(filepath=path)
if "FINISHED" not in result:
    fail(path + ": the glTF importer returned " + str(result))
scene = bpy.context.scene
fps = scene.render.fps / scene.render.fps_base

# The glTF importer names an action after the glTF animation, with the object's name appended for
# shape-key and per-object actions ("promanim_Face"); the armature's action carries the plain name or
# "<animation>_<armature>".
def is_ours(action):
    return action is not None and (action.name == animation or action.name.startswith(animation + "_"))


armatures = [ob for ob in bpy.data.objects if ob.type == "ARMATURE"]
if not armatures:
    fail(path + ": no armature after import")
checked_armature = None
for ob in armatures:
    active = ob.animation_data.action if ob.animation_data else None
    if active is None:
        continue
    if not is_ours(active):
        fail("armature %s plays %r, not the %r animation" % (ob.name, active.name, animation))
    checked_armature = ob
if checked_armature is None:
    fail("no armature has an active action: pressing play shows nothing")

face_meshes = []
for ob in bpy.data.objects:
    if ob.type != "MESH" or not ob.data.shape_keys:
        continue
    keys = ob.data.shape_keys
    stashed = [s.action.name for t in (keys.animation_data.nla_tracks if keys.animation_data else []) for s in t.strips]
    active = keys.animation_data.action if keys.animation_data else None
    ours_stashed = any(name == animation or name.startswith(animation + "_") for name in stashed)
    if active is None and ours_stashed:
        fail("mesh %s: the %r shape-key action is only an NLA strip, not the active action" % (ob.name, animation))
    if active is not None and not is_ours(active):
        fail("mesh %s: shape keys play %r, not the %r animation" % (ob.name, active.name, animation))
    if active is not None:
        face_meshes.append(ob)
if not face_meshes:
    fail("no mesh plays the %r animation on its shape keys" % animation)

ours = [a for a in bpy.data.actions if is_ours(a)]
last_frame = max(a.frame_range[1] for a in ours)
first_frame = min(a.frame_range[0] for a in ours)
if first_frame > 0.5:
    fail("the animation starts at frame %g, not at the start of the audio" % first_frame)
if last_frame / fps + 1.0 / fps < audio_s:
    fail("the animation ends at %.3f s (frame %g at %g fps) but the audio lasts %.3f s" %
         (last_frame / fps, last_frame, fps, audio_s))
# The scene's play range is what the timeline plays.
if scene.frame_end / fps + 1.0 / fps < audio_s:
    print("blender_check: note: the scene range ends at frame %d (%.3f s), the audio at %.3f s" %
          (scene.frame_end, scene.frame_end / fps, audio_s))


def to_gltf(v):
    # Blender is Z-up, glTF Y-up: the importer maps glTF (x, y, z) to Blender (x, -z, y).
    return [v[0], v[2], -v[1]]


def quat_to_gltf(q):
    # The same change of basis applied to a rotation: axis mapped as a vector, angle unchanged.
    return [q.x, q.z, -q.y, q.w]


def pose_bone(name):
    for ob in armatures:
        if name in ob.pose.bones:
            return ob, ob.pose.bones[name]
    return None, None


reference = {}
samples = []
for t in times:
    frame = t * fps
    scene.frame_set(int(math.floor(frame)), subframe=frame - math.floor(frame))
    row = {"t": t, "bones": {}, "weights": {}}
    for name in bone_names:
        ob, pb = pose_bone(name)
        if pb is None:
            fail("bone %s is not in the imported armature" % name)
        world = ob.matrix_world @ pb.matrix
        rotation = world.to_quaternion()
        if name not in reference:
            reference[name] = rotation.copy()
        relative = rotation @ reference[name].inverted()
        row["bones"][name] = {"position": to_gltf(world.to_translation()), "rotation_from_first": quat_to_gltf(relative)}
    for ob in face_meshes:
        for key in ob.data.shape_keys.key_blocks[1:]:
            row["weights"][ob.name + ":" + key.name] = key.value
    samples.append(row)


def spread(values):
    return max(values) - min(values) if values else 0.0


if len(samples) >= 2:
    moved = False
    for name in bone_names:
        positions = [s["bones"][name]["position"] for s in samples]
        angles = [2 * math.degrees(math.acos(min(1.0, abs(s["bones"][name]["rotation_from_first"][3])))) for s in samples]
        if spread([p[0] for p in positions]) + spread([p[1] for p in positions]) > 1e-3 or max(angles) > 0.5:
            moved = True
    if not moved:
        fail("no bone of %s moves between the sampled times" % ",".join(bone_names))
    keys = samples[0]["weights"].keys()
    if not any(spread([s["weights"][k] for s in samples]) > 0.05 for k in keys):
        fail("no shape key changes between the sampled times")

report = {"file": path, "fps": fps, "audio_s": audio_s, "scene_frame_end": scene.frame_end, "frame_range": [first_frame, last_frame],
          "armature_action": checked_armature.animation_data.action.name,
          "shape_key_actions": {ob.name: ob.data.shape_keys.animation_data.action.name for ob in face_meshes},
          "samples": samples}
if samples_out:
    with open(samples_out, "w") as f:
        json.dump(report, f, indent=1)
print("blender_check: ok: %s plays %r on %s and on the shape keys of %s, frames %g-%g at %g fps (audio %.3f s)" %
      (path, animation, checked_armature.name, ", ".join(ob.name for ob in face_meshes), first_frame, last_frame, fps,
       audio_s))
