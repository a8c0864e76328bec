#include "io/mesh_io.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iterator>
#include <optional>
#include <unordered_map>

#include <Eigen/Geometry>
#include <assimp/Importer.hpp>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include "core/error.h"
#include "core/file_util.h"
#include "core/mapped_file.h"
#include "image/color_space.h"
#include "image/image_io.h"
#include "io/mesh_validate.h"
#include "io/obj_reader.h"
#include "io/off_reader.h"
#include "io/polygon_soup.h"

namespace fs = std::filesystem;

namespace texture {
namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

// Exact-equality welding key; +0 and -0 are the same position.
template <int N>
struct FloatKey {
  std::array<std::uint32_t, N> bits;
  bool operator==(const FloatKey& o) const { return bits == o.bits; }
};
template <int N>
struct FloatKeyHash {
  size_t operator()(const FloatKey<N>& k) const {
    size_t h = 1469598103934665603ull;
    for (auto b : k.bits) h = (h ^ b) * 1099511628211ull;
    return h;
  }
};
template <int N>
FloatKey<N> make_key(const float* v) {
  FloatKey<N> k;
  for (int i = 0; i < N; ++i) {
    const float x = v[i] == 0.f ? 0.f : v[i];
    std::memcpy(&k.bits[i], &x, 4);
  }
  return k;
}

// Finds the texture file a material names: as written (relative to the mesh), else its file name
// beside the mesh (exporters often write absolute paths of another machine).
fs::path resolve_texture_path(const std::string& mesh_path, std::string reference) {
  std::replace(reference.begin(), reference.end(), '\\', '/');
  const fs::path dir = fs::path(mesh_path).parent_path();
  const fs::path written = fs::path(reference).is_absolute() ? fs::path(reference) : dir / reference;
  std::error_code ec;
  if (fs::is_regular_file(written, ec)) return written;
  const fs::path beside = dir / fs::path(reference).filename();
  if (fs::is_regular_file(beside, ec)) return beside;
  return written;
}

Image image_from_embedded(const aiTexture& t, const std::string& name) {
  if (t.mHeight == 0)  // compressed (PNG / JPEG bytes), mWidth is the byte count
    return decode_image(reinterpret_cast<const unsigned char*>(t.pcData), t.mWidth, name);
  if (t.mWidth > static_cast<unsigned>(kMaxImageDimension) || t.mHeight > static_cast<unsigned>(kMaxImageDimension))
    fail_file(name, "embedded texture is too large");
  Image image(static_cast<int>(t.mWidth), static_cast<int>(t.mHeight), 4);
  for (unsigned y = 0; y < t.mHeight; ++y)
    for (unsigned x = 0; x < t.mWidth; ++x) {
      const aiTexel& p = t.pcData[y * t.mWidth + x];
      image.at(x, y, 0) = p.r / 255.f;
      image.at(x, y, 1) = p.g / 255.f;
      image.at(x, y, 2) = p.b / 255.f;
      image.at(x, y, 3) = p.a / 255.f;
    }
  return image;
}

// Painting works on RGB atlases: grey is replicated and alpha dropped.
Image to_rgb(const Image& in) {
  if (in.channels == 3) return in;
  Image out(in.width, in.height, 3);
  for (int y = 0; y < in.height; ++y)
    for (int x = 0; x < in.width; ++x)
      for (int c = 0; c < 3; ++c) out.at(x, y, c) = in.at(x, y, in.channels < 3 ? 0 : c);
  return out;
}

// `reference` is a texture file named by the mesh file at `path`.
Material with_texture_file(Material out, const std::string& reference, const std::string& path,
                           const MeshLoadOptions& options) {
  const fs::path file = resolve_texture_path(path, reference);
  out.diffuse_texture_path = fs::absolute(file).lexically_normal().string();
  if (options.load_textures) {
    std::error_code ec;
    if (!fs::exists(file, ec))
      fail_file(path, "material '" + out.name + "' references a missing texture " + file.string());
    try {
      if (options.texture_headers_only)
        (void)read_image_header(file.string());
      else
        out.diffuse_texture = load_image_rgb(file.string());
    } catch (const Error& e) {  // name the mesh too: that is the file the user passed
      fail_file(path, "material '" + out.name + "' texture: " + e.what());
    }
  }
  return out;
}

Material convert_material(const aiScene& scene, const aiMaterial& m, const std::string& path,
                          const MeshLoadOptions& options) {
  Material out;
  aiString name;
  if (m.Get(AI_MATKEY_NAME, name) == AI_SUCCESS) out.name = name.C_Str();
  aiColor4D colour;
  if (m.Get(AI_MATKEY_BASE_COLOR, colour) == AI_SUCCESS || m.Get(AI_MATKEY_COLOR_DIFFUSE, colour) == AI_SUCCESS)
    out.diffuse = {colour.r, colour.g, colour.b};
  aiString texture;
  const bool has_texture = m.GetTexture(aiTextureType_BASE_COLOR, 0, &texture) == AI_SUCCESS ||
                           m.GetTexture(aiTextureType_DIFFUSE, 0, &texture) == AI_SUCCESS;
  if (!has_texture || texture.length == 0) return out;
  const std::string reference = texture.C_Str();
  const std::string what = path + " (material '" + out.name + "' texture '" + reference + "')";
  if (const aiTexture* embedded = scene.GetEmbeddedTexture(reference.c_str())) {
    out.diffuse_texture_path = reference;
    if (options.load_textures && !options.texture_headers_only)
      out.diffuse_texture = to_rgb(image_from_embedded(*embedded, what));
    return out;
  }
  return with_texture_file(std::move(out), reference, path, options);
}

// Flattens the scene graph: every mesh instance under a node, with its accumulated transform,
// welded into one Mesh.
struct SceneFlattener {
  const aiScene& scene;
  const std::string& path;
  Mesh mesh;
  bool all_uvs = true, all_normals = true, all_colors = true;
  bool linear_colors = false;  // glTF
  std::unordered_map<FloatKey<3>, int, FloatKeyHash<3>> position_ids;
  std::unordered_map<FloatKey<2>, int, FloatKeyHash<2>> uv_ids;
  std::vector<Eigen::Vector3f> normal_sums;

