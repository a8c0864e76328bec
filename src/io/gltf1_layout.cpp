#include "io/gltf1_layout.h"

#include <map>

#include "core/error.h"

namespace texture {
namespace {

using json = nlohmann::json;

class Gltf1Translator {
 public:
  Gltf1Translator(const std::string &path, const json &root, bool glb_body)
      : path_(path), root_(root), glb_body_(glb_body) {
    for (const char *kind : {"buffers", "bufferViews", "accessors", "meshes", "nodes", "scenes", "images", "textures",
                             "materials", "samplers", "skins", "cameras"}) {
      const json &dict = section(kind);
      std::map<std::string, size_t> &ids = ids_[kind];
      for (auto it = dict.begin(); it != dict.end(); ++it) ids.emplace(it.key(), ids.size());
    }
  }

  json translate() {
    json out = json::object();
    out["asset"] = json{{"version", "2.0"}};
    for (const auto &[id, i] : ids_["buffers"]) out["buffers"][i] = buffer(id, section("buffers")[id]);
    // One view per accessor (its byteStride lives on the 1.0 accessor), after
    // the file's own.
    for (const auto &[id, i] : ids_["bufferViews"]) out["bufferViews"][i] = view(section("bufferViews")[id]);
    for (const auto &[id, i] : ids_["accessors"]) {
      const json &a = section("accessors")[id];
      json acc = copy(a, {"byteOffset", "componentType", "count", "type"});
      if (a.contains("bufferView")) {
        json v = out["bufferViews"][ref(a["bufferView"], "bufferViews", "accessors." + id)];
        if (a.contains("byteStride") && !(a["byteStride"].is_number_integer() && a["byteStride"].get<long long>() == 0))
          v["byteStride"] = a["byteStride"];
        acc["bufferView"] = out["bufferViews"].size();
        out["bufferViews"].push_back(v);
      }
      out["accessors"][i] = acc;
    }
    for (const auto &[id, i] : ids_["meshes"]) {
      json mesh = {{"primitives", json::array()}};
      const json &prims = section("meshes")[id].value("primitives", json::array());
      if (!prims.is_array()) fail_file(path_, "glTF meshes." + id + ".primitives is not an array");
      for (const auto &p : prims) {
        const std::string what = "meshes." + id + ".primitives";
        json prim = copy(p, {"mode"});
        prim["attributes"] = json::object();
        if (p.is_object() && p.contains("attributes")) {
          if (!p["attributes"].is_object()) fail_file(path_, "glTF " + what + ".attributes is not an object");
          for (auto it = p["attributes"].begin(); it != p["attributes"].end(); ++it)
            prim["attributes"][it.key()] = ref(it.value(), "accessors", what);
        }
        if (p.is_object() && p.contains("indices")) prim["indices"] = ref(p["indices"], "accessors", what);
        if (p.is_object() && p.contains("material")) prim["material"] = ref(p["material"], "materials", what);
        mesh["primitives"].push_back(prim);
      }
      out["meshes"][i] = mesh;
    }
    // A 1.0 node lists several meshes; the 2.0 checks take one, the others are
    // checked here.
    for (const auto &[id, i] : ids_["nodes"]) {
      const json &n = section("nodes")[id];
      const std::string what = "nodes." + id;
      json node = copy(n, {"matrix", "translation", "rotation", "scale"});
      if (n.is_object() && n.contains("meshes")) {
        const json &meshes = n["meshes"];
        if (!meshes.is_array()) fail_file(path_, "glTF " + what + ".meshes is not an array");
        for (const auto &m : meshes) node["mesh"] = ref(m, "meshes", what + ".meshes");
      }
      if (n.is_object() && n.contains("children")) node["children"] = refs(n["children"], "nodes", what + ".children");
      if (n.is_object() && n.contains("camera")) node["camera"] = ref(n["camera"], "cameras", what);
      out["nodes"][i] = node;
    }
    for (const auto &[id, i] : ids_["scenes"]) {
      const json &sc = section("scenes")[id];
      out["scenes"][i] = json::object();
      if (sc.is_object() && sc.contains("nodes"))
        out["scenes"][i]["nodes"] = refs(sc["nodes"], "nodes", "scenes." + id);
    }
    if (root_.contains("scene")) out["scene"] = ref(root_["scene"], "scenes", "scene");
    for (const auto &[id, i] : ids_["images"]) {
      const json &im = section("images")[id];
      json image = copy(im, {"uri"});
      // KHR_binary_glTF: the image is a view of the GLB body.
      if (im.is_object() && im.contains("extensions") && im["extensions"].is_object() &&
          im["extensions"].contains("KHR_binary_glTF")) {
        const json &b = im["extensions"]["KHR_binary_glTF"];
        if (!b.is_object() || !b.contains("bufferView"))
          fail_file(path_, "glTF images." + id + ".extensions.KHR_binary_glTF has no bufferView");
        image = copy(b, {"mimeType"});
        image["bufferView"] = ref(b["bufferView"], "bufferViews", "images." + id);
      }
      out["images"][i] = image;
    }
    for (const auto &[id, i] : ids_["textures"]) {
      const json &t = section("textures")[id];
      json texture = json::object();
      if (t.is_object() && t.contains("source")) texture["source"] = ref(t["source"], "images", "textures." + id);
      if (t.is_object() && t.contains("sampler")) texture["sampler"] = ref(t["sampler"], "samplers", "textures." + id);
      out["textures"][i] = texture;
    }
    // Material values that are strings name textures (1.0 has no texture-info
    // objects).
    for (const auto &[id, i] : ids_["materials"]) {
      const json &m = section("materials")[id];
      if (m.is_object() && m.contains("values") && m["values"].is_object())
        for (const auto &v : m["values"])
          if (v.is_string()) ref(v, "textures", "materials." + id + ".values");
      out["materials"][i] = json::object();
    }
    for (const auto &[id, i] : ids_["samplers"]) out["samplers"][i] = json::object();
    for (const auto &[id, i] : ids_["cameras"]) out["cameras"][i] = json::object();
    for (const auto &[id, i] : ids_["skins"]) {
      const json &sk = section("skins")[id];
      out["skins"][i] = json::object();
      if (sk.is_object() && sk.contains("inverseBindMatrices"))
        out["skins"][i]["inverseBindMatrices"] = ref(sk["inverseBindMatrices"], "accessors", "skins." + id);
    }
    return out;
  }

