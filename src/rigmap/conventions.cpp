// Naming conventions of rigs made by other tools: Mixamo (`mixamorig:` namespace), 3ds Max Biped /
// Rocketbox (`Bip01 L UpperArm`), VRoid (`J_Bip_L_UpperArm`), Blender (`.L/.R`, `_L/_R`, `.l/.r`),
// plain words ("Left elbow"), and the VRM extension's humanoid bones and expressions.
#include <algorithm>
#include <cctype>
#include <set>
#include <utility>

#include "gltf/gltf_source.hpp"
#include "promanim/rig_map.hpp"

namespace promanim {

namespace {

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

bool starts_with_ci(const std::string& s, const std::string& prefix) {
    return s.size() >= prefix.size() && lower(s.substr(0, prefix.size())) == prefix;
}

bool is_separator(char c) { return c == ' ' || c == '_' || c == '.' || c == '-' || c == ':' || c == '|'; }

// Words of a name: split at separators, lower-to-upper case changes ("UpperArm") and digit runs.
std::vector<std::string> words_of(const std::string& s) {
    std::vector<std::string> words;
    std::string cur;
    auto flush = [&] {
        if (!cur.empty()) words.push_back(cur);
        cur.clear();
    };
    for (std::size_t i = 0; i < s.size(); ++i) {
        const auto c = static_cast<unsigned char>(s[i]);
        if (is_separator(s[i])) {
            flush();
            continue;
        }
        if (!cur.empty()) {
            const auto p = static_cast<unsigned char>(cur.back());
            const bool camel = std::isupper(c) && std::islower(p);
            const bool digit_edge = (std::isdigit(c) != 0) != (std::isdigit(p) != 0);
            if (camel || digit_edge) flush();
        }
        cur.push_back(s[i]);
    }
    flush();
    return words;
}

}  // namespace

const char* to_string(Role role) {
    static constexpr const char* kNames[kRoleCount] = {
        "hips", "spine", "chest", "neck", "head", "jaw", "eye_l", "eye_r",
        "shoulder_l", "upper_arm_l", "lower_arm_l", "hand_l", "shoulder_r", "upper_arm_r", "lower_arm_r", "hand_r",
        "upper_leg_l", "lower_leg_l", "foot_l", "upper_leg_r", "lower_leg_r", "foot_r", "eyelid_l", "eyelid_r"};
    const auto i = static_cast<std::size_t>(role);
    return i < kRoleCount ? kNames[i] : "?";
}

JointName parse_joint_name(const std::string& original) {
    JointName out;
    std::string s = original;
    // Namespaces: Mixamo's "mixamorig:" (or "mixamorig1:"), Maya/FBX "Character1:".
    if (const auto colon = s.rfind(':'); colon != std::string::npos) {
        if (starts_with_ci(s, "mixamorig")) out.convention = "Mixamo (mixamorig: prefix)";
        else out.convention = "namespace prefix (" + s.substr(0, colon + 1) + ")";
        s = s.substr(colon + 1);
    }
    const std::string ls = lower(s);
    if (ls.ends_with("_end") || ls.ends_with(".end") || ls.ends_with("end_") || ls == "end") out.end_bone = true;
    // Tool prefixes that carry no meaning for the role.
    if (starts_with_ci(s, "bip") && s.size() > 3 && std::isdigit(static_cast<unsigned char>(s[3]))) {
        std::size_t i = 3;
        while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
        s = s.substr(i);
        out.convention = "3ds Max Biped / Rocketbox (Bip01 ...)";
    } else if (starts_with_ci(s, "j_bip_") || starts_with_ci(s, "j_adj_") || starts_with_ci(s, "j_sec_")) {
        s = s.substr(6);
        out.convention = "VRoid (J_Bip_)";
    } else if (starts_with_ci(s, "def-") || starts_with_ci(s, "def_") || starts_with_ci(s, "org-")) {
        s = s.substr(4);
        out.convention = "Blender Rigify (DEF-)";
    } else if (starts_with_ci(s, "cc_base_")) {
        s = s.substr(8);
        out.convention = "Character Creator (CC_Base_)";
    } else if (starts_with_ci(s, "b_")) {
        s = s.substr(2);
    }
    // Exporter suffixes ("upper_arm.l_Armature").
    if (lower(s).ends_with("_armature")) s = s.substr(0, s.size() - 9);

    std::vector<std::string> words = words_of(s);
    // A trailing pure number after a separator is an exporter index ("b_Spine01_02": the 02), unless
    // it is the only number ("Spine1").
    int numbers = 0;
    for (const std::string& w : words) numbers += std::isdigit(static_cast<unsigned char>(w[0])) != 0;
    if (numbers >= 2 && std::isdigit(static_cast<unsigned char>(words.back()[0]))) words.pop_back();
    for (std::size_t i = 0; i < words.size(); ++i) {
        const std::string w = lower(words[i]);
        if (w == "l" || w == "left") {
            if (!out.side) out.side = 'L';
            if (out.convention.empty() && w == "l" && i > 0) {
                const std::size_t at = original.rfind(words[i]);
                if (at != std::string::npos && at > 0)
                    out.convention = std::string("Blender ") + original[at - 1] + words[i] + "/" + original[at - 1] +
                                     (words[i] == "L" ? "R" : "r") + " suffix";
            }
            continue;
        }
        if (w == "r" || w == "right") {
            if (!out.side) out.side = 'R';
            continue;
        }
        if (std::isdigit(static_cast<unsigned char>(w[0]))) {
            out.number = std::stoi(w.substr(0, 6));
            continue;
        }
        out.stem += w;
    }
    if (out.convention.empty() && original.find(' ') != std::string::npos) out.convention = "words with spaces";
    return out;
}

Role role_of_joint_name(const JointName& n) {
    if (n.end_bone || n.stem.empty()) return Role::Count;
    const std::string& s = n.stem;
    auto any = [&s](std::initializer_list<const char*> list) {
        return std::any_of(list.begin(), list.end(), [&s](const char* w) { return s == w; });
    };
    auto sided = [&n](Role l, Role r) { return n.side == 'L' ? l : n.side == 'R' ? r : Role::Count; };
    if (!n.side) {
        if (any({"hips", "hip", "pelvis"})) return Role::Hips;
        if (any({"spine", "abdomen", "tummy", "waist", "belly", "spinelower", "lowerspine"})) return Role::Spine;
        if (any({"chest", "upperchest", "torso", "ribcage", "thorax", "spineupper", "upperspine"})) return Role::Chest;
        if (any({"neck", "necklower"})) return Role::Neck;
        if (any({"head"})) return Role::Head;
        if (any({"jaw", "lowerjaw", "jawbone", "mandible", "mjaw", "jawroot"})) return Role::Jaw;
        return Role::Count;
    }
    if (any({"eye", "eyeball", "eyeroot"})) return sided(Role::EyeL, Role::EyeR);
    if (any({"eyelid", "lid", "upperlid", "eyelidupper", "uppereyelid", "lidupper"}))
        return sided(Role::EyelidL, Role::EyelidR);
    if (any({"shoulder", "clavicle", "collar", "collarbone"})) return sided(Role::ShoulderL, Role::ShoulderR);
    if (any({"upperarm", "arm", "uparm", "humerus", "armupper"})) return sided(Role::UpperArmL, Role::UpperArmR);
    if (any({"lowerarm", "forearm", "elbow", "lowarm", "loarm", "armlower"}))
        return sided(Role::LowerArmL, Role::LowerArmR);
    if (any({"hand", "wrist"})) return sided(Role::HandL, Role::HandR);
    if (any({"upperleg", "thigh", "upleg", "legupper", "hip"})) return sided(Role::UpperLegL, Role::UpperLegR);
    if (any({"lowerleg", "shin", "calf", "knee", "leglower", "lowleg"})) return sided(Role::LowerLegL, Role::LowerLegR);
    if (any({"leg"})) return sided(Role::UpperLegL, Role::UpperLegR);  // map_rig splits upper/lower
    if (any({"foot", "ankle"})) return sided(Role::FootL, Role::FootR);
    return Role::Count;
}

std::string face_key(const std::string& name) {
    std::string s = name;
    // Exporter prefixes: Maya blend shape nodes ("blendShape1.jawOpen"), "BS_", "Key_".
    if (starts_with_ci(s, "blendshape")) {
        if (const auto dot = s.find('.'); dot != std::string::npos) s = s.substr(dot + 1);
    }
    for (const char* p : {"bs_", "key_", "shape_"})
        if (starts_with_ci(s, p) && s.size() > std::char_traits<char>::length(p)) s = s.substr(std::char_traits<char>::length(p));
    char side = 0;
    std::string base = s;
    const std::string ls = lower(s);
    if (ls.size() > 4 && ls.ends_with("left")) {
        side = 'l';
        base = s.substr(0, s.size() - 4);
    } else if (ls.size() > 5 && ls.ends_with("right")) {
        side = 'r';
        base = s.substr(0, s.size() - 5);
    } else if (s.size() > 2) {
        const char last = s.back(), prev = s[s.size() - 2];
        const bool side_letter = last == 'L' || last == 'R' || last == 'l' || last == 'r';
        // "eyeBlink_L", "blink.l" (separator before the letter) or "eyeBlinkL" (camel-case capital).
        if (side_letter && (is_separator(prev) || (std::isupper(static_cast<unsigned char>(last)) &&
                                                   std::islower(static_cast<unsigned char>(prev))))) {
            side = static_cast<char>(std::tolower(static_cast<unsigned char>(last)));
            base = s.substr(0, s.size() - 1);
        }
    }
    std::string key;
    for (char c : base)
        if (!is_separator(c)) key.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
    // Prefix spellings: "left_blink", "Left eye blink".
    if (!side) {
        if (key.starts_with("left") && key.size() > 4) {
            side = 'l';
            key = key.substr(4);
        } else if (key.starts_with("right") && key.size() > 5) {
            side = 'r';
            key = key.substr(5);
        }
    }
    if (side) key += std::string("_") + side;
    return key;
}

MeshFaceNames mesh_face_names(const std::vector<std::string>& names) {
    MeshFaceNames out;
    std::vector<std::string> stripped = names;
    // Affixes every name of the mesh carries say which mesh or group the shape belongs to, not what it
    // does (Rocketbox: "h_expressions.LeyeClose_h", "h_teeth.t_MouthOpen_h"). Only with several names
    // (one name shares everything with itself), only a prefix ending in a namespace separator (". : |";
    // "Brow_Up", "Brow_Down" keep their "Brow_"), and only a suffix starting at a separator that is not
    // a side ("_L" on every name of a left-eye mesh still says left).
    std::size_t named = 0;
    for (const std::string& n : names) named += !n.empty();
    if (named >= 3) {
        const std::string* first = nullptr;
        std::size_t prefix = std::string::npos, suffix = std::string::npos;
        for (const std::string& n : names) {
            if (n.empty()) continue;
            if (!first) {
                first = &n;
                prefix = suffix = n.size();
                continue;
            }
            std::size_t p = 0;
            while (p < prefix && p < n.size() && n[p] == (*first)[p]) ++p;
            prefix = p;
            std::size_t q = 0;
            while (q < suffix && q < n.size() && n[n.size() - 1 - q] == (*first)[first->size() - 1 - q]) ++q;
            suffix = q;
        }
        // Back to the last namespace separator inside the common prefix, forward to the first
        // separator inside the common suffix.
        while (prefix > 0 && (*first)[prefix - 1] != '.' && (*first)[prefix - 1] != ':' && (*first)[prefix - 1] != '|')
            --prefix;
        std::string suf = first->substr(first->size() - suffix);
        const auto sep = std::find_if(suf.begin(), suf.end(), is_separator);
        suf = std::string(sep, suf.end());
        const std::string side = lower(suf.size() > 1 ? suf.substr(1) : std::string());
        if (suf.size() < 2 || side == "l" || side == "r" || side == "left" || side == "right") suf.clear();
        bool fits = true;
        for (const std::string& n : names)
            if (!n.empty() && n.size() < prefix + suf.size() + 1) fits = false;  // Rocketbox has "S"
        if (fits) {
            out.prefix = first->substr(0, prefix);
            out.suffix = suf;
            for (std::string& n : stripped)
                if (!n.empty()) n = n.substr(prefix, n.size() - prefix - suf.size());
        }
    }
    // Rocketbox writes the side as a leading capital ("LeyeClose", "RbrowUp"). A leading L or R is
    // read as a side only when the mesh also has the same name with the other letter ("Lips..." alone
    // stays lips), and only before a lower-case letter ("LLbrowUp", the outer brow, keeps its name).
    std::set<std::string> present(stripped.begin(), stripped.end());
    for (std::string& n : stripped) {
        if (n.size() < 3 || (n[0] != 'L' && n[0] != 'R') || !std::islower(static_cast<unsigned char>(n[1]))) continue;
        const std::string twin = std::string(1, n[0] == 'L' ? 'R' : 'L') + n.substr(1);
        if (present.count(twin)) n = n.substr(1) + "_" + n[0];
    }
    for (const std::string& n : stripped) {
        out.keys.push_back(n.empty() ? std::string() : face_key(n));
        // A secondary mesh's shape often repeats the face shape's name behind a short lower-case tag
        // of its own (Rocketbox teeth: "t_MouthOpen" for the face's "MouthOpen"; "Up_tg" is no tag).
        std::size_t word = 0;
        while (word < n.size() && std::islower(static_cast<unsigned char>(n[word]))) ++word;
        const bool tagged = word >= 1 && word <= 2 && word + 2 < n.size() && (n[word] == '_' || n[word] == '.');
        out.follower_keys.push_back(tagged ? face_key(n.substr(word + 1)) : std::string());
    }
    return out;
}

VrmInfo read_vrm_info(const RigDocument& doc) {
    using json = nlohmann::ordered_json;
    VrmInfo info;
    const json& root = doc.source().json;
    if (!root.is_object() || !root.contains("extensions") || !root["extensions"].is_object()) return info;
    const json& ext = root["extensions"];
    const Rig& rig = doc.rig();
    auto target_name = [&rig](int mesh, int index) -> std::string {
        if (mesh < 0 || static_cast<std::size_t>(mesh) >= rig.meshes.size() || index < 0) return {};
        const RigMesh& m = rig.meshes[static_cast<std::size_t>(mesh)];
        return static_cast<std::size_t>(index) < m.target_names.size() ? m.target_names[static_cast<std::size_t>(index)]
                                                                       : std::string();
    };
    auto int_of = [](const json& j, const char* key) {
        return j.is_object() && j.contains(key) && j[key].is_number_integer() ? j[key].get<int>() : -1;
    };
    auto num_of = [](const json& j, const char* key, double fallback) {
        return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : fallback;
    };
    auto str_of = [](const json& j, const char* key) {
        return j.is_object() && j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : std::string();
    };
    if (ext.contains("VRMC_vrm") && ext["VRMC_vrm"].is_object()) {
        info.version = 1;
        const json& vrm = ext["VRMC_vrm"];
        if (vrm.contains("humanoid") && vrm["humanoid"].is_object() && vrm["humanoid"].contains("humanBones") &&
            vrm["humanoid"]["humanBones"].is_object())
            for (const auto& [bone, value] : vrm["humanoid"]["humanBones"].items())
                if (const int n = int_of(value, "node"); n >= 0) info.human_bones.emplace_back(bone, n);
        if (vrm.contains("expressions") && vrm["expressions"].is_object())
            for (const char* group : {"preset", "custom"}) {
                if (!vrm["expressions"].contains(group) || !vrm["expressions"][group].is_object()) continue;
                for (const auto& [key, e] : vrm["expressions"][group].items()) {
                    VrmExpression x;
                    x.name = key;
                    if (std::string(group) == "preset") x.preset = lower(key);
                    if (e.is_object() && e.contains("morphTargetBinds") && e["morphTargetBinds"].is_array())
                        for (const json& b : e["morphTargetBinds"]) {
                            const int node = int_of(b, "node");
                            const int mesh = node >= 0 && static_cast<std::size_t>(node) < rig.nodes.size()
                                                 ? rig.nodes[static_cast<std::size_t>(node)].mesh
                                                 : -1;
                            const std::string t = target_name(mesh, int_of(b, "index"));
                            if (t.empty()) x.unresolved.push_back("node " + std::to_string(node) + " target " +
                                                                  std::to_string(int_of(b, "index")));
                            else x.binds.emplace_back(t, std::clamp(num_of(b, "weight", 1.0), 0.0, 1.0));
                        }
                    info.expressions.push_back(std::move(x));
                }
            }
    } else if (ext.contains("VRM") && ext["VRM"].is_object()) {
        info.version = 0;
        const json& vrm = ext["VRM"];
        if (vrm.contains("humanoid") && vrm["humanoid"].is_object() && vrm["humanoid"].contains("humanBones") &&
            vrm["humanoid"]["humanBones"].is_array())
            for (const json& b : vrm["humanoid"]["humanBones"])
                if (const int n = int_of(b, "node"); n >= 0 && !str_of(b, "bone").empty())
                    info.human_bones.emplace_back(str_of(b, "bone"), n);
        if (vrm.contains("blendShapeMaster") && vrm["blendShapeMaster"].is_object() &&
            vrm["blendShapeMaster"].contains("blendShapeGroups") && vrm["blendShapeMaster"]["blendShapeGroups"].is_array())
            for (const json& g : vrm["blendShapeMaster"]["blendShapeGroups"]) {
                VrmExpression x;
                x.name = str_of(g, "name");
                x.preset = lower(str_of(g, "presetName"));
                if (x.preset == "unknown") x.preset.clear();
                if (g.is_object() && g.contains("binds") && g["binds"].is_array())
                    for (const json& b : g["binds"]) {
                        const std::string t = target_name(int_of(b, "mesh"), int_of(b, "index"));
                        // VRM 0.x bind weights are on 0..100; glTF morph weights are 0..1.
                        if (t.empty()) x.unresolved.push_back("mesh " + std::to_string(int_of(b, "mesh")) + " target " +
                                                              std::to_string(int_of(b, "index")));
                        else x.binds.emplace_back(t, std::clamp(num_of(b, "weight", 100.0) / 100.0, 0.0, 1.0));
                    }
                info.expressions.push_back(std::move(x));
            }
    }
    return info;
}

}  // namespace promanim