  SceneFlattener(const aiScene& s, const std::string& p) : scene(s), path(p) {}

  // Depth first with an explicit stack (children in file order): a deep chain of nodes must not
  // exhaust the call stack.
  void visit(const aiNode& root, const aiMatrix4x4& root_parent) {
    std::vector<std::pair<const aiNode*, aiMatrix4x4>> stack = {{&root, root_parent}};
    while (!stack.empty()) {
      const auto [node, parent] = stack.back();
      stack.pop_back();
      const aiMatrix4x4 transform = parent * node->mTransformation;
      aiMatrix3x3 normal_matrix(transform);
      normal_matrix.Inverse().Transpose();
      for (unsigned i = 0; i < node->mNumMeshes; ++i) {
        if (node->mMeshes[i] >= scene.mNumMeshes) fail_file(path, "scene node refers to a missing mesh");
        add(*scene.mMeshes[node->mMeshes[i]], transform, normal_matrix);
      }
      for (unsigned c = node->mNumChildren; c-- > 0;)
        if (node->mChildren[c]) stack.emplace_back(node->mChildren[c], transform);
    }
  }

  void add(const aiMesh& m, const aiMatrix4x4& transform, const aiMatrix3x3& normal_matrix) {
    if (!m.mVertices || m.mNumVertices == 0) return;
    const bool uvs = m.HasTextureCoords(0);
    const bool normals = m.HasNormals();
    const bool colors = m.HasVertexColors(0);  // PLY red / green / blue, glTF COLOR_0
    all_uvs = all_uvs && uvs;
    all_normals = all_normals && normals;
    all_colors = all_colors && colors;
    std::vector<int> pos_id(m.mNumVertices), uv_id(m.mNumVertices, 0);
    for (unsigned v = 0; v < m.mNumVertices; ++v) {
      const aiVector3D p = transform * m.mVertices[v];
      const float xyz[3] = {p.x, p.y, p.z};
      if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2]))
        fail_file(path, "vertex has a NaN or infinite coordinate");
      auto [it, inserted] = position_ids.emplace(make_key<3>(xyz), static_cast<int>(mesh.positions.size()));
      if (inserted) {
        mesh.positions.emplace_back(xyz[0], xyz[1], xyz[2]);
        normal_sums.emplace_back(Eigen::Vector3f::Zero());
        // A welded position keeps the colour of its first corner. glTF's COLOR_0 is linear;
        // the Mesh holds colours as images do (sRGB), as PLY and OBJ files store them.
        const aiColor4D c = colors ? m.mColors[0][v] : aiColor4D(0.f, 0.f, 0.f, 1.f);
        auto channel = [&](float x) {
          const float v01 = std::isfinite(x) ? std::clamp(x, 0.f, 1.f) : 0.f;
          return linear_colors ? linear_to_srgb(v01) : v01;
        };
        mesh.colors.emplace_back(channel(c.r), channel(c.g), channel(c.b));
      }
      pos_id[v] = it->second;
      if (normals) {
        aiVector3D n = normal_matrix * m.mNormals[v];
        if (std::isfinite(n.x) && std::isfinite(n.y) && std::isfinite(n.z))
          normal_sums[it->second] += Eigen::Vector3f(n.x, n.y, n.z).normalized();
      }
      if (uvs) {
        const float uv[2] = {m.mTextureCoords[0][v].x, m.mTextureCoords[0][v].y};
        if (!std::isfinite(uv[0]) || !std::isfinite(uv[1])) fail_file(path, "texture coordinate is NaN or infinite");
        auto [uit, uinserted] = uv_ids.emplace(make_key<2>(uv), static_cast<int>(mesh.uvs.size()));
        if (uinserted) mesh.uvs.emplace_back(uv[0], uv[1]);
        uv_id[v] = uit->second;
      }
    }
    for (unsigned f = 0; f < m.mNumFaces; ++f) {
      const aiFace& face = m.mFaces[f];
      if (face.mNumIndices != 3 || !face.mIndices) continue;  // points / lines carry no surface
      Eigen::Vector3i tri, uv_tri;
      for (int k = 0; k < 3; ++k) {
        const unsigned idx = face.mIndices[k];
        if (idx >= m.mNumVertices) fail_file(path, "face index out of range");
        tri[k] = pos_id[idx];
        uv_tri[k] = uv_id[idx];
      }
      mesh.faces.push_back(tri);
      mesh.uv_faces.push_back(uv_tri);
      mesh.face_material.push_back(static_cast<int>(m.mMaterialIndex));
    }
  }
};

