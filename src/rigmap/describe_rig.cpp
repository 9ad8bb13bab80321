// `promanim inspect`: what a rig offers (joint tree, skins, meshes and morph targets, VRM data, clips
// and the nodes they move), the conventions recognised and the role map init-profile would use. The
// text form is rendered from the JSON form, so the two always agree.
#include <cmath>
#include <iomanip>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "gltf/gltf_source.hpp"
#include "promanim/rig_map.hpp"

namespace promanim {

namespace {

using json = nlohmann::ordered_json;

std::string label(const Rig& rig, int n) {
    const std::string& name = rig.nodes[static_cast<std::size_t>(n)].name;
    return name.empty() ? "#" + std::to_string(n) : name;
}

json joint_tree(const Rig& rig, int n) {
    json j = {{"node", n}, {"name", rig.nodes[static_cast<std::size_t>(n)].name}};
    json kids = json::array();
    for (int c : rig.nodes[static_cast<std::size_t>(n)].children) {
        const RigNode& child = rig.nodes[static_cast<std::size_t>(c)];
        // Show joints and the plain nodes that carry joints below them; leave out mesh holders.
        bool has_joint_below = child.is_joint;
        std::vector<int> stack{c};
        while (!has_joint_below && !stack.empty()) {
            const int x = stack.back();
            stack.pop_back();
            for (int k : rig.nodes[static_cast<std::size_t>(x)].children) {
                has_joint_below = has_joint_below || rig.nodes[static_cast<std::size_t>(k)].is_joint;
                stack.push_back(k);
            }
        }
        if (has_joint_below) kids.push_back(joint_tree(rig, c));
    }
    j["joint"] = rig.nodes[static_cast<std::size_t>(n)].is_joint;
    if (!kids.empty()) j["children"] = kids;
    return j;
}

json describe(const RigDocument& doc, const VrmInfo& vrm, const RigMap& map) {
    const Rig& rig = doc.rig();
    const json& src = doc.source().json;
    json out = json::object();
    out["file"] = rig.source.string();
    out["extensions_used"] = rig.extensions_used;
    out["conventions"] = map.conventions;

    json tree = json::array();
    for (std::size_t i = 0; i < rig.nodes.size(); ++i) {
        if (rig.nodes[i].parent >= 0) continue;
        json t = joint_tree(rig, static_cast<int>(i));
        if (t.contains("children") || rig.nodes[i].is_joint) tree.push_back(t);
    }
    out["joints"] = tree;

    json skins = json::array();
    if (src.contains("skins") && src["skins"].is_array())
        for (const json& s : src["skins"]) {
            json j = json::object();
            j["name"] = s.value("name", std::string());
            j["joints"] = s.contains("joints") && s["joints"].is_array() ? s["joints"].size() : 0;
            if (s.contains("skeleton") && s["skeleton"].is_number_integer()) {
                const int k = s["skeleton"].get<int>();
                if (k >= 0 && static_cast<std::size_t>(k) < rig.nodes.size()) j["skeleton"] = label(rig, k);
            }
            skins.push_back(j);
        }
    out["skins"] = skins;

    json meshes = json::array();
    for (std::size_t m = 0; m < rig.meshes.size(); ++m) {
        const RigMesh& mesh = rig.meshes[m];
        json j = {{"mesh", m}, {"name", mesh.name}, {"target_count", mesh.target_count}, {"targets", mesh.target_names}};
        json users = json::array();
        for (std::size_t n = 0; n < rig.nodes.size(); ++n)
            if (rig.nodes[n].mesh == static_cast<int>(m)) users.push_back(label(rig, static_cast<int>(n)));
        j["nodes"] = users;
        meshes.push_back(j);
    }
    out["meshes"] = meshes;

    if (vrm.version >= 0) {
        json v = json::object();
        v["version"] = vrm.version == 0 ? "0.x" : "1.0";
        json bones = json::object();
        for (const auto& [bone, node] : vrm.human_bones)
            if (node >= 0 && static_cast<std::size_t>(node) < rig.nodes.size()) bones[bone] = label(rig, node);
        v["human_bones"] = bones;
        json ex = json::array();
        for (const VrmExpression& e : vrm.expressions) {
            json binds = json::array();
            for (const auto& [t, w] : e.binds) binds.push_back({{"morph", t}, {"weight", w}});
            json j = {{"name", e.name}, {"preset", e.preset}, {"binds", binds}};
            if (!e.unresolved.empty()) j["unnamed_binds"] = e.unresolved;
            ex.push_back(j);
        }
        v["expressions"] = ex;
        out["vrm"] = v;
    }

    json clips = json::array();
    for (const RigClip& c : rig.clips) {
        std::set<int> nodes;
        for (const ClipChannel& ch : c.channels) nodes.insert(ch.node);
        json names = json::array();
        for (int n : nodes) names.push_back(label(rig, n));
        json j = {{"name", c.name}, {"duration_s", std::round(c.duration_s * 1000.0) / 1000.0},
                  {"channels", c.channels.size()}, {"nodes", names}};
        if (c.stroke_s) j["stroke_s"] = *c.stroke_s;
        if (c.unavailable_reason) j["unavailable"] = *c.unavailable_reason;
        clips.push_back(j);
    }
    out["clips"] = clips;

    json roles = json::object();
    for (std::size_t r = 0; r < kRoleCount; ++r) {
        const int n = map.roles[r];
        roles[to_string(static_cast<Role>(r))] =
            n < 0 ? json(nullptr) : json{{"node", n}, {"name", rig.nodes[static_cast<std::size_t>(n)].name}, {"how", map.how[r]}};
    }
    out["roles"] = roles;
    json face = json::object();
    for (const FaceRole& f : map.face) {
        if (f.channels.empty()) {
            face[f.key] = nullptr;
            continue;
        }
        json chans = json::array();
        for (const FaceChannel& c : f.channels)
            chans.push_back(c.kind == FaceChannel::Kind::Morph
                                ? json{{"morph", c.target}, {"max", c.max}}
                                : json{{"node", c.target}, {"axis", {c.axis[0], c.axis[1], c.axis[2]}}, {"max_deg", c.max}});
        face[f.key] = {{"source", f.source}, {"fallback", f.fallback}, {"channels", chans}};
    }
    out["face"] = face;
    out["notes"] = map.notes;
    out["reader_warnings"] = rig.warnings;
    return out;
}

void print_tree(std::ostringstream& o, const json& t, int depth) {
    o << std::string(static_cast<std::size_t>(2 + 2 * depth), ' ')
      << (t["name"].get<std::string>().empty() ? "(unnamed)" : t["name"].get<std::string>()) << "  #" << t["node"].get<int>()
      << (t["joint"].get<bool>() ? "" : "  (not a joint)") << "\n";
    if (t.contains("children"))
        for (const json& c : t["children"]) print_tree(o, c, depth + 1);
}

std::string join(const json& list) {
    std::string s;
    for (const json& v : list) s += (s.empty() ? "" : ", ") + (v.is_string() ? v.get<std::string>() : v.dump());
    return s;
}

}  // namespace

std::string describe_rig_json(const RigDocument& doc, const VrmInfo& vrm, const RigMap& map) {
    return describe(doc, vrm, map).dump(2) + "\n";
}

std::string describe_rig_text(const RigDocument& doc, const VrmInfo& vrm, const RigMap& map) {
    const json d = describe(doc, vrm, map);
    std::ostringstream o;
    o.imbue(std::locale::classic());
    o << "rig " << d["file"].get<std::string>() << "\n";
    if (!d["extensions_used"].empty()) o << "extensions: " << join(d["extensions_used"]) << "\n";
    o << "\nconventions recognised:\n";
    if (d["conventions"].empty()) o << "  (none)\n";
    for (const json& c : d["conventions"]) o << "  " << c.get<std::string>() << "\n";
    o << "\njoints:\n";
    if (d["joints"].empty()) o << "  (no skin)\n";
    for (const json& t : d["joints"]) print_tree(o, t, 0);
    o << "\nskins:\n";
    if (d["skins"].empty()) o << "  (none)\n";
    for (const json& s : d["skins"])
        o << "  \"" << s["name"].get<std::string>() << "\": " << s["joints"].dump() << " joints"
          << (s.contains("skeleton") ? ", skeleton " + s["skeleton"].get<std::string>() : std::string()) << "\n";
    o << "\nmeshes:\n";
    for (const json& m : d["meshes"]) {
        o << "  " << m["mesh"].dump() << " \"" << m["name"].get<std::string>() << "\" on " << join(m["nodes"]);
        const auto count = m["target_count"].get<std::size_t>();
        if (count == 0) o << ": no morph targets\n";
        else if (m["targets"].empty()) o << ": " << count << " morph targets, unnamed\n";
        else o << ": " << count << " morph targets: " << join(m["targets"]) << "\n";
    }
    if (d.contains("vrm")) {
        const json& v = d["vrm"];
        o << "\nVRM " << v["version"].get<std::string>() << ":\n  humanoid bones:";
        for (const auto& [bone, name] : v["human_bones"].items()) o << " " << bone << "=" << name.get<std::string>();
        o << "\n  expressions:\n";
        for (const json& e : v["expressions"]) {
            o << "    " << e["name"].get<std::string>();
            if (!e["preset"].get<std::string>().empty()) o << " (preset " << e["preset"].get<std::string>() << ")";
            o << ":";
            for (const json& b : e["binds"]) {
                std::ostringstream w;
                w.imbue(std::locale::classic());
                w << b["weight"].get<double>();
                o << " " << b["morph"].get<std::string>() << "*" << w.str();
            }
            if (e.contains("unnamed_binds")) o << " (+" << e["unnamed_binds"].size() << " unnamed)";
            o << "\n";
        }
    }
    o << "\nclips:\n";
    if (d["clips"].empty()) o << "  (none)\n";
    for (const json& c : d["clips"]) {
        o << "  \"" << c["name"].get<std::string>() << "\" " << std::fixed << std::setprecision(3)
          << c["duration_s"].get<double>() << " s, " << c["channels"].dump() << " channels on " << join(c["nodes"]);
        if (c.contains("unavailable")) o << "  [cannot be sampled: " << c["unavailable"].get<std::string>() << "]";
        o << "\n";
    }
    o << "\nrole map (init-profile):\n";
    for (const auto& [role, v] : d["roles"].items()) {
        o << "  " << std::left << std::setw(12) << role << " ";
        if (v.is_null()) o << "-\n";
        else
            o << (v["name"].get<std::string>().empty() ? "#" + v["node"].dump() : v["name"].get<std::string>()) << "  ("
              << v["how"].get<std::string>() << ")\n";
    }
    o << "\nface controllers (init-profile):\n";
    for (const auto& [key, v] : d["face"].items()) {
        o << "  " << std::left << std::setw(12) << key << " ";
        if (v.is_null()) o << "-\n";
        else o << v["source"].get<std::string>() << (v["fallback"].get<bool>() ? "  [fallback]" : "") << "\n";
    }
    if (!d["notes"].empty()) {
        o << "\nnotes:\n";
        for (const json& n : d["notes"]) o << "  " << n.get<std::string>() << "\n";
    }
    if (!d["reader_warnings"].empty()) {
        o << "\nreader warnings:\n";
        for (const json& n : d["reader_warnings"]) o << "  " << n.get<std::string>() << "\n";
    }
    return o.str();
}

}  // namespace promanim
