// Loads a mesh, gives it a UV atlas when it has none, renders it from the method's views and
// says how much of its surface they see; writes the renders and the mesh with its atlas.
//
//   unwrap_and_render MESH OUT_DIR
#include <texture/texture.h>

#include <cstdio>
#include <exception>
#include <string>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s MESH OUT_DIR\n", argv[0]);
    return 2;
  }
  const std::string out = argv[2];
  try {
    texture::api::Mesh mesh = texture::api::Mesh::load(argv[1]);
    std::printf("texture.cpp %s: %zu vertices, %zu faces\n", texture::api::version().c_str(), mesh.vertex_count(),
                mesh.face_count());
    if (!mesh.has_uvs()) {
      const texture::api::UnwrapStats s = mesh.unwrap(512);
      std::printf("unwrapped: %d charts, %.0f%% of the atlas used, %.2f s\n", s.charts, 100 * s.utilization, s.seconds);
    }
    const std::vector<texture::api::View> views = texture::api::default_views();
    texture::api::RenderSettings settings;
    settings.size = 256;
    for (std::size_t i = 0; i < views.size(); ++i) {
      settings.output = texture::api::RenderOutput::color;
      texture::api::render(mesh, views[i], settings).save_png(out + "/view" + std::to_string(i) + ".png");
      settings.output = texture::api::RenderOutput::mask;
      texture::api::render(mesh, views[i], settings).save_png(out + "/mask" + std::to_string(i) + ".png");
    }
    const texture::api::Coverage c = texture::api::coverage(mesh, views);
    std::printf("%zu views: unseen %.2f%%, grazing %.2f%% of the visible surface; %.2f%% enclosed\n", c.views.size(),
                100 * c.unseen_fraction, 100 * c.grazing_fraction, 100 * c.enclosed_fraction);
    mesh.save(out + "/mesh.glb");
    std::printf("wrote %zu views, their masks and mesh.glb to %s\n", views.size(), out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