// Assimp's OFF reader does not skip comments ('#' to the end of a line, common in CGAL's files) and
// misreads colour variants (COFF with RGB instead of RGBA). It reads this plain copy from memory
// instead: "OFF", the counts, x y z per vertex, "n i0 .. in-1" per face (colours are not used). The
// structure was checked by prevalidate_off, so every line has its tokens.
std::string off_for_assimp(const std::vector<std::uint8_t>& bytes) {
  std::vector<std::vector<std::string>> lines;
  std::string line;
  auto flush = [&] {
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::vector<std::string> tokens;
    size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      const size_t start = i;
      while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      if (i > start) tokens.push_back(line.substr(start, i - start));
    }
    if (!tokens.empty()) lines.push_back(std::move(tokens));
    line.clear();
  };
  for (const std::uint8_t b : bytes) {
    if (b == '\n')
      flush();
    else
      line.push_back(static_cast<char>(b));
  }
  flush();
  std::vector<std::string> header = lines.at(0);
  size_t next = 1;
  header.erase(header.begin());  // the magic word
  if (header.empty()) header = lines.at(next++);
  const long long nv = std::stoll(header.at(0)), nf = std::stoll(header.at(1));
  std::string out = "OFF\n" + header[0] + " " + header[1] + " 0\n";
  for (long long v = 0; v < nv; ++v, ++next) {
    const auto& t = lines.at(next);
    out += t.at(0) + " " + t.at(1) + " " + t.at(2) + "\n";
  }
  for (long long f = 0; f < nf; ++f, ++next) {
    const auto& t = lines.at(next);
    const long long n = std::stoll(t.at(0));
    for (long long k = 0; k <= n; ++k) out += t.at(k) + (k == n ? "\n" : " ");
  }
  return out;
}

