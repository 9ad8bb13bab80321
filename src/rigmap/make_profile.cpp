// Writes a starting profile from a RigMap: face controllers, the character sets' clips and masks
// (section 4: head, body, arms, legs), gaze, and "$notes" for everything that could not be mapped.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <optional>
#include <set>

#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#include "motion/pose.hpp"
#include "promanim/character_set.hpp"
#include "promanim/motion.hpp"
#include "promanim/rig_map.hpp"

namespace promanim {

namespace {

using json = nlohmann::ordered_json;

// What a clip's name says: a character set, not a gesture at all (locomotion, idle, a pose), or nothing.
struct NameSays {
    bool gesture = true;
    std::optional<CharacterSet> set;
};

std::vector<std::string> clip_words(const std::string& name) {
    std::vector<std::string> words;
    std::string cur;
    for (std::size_t i = 0; i < name.size(); ++i) {
        const auto c = static_cast<unsigned char>(name[i]);
        const bool sep = !std::isalnum(c);
        const bool camel = !cur.empty() && std::isupper(c) && std::islower(static_cast<unsigned char>(cur.back()));
        if ((sep || camel) && !cur.empty()) {
            words.push_back(cur);
            cur.clear();
        }
        if (!sep) cur.push_back(static_cast<char>(std::tolower(c)));
    }
    if (!cur.empty()) words.push_back(cur);
    return words;
}

// The set a clip's name asks for: the first word that names one ("arms_head_scratch" -> arms).
NameSays set_by_name(const std::string& clip) {
    static const std::pair<NameSays, std::vector<std::string>> kWords[] = {
        {{false, {}}, {"walk", "walking", "run", "running", "jump", "jumping", "death", "die", "dead", "dance", "dancing",
                     "sit", "sitting", "stand", "standing", "idle", "attack", "punch", "fall", "crouch", "swim", "fly",
                     "tpose", "pose", "bind"}},
        {{true, CharacterSet::head}, {"yes", "no", "nod", "nodding", "shake", "head", "tilt", "headnod", "headshake"}},
        {{true, CharacterSet::arms}, {"wave", "waving", "thumbs", "thumb", "arm", "arms", "hand", "hands", "beat", "point", "pointing",
                     "gesture", "clap", "shrug", "scratch"}},
        {{true, CharacterSet::legs}, {"step", "foot", "feet", "leg", "legs", "stance", "weight"}},
        {{true, CharacterSet::body}, {"lean", "shift", "body", "torso", "sway", "posture", "bow"}},
    };
    // A rest or reference pose is never a gesture, whatever set its name starts with.
    for (const std::string& w : clip_words(clip))
        if (w == "pose" || w == "initial" || w == "tpose" || w == "rest" || w == "bind" || w == "reference")
            return {false, {}};
    for (const std::string& w : clip_words(clip))
        for (const auto& [says, words] : kWords)
            if (std::find(words.begin(), words.end(), w) != words.end()) return says;
    return {};
}

// How far a channel moves within the clip: the largest rotation (deg) from its first key, or the
// largest translation from its first key relative to the node's rest offset from its parent.
bool channel_moves(const Rig& rig, const ClipChannel& ch) {
    if (ch.times.size() < 2 || ch.components == 0) return false;
    const std::size_t keys = ch.values.size() / ch.components;
    if (ch.path == TrackPath::Rotation && ch.components == 4) {
        const glm::quat q0(ch.values[3], ch.values[0], ch.values[1], ch.values[2]);
        for (std::size_t k = 1; k < keys; ++k) {
            const float* v = &ch.values[k * 4];
            const float d = std::abs(glm::dot(glm::normalize(q0), glm::normalize(glm::quat(v[3], v[0], v[1], v[2]))));
            if (2.0 * std::acos(std::min(1.0f, d)) > glm::radians(3.0)) return true;
        }
    } else if (ch.path == TrackPath::Translation && ch.components == 3) {
        const float scale = std::max(1e-6f, glm::length(rig.nodes[static_cast<std::size_t>(ch.node)].translation));
        for (std::size_t k = 1; k < keys; ++k) {
            const glm::vec3 d(ch.values[k * 3] - ch.values[0], ch.values[k * 3 + 1] - ch.values[1],
                              ch.values[k * 3 + 2] - ch.values[2]);
            if (glm::length(d) > 0.05f * scale) return true;
        }
    }
    return false;
}

double quat_angle_deg(const float* a, const float* b) {
    const float d = std::abs(glm::dot(glm::normalize(glm::quat(a[3], a[0], a[1], a[2])),
                                      glm::normalize(glm::quat(b[3], b[0], b[1], b[2]))));
    return glm::degrees(2.0 * std::acos(std::min(1.0f, d)));
}

// Limits of an idle recognised by its motion (docs/rigs.md "Idle clips"): it loops, it moves little,
// it holds the whole body, and it stands.
constexpr double kIdleLoopDeg = 3.0;   // every mapped joint's last key within this of its first
constexpr double kIdleMoveDeg = 15.0;  // no mapped joint turns further than this from its first key
constexpr double kIdleMinMoveDeg = 0.5;  // and some joint turns at least this (else it is a held pose)
constexpr double kIdleMinDuration_s = 1.0;
constexpr double kIdleLegDeg = 25.0;   // standing: the legs within this of their bind directions

// Whether a clip is an idle by its motion, whatever its name: it loops (the last key of every mapped
// joint's rotation is its first), moves little (breathing, a sway, a glance: no mapped joint turns more
// than 15 deg), keys the head, the torso and both arms (the whole body, not a gesture of one set), and
// stands (its legs, where mapped and keyed, within 25 deg of their bind directions: a sitting or lying
// loop is not a base for standing gestures). Returns why not, or "" when it is one.
std::string why_not_idle_by_motion(const Rig& rig, const RigMap& map, const RigClip& clip) {
    if (clip.duration_s < kIdleMinDuration_s) return "shorter than 1 s";
    std::set<int> roles;
    for (int n : map.roles)
        if (n >= 0) roles.insert(n);
    std::set<int> keyed;
    double largest = 0.0;
    for (const ClipChannel& ch : clip.channels) {
        if (ch.path != TrackPath::Rotation || ch.components != 4 || ch.values.size() < 4 || !roles.count(ch.node)) continue;
        keyed.insert(ch.node);
        const std::size_t keys = ch.values.size() / 4;
        if (quat_angle_deg(&ch.values[0], &ch.values[(keys - 1) * 4]) > kIdleLoopDeg) return "does not loop";
        for (std::size_t k = 1; k < keys; ++k) {
            const double turn = quat_angle_deg(&ch.values[0], &ch.values[k * 4]);
            if (turn > kIdleMoveDeg) return "moves too far for an idle";
            largest = std::max(largest, turn);
        }
    }
    if (largest < kIdleMinMoveDeg) return "does not move (a held pose)";
    auto keys_any = [&](std::initializer_list<Role> rs) {
        for (Role r : rs)
            if (map.node(r) >= 0 && keyed.count(map.node(r))) return true;
        return false;
    };
    if (!keys_any({Role::Head, Role::Neck}) || !keys_any({Role::Hips, Role::Spine, Role::Chest}) ||
        !keys_any({Role::UpperArmL, Role::LowerArmL}) || !keys_any({Role::UpperArmR, Role::LowerArmR}))
        return "does not hold the whole body";
    motion::Pose first(rig);
    for (const ClipChannel& ch : clip.channels)
        if (ch.path == TrackPath::Rotation && ch.values.size() >= 4)
            first.set_local(ch.node, glm::normalize(glm::quat(ch.values[3], ch.values[0], ch.values[1], ch.values[2])));
    const motion::Pose bind(rig);
    for (auto [upper, lower] : {std::pair{Role::UpperLegL, Role::LowerLegL}, {Role::UpperLegR, Role::LowerLegR},
                                {Role::LowerLegL, Role::FootL}, {Role::LowerLegR, Role::FootR}}) {
        const int a = map.node(upper), b = map.node(lower);
        if (a < 0 || b < 0) continue;
        const glm::vec3 now = first.world_position(b) - first.world_position(a);
        const glm::vec3 was = bind.world_position(b) - bind.world_position(a);
        const float denom = glm::length(now) * glm::length(was);
        if (denom <= 0.0f) continue;
        if (glm::degrees(std::acos(std::clamp(glm::dot(now, was) / denom, -1.0f, 1.0f))) > kIdleLegDeg)
            return "does not stand";
    }
    return "";
}

void add_descendant_joints(const Rig& rig, int n, std::vector<int>& out) {
    for (int c : rig.nodes[static_cast<std::size_t>(n)].children)
        if (rig.nodes[static_cast<std::size_t>(c)].is_joint) {
            out.push_back(c);
            add_descendant_joints(rig, c, out);
        }
}

json controller_json(const FaceRole& role) {
    if (role.channels.empty()) return nullptr;
    json list = json::array();
    for (const FaceChannel& c : role.channels) {
        json j = json::object();
        if (c.kind == FaceChannel::Kind::Morph) {
            j["morph"] = c.target;
            j["max"] = std::round(c.max * 1000.0) / 1000.0;
        } else {
            j["node"] = c.target;
            j["channel"] = "rotation";
            j["axis"] = json::array({c.axis[0], c.axis[1], c.axis[2]});
            j["min"] = 0.0;
            j["max"] = c.max;
        }
        list.push_back(j);
    }
    return list.size() == 1 ? list[0] : list;
}

}  // namespace

std::string make_profile_json(const Rig& rig, const RigMap& map, const std::string& rig_file) {
    std::vector<std::string> notes = map.notes;
    // Every mapped node can be named: by its name, or "#index" where the name is missing or repeated.
    auto nameable = [&rig](int n) { return n >= 0 && static_cast<std::size_t>(n) < rig.nodes.size(); };
    auto name_of = [&rig](int n) { return rig.node_reference(n); };

    json root = json::object();
    root["$comment"] = "Generated by `promanim init-profile` from " + rig_file +
                       ". Edit freely: keys not listed keep the defaults of profiles/reference.json (docs/profile.md); "
                       "keys starting with '$' are comments.";
    root["$conventions"] = map.conventions;
    json roles = json::object();
    for (std::size_t r = 0; r < kRoleCount; ++r) {
        const int n = map.roles[r];
        if (n < 0) {
            roles[to_string(static_cast<Role>(r))] = "not mapped";
            continue;
        }
        const std::string& name = rig.nodes[static_cast<std::size_t>(n)].name;
        const std::string ref = name_of(n);
        roles[to_string(static_cast<Role>(r))] =
            (ref == name ? name : ref + (name.empty() ? "" : " \"" + name + "\"")) + " (" + map.how[r] + ")";
    }
    root["$roles"] = roles;
    root["version"] = 1;
    root["animation"] = {{"name", "promanim"}};

    json controllers = json::object();
    for (const FaceRole& f : map.face) {
        if (!f.source.empty()) controllers["$" + f.key] = f.source + (f.fallback ? " (fallback)" : "");
        controllers[f.key] = controller_json(f);
    }
    root["controllers"] = controllers;

    // Masks from the role map (section 4's character sets).
    constexpr std::size_t kSets = kCharacterSetCount;
    std::vector<int> masks[kSets];
    auto add_roles = [&](CharacterSet s, std::initializer_list<Role> rs) {
        for (Role r : rs)
            if (const int n = map.node(r); n >= 0) masks[index_of(s)].push_back(n);
    };
    add_roles(CharacterSet::head, {Role::Neck, Role::Head});
    add_roles(CharacterSet::body, {Role::Hips, Role::Spine, Role::Chest});
    add_roles(CharacterSet::arms, {Role::ShoulderL, Role::UpperArmL, Role::LowerArmL, Role::HandL, Role::ShoulderR,
                          Role::UpperArmR, Role::LowerArmR, Role::HandR});
    add_roles(CharacterSet::legs, {Role::UpperLegL, Role::LowerLegL, Role::FootL, Role::UpperLegR, Role::LowerLegR, Role::FootR});
    // Fingers move with the arms (a wave, a thumbs-up): every joint below the hand, or below the
    // forearm when no hand joint is mapped.
    for (const auto& [hand, fore] : {std::pair{Role::HandL, Role::LowerArmL}, {Role::HandR, Role::LowerArmR}}) {
        const int from = map.node(hand) >= 0 ? map.node(hand) : map.node(fore);
        if (from >= 0) add_descendant_joints(rig, from, masks[index_of(CharacterSet::arms)]);
    }
    std::vector<std::string> mask_names[kSets];
    std::set<int> in_set[kSets];
    for (std::size_t s = 0; s < kSets; ++s) {
        std::set<int> seen;
        for (int n : masks[s])
            if (seen.insert(n).second && nameable(n)) {
                mask_names[s].push_back(name_of(n));
                in_set[s].insert(n);
            }
    }

    std::vector<std::string> clips[kSets];
    const bool humanoid = is_humanoid(rig, map);
    std::vector<const RigClip*> motion_idles;  // clips whose name says no set and whose motion is an idle's
    for (const RigClip& clip : rig.clips) {
        const std::string label = "clip \"" + clip.name + "\"";
        if (clip.name.empty()) {
            notes.push_back("an unnamed clip cannot be named by a profile: not assigned");
            continue;
        }
        if (rig.find_clip(clip.name) != static_cast<int>(&clip - rig.clips.data())) {
            notes.push_back(label + ": another clip has the same name and comes first: not assigned");
            continue;
        }
        if (clip.unavailable_reason) {
            notes.push_back(label + " cannot be sampled (" + *clip.unavailable_reason + "): not assigned");
            continue;
        }
        bool moves[kSets] = {false, false, false, false};
        for (const ClipChannel& ch : clip.channels) {
            if (ch.path == TrackPath::Weights || !channel_moves(rig, ch)) continue;
            for (std::size_t s = 0; s < kSets; ++s)
                if (in_set[s].count(ch.node)) moves[s] = true;
        }
        const int moved = moves[0] + moves[1] + moves[2] + moves[3];
        const NameSays by_name = set_by_name(clip.name);
        CharacterSet chosen = CharacterSet::head;
        if (!by_name.gesture) {
            notes.push_back(label + ": a locomotion, idle or whole-body action by its name: not assigned to a set");
            continue;
        }
        if (!by_name.set && humanoid && why_not_idle_by_motion(rig, map, clip).empty()) {
            notes.push_back(label + ": an idle by its motion (it loops, moves little and holds the whole standing body): "
                                    "not assigned to a set");
            motion_idles.push_back(&clip);
            continue;
        }
        if (by_name.set) {
            const std::string name = to_string(*by_name.set);
            if (mask_names[index_of(*by_name.set)].empty()) {
                notes.push_back(label + " is a " + name + " clip by its name, but no " + name +
                                " joints are mapped: not assigned");
                continue;
            }
            if (!moves[index_of(*by_name.set)]) {
                notes.push_back(label + " is a " + name + " clip by its name but does not move the " + name +
                                " joints: not assigned");
                continue;
            }
            chosen = *by_name.set;
        } else if (moved == 1) {
            for (const CharacterSetInfo& set : character_sets())
                if (moves[index_of(set.set)]) chosen = set.set;
        } else {
            notes.push_back(label + (moved == 0 ? ": moves none of the mapped joints" : ": moves several character sets (whole body)") +
                            "; its name does not say which set: not assigned");
            continue;
        }
        clips[index_of(chosen)].push_back(clip.name);
    }

    json gestures = json::object();
    for (const CharacterSetInfo& info : character_sets()) {
        const std::size_t s = index_of(info.set);
        const char* name = info.name;
        json set = json::object();
        if (!clips[s].empty()) set["$clips"] = "assigned by clip name and the joints each clip moves";
        set["clips"] = clips[s];
        if (!mask_names[s].empty()) set["$nodes"] = "mask from the role map";
        set["nodes"] = mask_names[s];
        if (clips[s].empty())
            notes.push_back(std::string("gestures.") + name + ".clips is empty: no clip of the rig fits this set" +
                            (is_humanoid(rig, map) ? " (the built-in gesture library plays)"
                             : info.set == CharacterSet::head ? " (no head nods: add head clips to the rig, or list them here)"
                                              : ""));
        gestures[name] = set;
    }
    root["gestures"] = gestures;

    // The base layer: a humanoid stands in a relaxed pose computed from the role map (or loops its own
    // idle clip, when it has one that can be sampled), breathes and sways; gestures layer on it.
    json base = json::object();
    std::string idle, idle_note, idle_how;
    // Candidates: clips whose name says idle first, then clips that are idles by their motion (any name).
    std::vector<std::pair<const RigClip*, bool>> candidates;  // (clip, named idle)
    for (const RigClip& clip : rig.clips) {
        if (!humanoid || clip.unavailable_reason || clip.duration_s <= 0.0 ||
            rig.find_clip(clip.name) != static_cast<int>(&clip - rig.clips.data()))
            continue;
        const std::vector<std::string> words = clip_words(clip.name);
        if (std::find(words.begin(), words.end(), "idle") != words.end()) candidates.emplace_back(&clip, true);
    }
    for (const RigClip* clip : motion_idles) candidates.emplace_back(clip, false);
    for (const auto& [clip, named] : candidates) {
        // Proposed only when it stands relaxed: its upper arms within 20 deg of straight down at its
        // first frame (an idle with the arms out would bring the T or A of the bind pose back).
        motion::Pose first(rig);
        for (const ClipChannel& ch : clip->channels)
            if (ch.path == TrackPath::Rotation && ch.values.size() >= 4)
                first.set_local(ch.node, glm::normalize(glm::quat(ch.values[3], ch.values[0], ch.values[1], ch.values[2])));
        double worst = 0.0;
        for (auto [upper, lower] : {std::pair{Role::UpperArmL, Role::LowerArmL}, {Role::UpperArmR, Role::LowerArmR}}) {
            const glm::vec3 arm = glm::normalize(first.world_position(map.node(lower)) - first.world_position(map.node(upper)));
            worst = std::max(worst, glm::degrees(std::acos(std::clamp(-arm.y, -1.0f, 1.0f))) * 1.0);
        }
        if (worst <= 20.0) {
            idle = clip->name;
            idle_how = named ? "by its name" : "by its motion: it loops, moves little and holds the whole standing body";
            break;
        }
        if (idle_note.empty())
            idle_note = "clip \"" + clip->name + "\" is an idle " + (named ? "by its name" : "by its motion") +
                        ", but its arms are " + std::to_string(static_cast<int>(std::lround(worst))) +
                        " deg from hanging down: the computed pose is the base (set base.idle_clip to loop it instead)";
    }
    if (!idle_note.empty() && idle.empty()) notes.push_back("base.idle_clip: " + idle_note);
    base["$enabled"] = humanoid ? "a humanoid: relaxed standing pose, breathing and sway under every gesture"
                                : "not a humanoid (no head and two arms mapped): the rest pose stays";
    base["enabled"] = humanoid;
    if (!idle.empty()) {
        base["$idle_clip"] = "the rig's idle clip (" + idle_how + ") loops as the base (\"\" = the computed pose)";
        base["idle_clip"] = idle;
    } else {
        if (!idle_note.empty()) base["$idle_clip"] = idle_note;
        base["idle_clip"] = "";
    }
    const BaseParams defaults;
    base["arm_out_deg"] = defaults.arm_out_deg;
    base["elbow_bend_deg"] = defaults.elbow_bend_deg;
    base["breaths_per_min"] = defaults.breaths_per_min;
    base["sway_deg"] = defaults.sway_deg;
    root["base"] = base;
    if (humanoid)
        for (const CharacterSetInfo& info : character_sets()) {
            const std::size_t s = index_of(info.set);
            json& set = root["gestures"][info.name];
            set["$library"] = clips[s].empty() ? "no clip of the rig fits: the built-in gesture library plays"
                                               : "the rig's clips play; \"mix\" adds the built-in library's";
            set["library"] = "auto";
            // Arm gestures at 45 % of the level 2-3 vowels keep the library's 0.75 s beats to about a
            // third of the speech; longer clips of the rig get a proportionally lower frequency, so the
            // base pose shows between gestures either way.
            if (info.set == CharacterSet::arms) {
                double total = 0.0;
                for (const std::string& c : clips[s]) total += rig.clips[static_cast<std::size_t>(rig.find_clip(c))].duration_s;
                const double mean = clips[s].empty() ? 0.75 : total / static_cast<double>(clips[s].size());
                set["$frequency"] = "arm gestures on about a third of the speech: 0.45 x 0.75 s / the mean clip length";
                set["frequency"] = std::round(100.0 * 0.45 * std::min(1.0, 0.75 / std::max(mean, 0.1))) / 100.0;
            }
        }

    json gaze = json::object();
    json eyes = json::array();
    for (Role r : {Role::EyeL, Role::EyeR})
        if (const int n = map.node(r); nameable(n)) eyes.push_back(name_of(n));
    gaze["eyes"] = eyes;
    if (nameable(map.node(Role::Head))) gaze["head_node"] = name_of(map.node(Role::Head));
    else notes.push_back("gaze.head_node: no head joint mapped; the head does not join gaze shifts");
    gaze["$forward"] = map.vrm_version == 0 ? "VRM 0.x characters face -Z" : "glTF characters face +Z";
    gaze["forward"] = json::array({0.0, 0.0, map.vrm_version == 0 ? -1.0 : 1.0});
    const bool looks = driven_face(map, "look_up") || driven_face(map, "look_down") || driven_face(map, "look_left") ||
                       driven_face(map, "look_right");
    if (eyes.empty() && !looks) gaze["$enabled"] = "nothing turns the eyes on this rig (no eye joints, no look shapes)";
    root["gaze"] = gaze;

    json ordered = json::object();
    for (const auto& item : root.items()) {
        ordered[item.key()] = item.value();
        if (item.key() == "$roles") ordered["$notes"] = notes;
    }
    return ordered.dump(2) + "\n";
}

}  // namespace promanim
