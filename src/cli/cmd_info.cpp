// `texture info MESH`: what a mesh file holds (counts, bounding box, topology, attributes).
#include <CLI/CLI.hpp>

#include <cstdio>

#include <nlohmann/json.hpp>

#include "cli/mesh_flags.h"
#include "cli/registry.h"
#include "geometry/topology.h"
#include "io/mesh_io.h"

namespace texture::cli {
namespace {

struct InfoArgs {
  std::string mesh;
  bool json = false;
  std::string up = "y";
  bool allow_external_files = false;
};

void print_info(const InfoArgs& args) {
  MeshLoadOptions options;
  options.up = args.up;
  options.allow_external_files = args.allow_external_files;
  // A texture is checked by its header, with load_mesh's errors: info needs no pixels.
  options.texture_headers_only = true;
  const Mesh mesh = load_mesh(args.mesh, options);
  MeshStats s = compute_mesh_stats(mesh);
  for (const Material& m : mesh.materials) s.has_texture = s.has_texture || !m.diffuse_texture_path.empty();
  if (args.json) {
    nlohmann::json j;
    j["file"] = args.mesh;
    j["vertices"] = s.vertices;
    j["faces"] = s.faces;
    j["bbox_min"] = {s.bbox_min.x(), s.bbox_min.y(), s.bbox_min.z()};
    j["bbox_max"] = {s.bbox_max.x(), s.bbox_max.y(), s.bbox_max.z()};
    j["surface_area"] = s.surface_area;
    j["connected_components"] = s.connected_components;
    j["edges"] = s.edges;
    j["boundary_edges"] = s.boundary_edges;
    j["non_manifold_edges"] = s.non_manifold_edges;
    j["degenerate_faces"] = s.degenerate_faces;
    j["unreferenced_vertices"] = s.unreferenced_vertices;
    j["has_uvs"] = s.has_uvs;
    j["uv_vertices"] = mesh.uvs.size();
    j["has_normals"] = s.has_normals;
    j["materials"] = s.materials;
    j["has_texture"] = s.has_texture;
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf("file:                  %s\n", args.mesh.c_str());
  std::printf("vertices:              %zu\n", s.vertices);
  std::printf("faces:                 %zu\n", s.faces);
  std::printf("bounding box:          [%g, %g, %g] .. [%g, %g, %g]\n", s.bbox_min.x(), s.bbox_min.y(), s.bbox_min.z(),
              s.bbox_max.x(), s.bbox_max.y(), s.bbox_max.z());
  std::printf("surface area:          %g\n", s.surface_area);
  std::printf("connected components:  %zu\n", s.connected_components);
  std::printf("boundary edges:        %zu\n", s.boundary_edges);
  std::printf("non-manifold edges:    %zu\n", s.non_manifold_edges);
  std::printf("degenerate faces:      %zu\n", s.degenerate_faces);
  std::printf("unreferenced vertices: %zu\n", s.unreferenced_vertices);
  std::printf("uvs:                   %s\n",
              s.has_uvs ? ("yes (" + std::to_string(mesh.uvs.size()) + ")").c_str() : "no");
  std::printf("normals:               %s\n", s.has_normals ? "yes" : "no");
  std::printf("materials:             %zu%s\n", s.materials, s.has_texture ? " (textured)" : "");
}

void setup_info(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  auto* cmd = app.add_subcommand("info", "Show a mesh's counts, bounding box, topology and attributes");
  cmd->add_option("MESH", args->mesh, std::string("Mesh file (") + supported_mesh_extensions() + ")")->required();
  cmd->add_flag("--json", args->json, "Print JSON instead of text");
  add_allow_external_files(*cmd, args->allow_external_files);
  add_up_axis(*cmd, args->up);
  cmd->callback([args] { print_info(*args); });
}

}  // namespace

TEXTURE_COMMAND("info", setup_info);

}  // namespace texture::cli