// Everything read_obj leaves to assimp: checked first (assimp trusts what files say), flattened
// after. Materials and the per-position normals and UVs are resolved here.
Mesh load_with_assimp(const std::string& path, const std::string& ext, const std::vector<std::uint8_t>& bytes,
                      const MeshLoadOptions& options) {
  MeshCheckOptions check;
  check.allow_external_files = options.allow_external_files;
  MeshNotes notes;
  prevalidate_mesh_file(path, ext, bytes, check, &notes);
  for (const std::string& note : notes) std::fprintf(stderr, "note: %s\n", note.c_str());

  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const unsigned flags = aiProcess_Triangulate | aiProcess_SortByPType | aiProcess_ValidateDataStructure;
  const aiScene* scene = nullptr;
  const std::vector<std::uint8_t> padded = ext == ".glb" ? padded_short_glb1(bytes) : std::vector<std::uint8_t>{};
  if (ext == ".off") {
    const std::string clean = off_for_assimp(bytes);
    scene = importer.ReadFileFromMemory(clean.data(), clean.size(), flags, "off");
  } else if (!padded.empty()) {
    scene = importer.ReadFileFromMemory(padded.data(), padded.size(), flags, "glb");
  } else {
    scene = importer.ReadFile(path, flags);
  }
  if (!scene) {
    std::string why = importer.GetErrorString();
    std::replace(why.begin(), why.end(), '\n', ' ');  // one line on stderr
    fail_file(path, "cannot read mesh: " + why);
  }
  if (!scene->mRootNode || scene->mNumMeshes == 0) fail_file(path, "no faces");

  SceneFlattener flat(*scene, path);
  flat.linear_colors = ext == ".gltf" || ext == ".glb";
  flat.visit(*scene->mRootNode, aiMatrix4x4());
  Mesh mesh = std::move(flat.mesh);
  if (!flat.all_uvs) {  // partial UVs would leave some faces without a place in the atlas
    mesh.uvs.clear();
    mesh.uv_faces.clear();
  }
  if (flat.all_normals) mesh.normals = normals_from_sums(flat.normal_sums);
  if (!flat.all_colors) mesh.colors.clear();
  for (unsigned i = 0; i < scene->mNumMaterials; ++i)
    mesh.materials.push_back(scene->mMaterials[i] ? convert_material(*scene, *scene->mMaterials[i], path, options)
                                                  : Material{});
  return mesh;
}

}  // namespace

const char* supported_mesh_extensions() { return ".obj .ply .off .stl .gltf .glb"; }

namespace {

Mesh load_mesh_using(const std::string& path, const MeshLoadOptions& options, bool native_readers) {
  if (options.up != "y" && options.up != "z") fail("--up must be 'y' or 'z', not '" + options.up + "'");
  require_regular_file(path);
  const std::string ext = lower_extension(path);
  static const char* const known[] = {".obj", ".ply", ".off", ".stl", ".gltf", ".glb"};
  if (std::find(std::begin(known), std::end(known), ext) == std::end(known))
    fail_file(path, "unsupported mesh format '" + ext + "' (supported: " + supported_mesh_extensions() + ")");
  std::optional<ObjContents> obj;
  std::optional<Mesh> off;
  std::vector<std::uint8_t> bytes;
  if ((ext == ".obj" || ext == ".off") && native_readers) {
    const MappedFile file(path);
    if (file.size() == 0) fail_file(path, "empty file");
    if (ext == ".obj")
      obj = read_obj(path, file.text());
    else
      off = read_off(path, file.text());
    if (!obj && !off) bytes.assign(file.text().begin(), file.text().end());
  } else {
    bytes = read_file_bytes(path);
    if (bytes.empty()) fail_file(path, "empty file");
  }
  Mesh mesh;
  if (obj) {
    mesh = mesh_from_polygon_soup(obj->soup, path);
    for (const ObjMaterial& m : obj->materials) {
      Material material;
      material.name = m.name;
      material.diffuse = m.diffuse;
      mesh.materials.push_back(m.texture.empty() ? material
                                                 : with_texture_file(std::move(material), m.texture, path, options));
    }
  } else if (off) {
    mesh = std::move(*off);
  } else {
    mesh = load_with_assimp(path, ext, bytes, options);
  }
  if (mesh.positions.empty()) fail_file(path, "no vertices");
  if (mesh.faces.empty()) fail_file(path, "has vertices but no faces");
  if (mesh.positions.size() > kMaxMeshElements || mesh.faces.size() > kMaxMeshElements)
    fail_file(path, "mesh is too large");

  bool any_area = false;
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3f n =
        (mesh.positions[f[1]] - mesh.positions[f[0]]).cross(mesh.positions[f[2]] - mesh.positions[f[0]]);
    if (n.squaredNorm() > 0.f) {
      any_area = true;
      break;
    }
  }
  if (!any_area) fail_file(path, "all faces are degenerate (zero area)");

  for (int& m : mesh.face_material)
    if (m < 0 || m >= static_cast<int>(mesh.materials.size())) m = 0;
  if (mesh.materials.empty()) mesh.face_material.clear();
  if (options.up == "z") convert_z_up_to_y_up(mesh);
  return mesh;
}

}  // namespace

Mesh load_mesh(const std::string& path, const MeshLoadOptions& options) { return load_mesh_using(path, options, true); }

Mesh load_mesh_with_assimp(const std::string& path, const MeshLoadOptions& options) {
  return load_mesh_using(path, options, false);
}

}  // namespace texture
