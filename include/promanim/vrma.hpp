// VRM animation output (VRMC_vrm_animation 1.0, a `.vrma` glTF binary): the baked motion of a VRM avatar
// retargeted to VRM's normalized humanoid, so any VRM (0.x or 1.0) can play it. Humanoid bones by VRM 1.0
// name, each a node of the file with an identity rest rotation: a bone's rotation track is its rotation
// in the normalized T-pose space (world-aligned rest, the character facing +Z), the hips also translate;
// expressions are nodes whose translation x is the weight; the look-at is a node whose rotation is the
// eyes' yaw and pitch.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "promanim/bake.hpp"
#include "promanim/profile.hpp"
#include "promanim/rig.hpp"
#include "promanim/rig_map.hpp"
#include "promanim/tracks.hpp"

namespace promanim {

// Whether a path names a VRM animation file (extension .vrma, any case).
bool is_vrma_path(const std::filesystem::path& path);

// The rig's VRM data when the rig is a VRM avatar (0.x or 1.0) with a humanoid that has hips; otherwise
// throws Error(Rig) naming the file: a .vrma stores rotations in VRM's normalized T-pose space, which
// needs the T-pose rest VRM requires of an avatar, and promanim does not retarget other bind poses.
VrmInfo require_vrm_avatar(const RigDocument& doc);

struct VrmaStats {
    std::size_t bytes_written = 0;
    std::size_t bones = 0;        // humanoid bones in the file
    std::size_t expressions = 0;  // expression nodes
    std::size_t keys = 0;         // keys after reduction, over every channel
};

// `tracks` is the bake of the rig's nodes (per frame or reduced: values between keys are interpolated),
// `face` the schedule's face roles (bake_face_curves). Expression weights come from the roles through
// the profile's controllers: a role whose morph target an expression of the avatar binds drives that
// expression (scaled by controller max / bind weight); the gaze drives the look-at. The new channels are
// key-reduced with profile.bake. Written atomically; throws Error(Output).
VrmaStats write_vrma(const RigDocument& doc, const VrmInfo& vrm, const Tracks& tracks, const FaceCurves& face,
                     const Profile& profile, const std::filesystem::path& output);

}  // namespace promanim
