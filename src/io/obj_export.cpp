#include "io/obj_export.h"

#include <cstdio>
#include <filesystem>

#include "core/error.h"
#include "core/file_util.h"
#include "image/image_io.h"
#include "io/export_common.h"

namespace fs = std::filesystem;

namespace texture {
namespace {

void append(std::string& out, const char* format, double a, double b, double c = 0, int n = 3) {
  char line[128];
  const int len = n == 3 ? std::snprintf(line, sizeof(line), format, a, b, c) : std::snprintf(line, sizeof(line), format, a, b);
  out.append(line, static_cast<size_t>(len));
}

// MTL names may not contain whitespace.
std::string material_name(const Material& m, size_t i) {
  std::string name = m.name.empty() ? "material_" + std::to_string(i) : m.name;
  for (char& c : name)
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') c = '_';
  return name;
}

// Opaque on purpose: no `Tr` and `d 1`, because viewers disagree on Tr's direction and
// several draw `Tr 1` / `d 0` as fully transparent.
void append_material(std::string& mtl, const std::string& name, const std::array<float, 3>& kd, const std::string& map) {
  mtl += "newmtl " + name + "\n";
  mtl += "Ka 0 0 0\n";
  append(mtl, "Kd %.6g %.6g %.6g\n", kd[0], kd[1], kd[2]);
  mtl += "Ks 0 0 0\nNs 10\nd 1\nillum 1\n";
  if (!map.empty()) mtl += "map_Kd " + map + "\n";
  mtl += "\n";
}

}  // namespace

std::string obj_mtl_path(const std::string& obj_path) {
  return fs::path(obj_path).replace_extension(".mtl").string();
}

std::string obj_texture_path(const std::string& obj_path) {
  const fs::path p(obj_path);
  return (p.parent_path() / (p.stem().string() + "_texture.png")).string();
}

void save_obj(const std::string& obj_path, const Mesh& mesh, const Image* texture) {
  const Image* tex = export_texture(mesh, texture);
  check_exportable(obj_path, mesh, tex);
  const std::string mtl_path = obj_mtl_path(obj_path);
  const bool uvs = mesh.has_uvs();
  const bool normals = mesh.has_normals();

  // One material per mesh material when untextured; a single textured material otherwise
  // (the painted atlas covers the whole surface).
  std::string mtl = "# texture.cpp\n";
  std::vector<std::string> names;
  const bool per_face_materials = !tex && !mesh.materials.empty() && mesh.face_material.size() == mesh.faces.size();
  if (tex) {
    names.push_back("textured");
    append_material(mtl, names[0], {1.f, 1.f, 1.f}, fs::path(obj_texture_path(obj_path)).filename().string());
  } else if (per_face_materials) {
    for (size_t i = 0; i < mesh.materials.size(); ++i) {
      names.push_back(material_name(mesh.materials[i], i));
      append_material(mtl, names.back(), mesh.materials[i].diffuse, "");
    }
  } else {
    names.push_back("default");
    append_material(mtl, names[0], {0.8f, 0.8f, 0.8f}, "");
  }

  std::string obj;
  obj.reserve(mesh.positions.size() * 40 + mesh.faces.size() * 40);
  obj += "# texture.cpp\nmtllib " + fs::path(mtl_path).filename().string() + "\n";
  for (const auto& p : mesh.positions) append(obj, "v %.9g %.9g %.9g\n", p.x(), p.y(), p.z());
  if (uvs)
    for (const auto& t : mesh.uvs) append(obj, "vt %.9g %.9g\n", t.x(), t.y(), 0, 2);
  if (normals)
    for (const auto& n : mesh.normals) append(obj, "vn %.6g %.6g %.6g\n", n.x(), n.y(), n.z());
  int current = -1;
  char line[160];
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    const int m = per_face_materials ? mesh.face_material[i] : 0;
    if (m != current) {
      obj += "usemtl " + names[static_cast<size_t>(m) < names.size() ? m : 0] + "\n";
      current = m;
    }
    obj += "f";
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.faces[i][k] + 1;
      int len = 0;
      if (uvs && normals) len = std::snprintf(line, sizeof(line), " %d/%d/%d", v, mesh.uv_faces[i][k] + 1, v);
      else if (uvs) len = std::snprintf(line, sizeof(line), " %d/%d", v, mesh.uv_faces[i][k] + 1);
      else if (normals) len = std::snprintf(line, sizeof(line), " %d//%d", v, v);
      else len = std::snprintf(line, sizeof(line), " %d", v);
      obj.append(line, static_cast<size_t>(len));
    }
    obj += "\n";
  }
  // The OBJ last: it is the file that references the others.
  if (tex) save_png(obj_texture_path(obj_path), *tex);
  write_text_atomically(mtl_path, mtl);
  write_text_atomically(obj_path, obj);
}

}  // namespace texture