 private:
  const json &section(const char *kind) const {
    static const json empty = json::object();
    if (!root_.contains(kind)) return empty;
    const json &dict = root_[kind];
    if (!dict.is_object()) fail_file(path_, std::string("glTF 1.0 ") + kind + " is not an object keyed by id");
    return dict;
  }

  size_t ref(const json &id, const char *kind, const std::string &what) {
    if (!id.is_string()) fail_file(path_, "glTF " + what + " is not an id string");
    const auto &ids = ids_[kind];
    const auto it = ids.find(id.get<std::string>());
    if (it == ids.end())
      fail_file(path_, "glTF " + what + " refers to a missing " + kind + " entry '" + id.get<std::string>() + "'");
    return it->second;
  }
  json refs(const json &list, const char *kind, const std::string &what) {
    if (!list.is_array()) fail_file(path_, "glTF " + what + " is not an array");
    json out = json::array();
    for (const auto &id : list) out.push_back(ref(id, kind, what));
    return out;
  }
  static json copy(const json &from, std::initializer_list<const char *> keys) {
    json out = json::object();
    if (!from.is_object()) return out;
    for (const char *k : keys)
      if (from.contains(k)) out[k] = from[k];
    return out;
  }

  json buffer(const std::string &id, const json &b) const {
    json out = copy(b, {"byteLength", "uri"});
    if (glb_body_ && id == "binary_glTF") out.erase("uri");
    return out;
  }
  json view(const json &v) {
    json out = copy(v, {"byteOffset", "byteLength"});
    if (v.is_object() && v.contains("buffer")) out["buffer"] = ref(v["buffer"], "buffers", "bufferViews");
    return out;
  }

  const std::string &path_;
  const json &root_;
  bool glb_body_;
  std::map<std::string, std::map<std::string, size_t>> ids_;
};

}  // namespace

nlohmann::json gltf1_in_gltf2_layout(const std::string &path, const nlohmann::json &root, bool glb_body) {
  return Gltf1Translator(path, root, glb_body).translate();
}

}  // namespace texture
