// Dense meshes (issue 19): builds 75k / 300k / 1.2M / 4.8M-face meshes from
// CGAL's bunny00 by 4-way subdivision with seeded jitter (so the new faces are
// not coplanar with their parent), writes them as OBJ / PLY / OFF / GLB to a
// temp folder, and measures per size: load of each format, unwrap (with the
// atlas quality), export of the unwrapped mesh (OBJ, GLB) and the reload of
// that OBJ, and one painting view's geometric half (1200^2 render + trimap +
// direct projection into the atlas; no networks). Each size runs in its own
// child process, and each stage's peak RSS is measured from a reset high-water
// mark (/proc/self/clear_refs), so a number belongs to its stage (it includes
// what the process already holds: the mesh).
//   ./build/bench/dense_bench [--levels 0,1,2,3] [--stages
//   load,unwrap,export,view,vertex,fill] [--keep DIR]
//                             [--mesh NAME]
// --keep DIR keeps the generated files there (for timing the CLI on them,
// docs/PERFORMANCE.md). Not a Google Benchmark: each stage runs once, the sizes
// are too large to repeat.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "atlas/unwrap.h"
#include "bench_main.h"
#include "core/memory.h"
#include "core/method_config.h"
#include "core/seed_mix.h"
#include "core/stopwatch.h"
#include "image/image.h"
#include "io/glb_export.h"
#include "io/mesh_io.h"
#include "io/obj_export.h"
#include "paint/projection.h"
#include "paint/surface_fill.h"
#include "paint/texel_taps.h"
#include "paint/trimap.h"
#include "paint/vertex_colors.h"
#include "render/camera.h"
#include "render/rasterizer.h"

namespace texture {
namespace {

namespace fs = std::filesystem;

// Resident-set high-water mark of this process in MiB, and its reset (Linux
// >= 4.0).
double peak_rss_mib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;
  return 0;
}
void reset_peak_rss() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
}

// User + system CPU seconds of this process (all threads): on a shared machine the wall time
// says how long one waited, the CPU time how much work there was.
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double uniform(std::uint64_t seed) { return (splitmix64(seed) >> 11) * (1.0 / 9007199254740992.0); }

// One 4-way subdivision: a vertex at every edge midpoint, each triangle into
// four. The new vertex moves by up to 5% of its edge length per axis in a
// direction seeded by the edge (so the result is the same whatever the face
// order), which bends the four children off their parent's plane as a scan's
// noise would.
Mesh subdivide(const Mesh& in, std::uint64_t seed) {
  Mesh out;
  out.positions = in.positions;
  out.faces.reserve(4 * in.faces.size());
  std::unordered_map<std::uint64_t, int> midpoint;
  midpoint.reserve(3 * in.faces.size() / 2 + 16);
  auto mid = [&](int a, int b) {
    const std::uint64_t lo = std::min(a, b), hi = std::max(a, b), key = (lo << 32) | hi;
    auto [it, inserted] = midpoint.emplace(key, static_cast<int>(out.positions.size()));
    if (inserted) {
      const Eigen::Vector3f pa = in.positions[a], pb = in.positions[b];
      const float len = (pb - pa).norm();
      const std::uint64_t s = mix64(seed ^ key);
      const Eigen::Vector3f dir(uniform(s) - 0.5, uniform(s + 1) - 0.5, uniform(s + 2) - 0.5);
      out.positions.push_back(0.5f * (pa + pb) + 0.1f * len * dir);
    }
    return it->second;
  };
  for (const auto& f : in.faces) {
    const int a = f[0], b = f[1], c = f[2];
    const int ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
    out.faces.emplace_back(a, ab, ca);
    out.faces.emplace_back(ab, b, bc);
    out.faces.emplace_back(ca, bc, c);
    out.faces.emplace_back(ab, bc, ca);
  }
  return out;
}

void write_off(const std::string& path, const Mesh& m) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write " + path);
  std::fprintf(f, "OFF\n%zu %zu 0\n", m.positions.size(), m.faces.size());
  for (const auto& p : m.positions) std::fprintf(f, "%.7g %.7g %.7g\n", p.x(), p.y(), p.z());
  for (const auto& t : m.faces) std::fprintf(f, "3 %d %d %d\n", t[0], t[1], t[2]);
  std::fclose(f);
}

// Binary little-endian PLY, the layout scanners and MeshLab write.
void write_ply(const std::string& path, const Mesh& m) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write " + path);
  std::fprintf(f,
               "ply\nformat binary_little_endian 1.0\nelement vertex "
               "%zu\nproperty float x\nproperty float y\n"
               "property float z\nelement face %zu\nproperty list uchar int "
               "vertex_indices\nend_header\n",
               m.positions.size(), m.faces.size());
  for (const auto& p : m.positions) std::fwrite(p.data(), sizeof(float), 3, f);
  for (const auto& t : m.faces) {
    const unsigned char n = 3;
    std::fwrite(&n, 1, 1, f);
    std::fwrite(t.data(), sizeof(int), 3, f);
  }
  std::fclose(f);
}

struct Stage {
  std::string name;
  double seconds = 0, cpu = 0, peak_mib = 0;
  std::string note;
};

Stage timed(const std::string& name, const std::function<std::string()>& fn) {
  reset_peak_rss();
  const auto start = SteadyClock::now();
  const double cpu0 = cpu_seconds();
  Stage s{name, 0, 0, 0, ""};
  s.note = fn();
  s.seconds = seconds_since(start);
  s.cpu = cpu_seconds() - cpu0;
  s.peak_mib = peak_rss_mib();
  std::printf("  %-20s %8.3f s wall %8.3f s cpu  peak %6.0f MiB  %s\n", name.c_str(), s.seconds, s.cpu, s.peak_mib,
              s.note.c_str());
  std::fflush(stdout);
  return s;
}

std::string fmt(const char* f, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c, d);
  return buf;
}

// The same painting view's geometric half with the vertices as the unknowns (`--colors vertex`,
// issue 28): render of the vertex colours, trimap, the direct fit onto the vertices; then the
// PSNR of the fitted colours' render against the view where m_s > 0, and the fill of the
// vertices the view did not paint (most of them).
void vertex_view(const Mesh& mesh, const MethodConfig& cfg, const Camera& camera, const Image& target) {
  const auto& dc = cfg.trimap.default_color;
  Image colors = vertex_color_image(mesh.positions.size(), 3, dc);
  Image meta = vertex_color_image(mesh.positions.size(), 3, {0.f, 0.f, 0.f});
  std::vector<std::uint8_t> painted(mesh.positions.size(), 0);
  for (const std::string pass : {"vertex view (cold)", "vertex view (warm)"}) {
    RasterFrame frame;
    Image rgb_raw, z_cache;
    TrimapInputs ti;
    Trimap trimap;
    ProjectionMask mask;
    ProjectionResult r;
    reset_peak_rss();
    const auto view_start = SteadyClock::now();
    const double view_cpu0 = cpu_seconds();
    timed((pass + " render").c_str(), [&] {
      rasterize_into(mesh, camera, frame);
      rgb_raw = render_vertex_colors(frame, mesh, colors, &target, true, &painted, dc);
      z_cache = render_vertex_colors(frame, mesh, meta, nullptr, false);
      return fmt("%.0f^2", frame.width);
    });
    timed((pass + " trimap").c_str(), [&] {
      ti = trimap_inputs_from_render(frame, rgb_raw, z_cache);
      trimap = calculate_trimap(ti, TrimapMode::generation, cfg.trimap);
      return std::string();
    });
    timed((pass + " projection").c_str(), [&] {
      ProjectBackInputs pb;
      pb.frame = &frame;
      pb.background = target;
      pb.target = target;
      pb.update_mask = trimap.update;
      pb.z_normals = ti.z_normals;
      pb.vertex_mesh = &mesh;
      r = project_back(pb, z_cache, colors, meta, cfg.projection, &mask);
      return fmt("direct onto %.0f vertices, %.0f + %.0f CG iterations", mesh.positions.size(), r.iterations_rgb,
                 r.iterations_meta);
    });
    std::printf("  %-20s %8.3f s wall %8.3f s cpu  peak %6.0f MiB\n", (pass + " total").c_str(),
                seconds_since(view_start), cpu_seconds() - view_cpu0, peak_rss_mib());
    double sum = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < frame.pixels(); ++i) {
      if (!(mask.weights.data[i] > 0.f) || !frame.mask[i]) continue;
      for (int c = 0; c < 3; ++c) {
        const double d = r.rgb_render.data[3 * i + c] - target.data[3 * i + c];
        sum += d * d;
      }
      n += 3;
      for (int k = 0; k < 3; ++k) painted[static_cast<std::size_t>(mesh.faces[frame.face_id[i]][k])] = 1;
    }
    std::printf("  %-20s %8.1f dB PSNR of the fitted colours' render where m_s > 0 (%.0f pixels)\n",
                (pass + " fit").c_str(), n ? 10 * std::log10(1.0 / (sum / static_cast<double>(n))) : 0.0, n / 3.0);
  }
  const auto fill_start = SteadyClock::now();
  const double fill_cpu0 = cpu_seconds();
  const std::vector<std::uint8_t> filled = fill_vertices_from_surface(mesh, colors, painted);
  std::size_t count = 0;
  for (const auto f : filled) count += f;
  std::printf("  %-20s %8.3f s wall %8.3f s cpu  %zu of %zu vertices filled\n", "vertex fill",
              seconds_since(fill_start), cpu_seconds() - fill_cpu0, count, mesh.positions.size());
}

// One size, in the child process.
// `stages` picks what runs (a profiler wants one stage alone): "load",
// "unwrap", "export", "view"; export and view need unwrap. The meshes are
// written only when missing.
void run_level(const std::string& source, int level, const fs::path& dir, const std::string& stages) {
  auto want = [&](const char* s) { return stages.find(s) != std::string::npos; };
  Mesh mesh = load_mesh(source);
  for (int l = 0; l < level; ++l) mesh = subdivide(mesh, 0x19u + l);
  const std::string base = (dir / ("dense" + std::to_string(mesh.faces.size()))).string();
  std::printf("level %d: %zu faces, %zu vertices (%s.*)\n", level, mesh.faces.size(), mesh.positions.size(),
              base.c_str());
  if (!fs::exists(base + ".glb")) {
    save_obj(base + ".obj", mesh, nullptr);
    write_ply(base + ".ply", mesh);
    write_off(base + ".off", mesh);
    save_glb(base + ".glb", mesh, nullptr);
  }
  mesh = Mesh();

  MeshLoadOptions no_textures;
  no_textures.load_textures = false;
  if (want("load"))
    for (const char* ext : {".obj", ".ply", ".off", ".glb"})
      timed(std::string("load ") + (ext + 1), [&] {
        const Mesh m = load_mesh(base + ext, no_textures);
        return fmt("%.0f faces, %.0f MB file", m.faces.size(), fs::file_size(base + ext) / 1e6);
      });

  mesh = load_mesh(base + ".off", no_textures);
  const MethodConfig cfg;
  UnwrapOptions u;
  u.resolution = cfg.atlas.texture_size;
  if (!want("unwrap")) return;
  timed("unwrap", [&] {
    const UnwrapStats s = unwrap(mesh, u);
    return fmt("charts %.0f util %.3f stretch %.3f overlap %.2g", s.charts, s.utilization, s.stretch_l2, s.overlap);
  });
  const std::string unwrapped = base + "_uv.obj";
  if (want("export")) {
    timed("export obj", [&] {
      save_obj(unwrapped, mesh, nullptr);
      return fmt("%.0f MB", fs::file_size(unwrapped) / 1e6);
    });
    timed("load obj with uvs", [&] { return fmt("%.0f faces", load_mesh(unwrapped, no_textures).faces.size()); });
    timed("export glb", [&] {
      save_glb(base + "_uv.glb", mesh, nullptr);
      return fmt("%.0f MB", fs::file_size(base + "_uv.glb") / 1e6);
    });
  }
  if (!want("view")) return;

  // One painting view without the diffusion, as projection_bench.cpp does on
  // bunny00.
  normalize_mesh(mesh, cfg.geometry.normalize_scale, cfg.geometry.normalize_y_shift);
  const int size = cfg.camera.render_size, n = cfg.atlas.texture_size;
  const Camera camera = orbit_camera(cfg.camera.views[0], cfg.camera, size);
  Image atlas(n, n, 3), meta(n, n, 3, 0.f), target(size, size, 3, 0.5f);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) target.at(x, y, 0) = 0.5f + 0.3f * std::sin(0.05f * x);
  const auto& dc = cfg.trimap.default_color;
  for (std::size_t i = 0; i < static_cast<std::size_t>(n) * n; ++i)
    for (int c = 0; c < 3; ++c) atlas.data[3 * i + c] = dc[c];
  // Twice: the first (cold) view of a process pays the page faults of fresh 1200^2 buffers and
  // the allocator's growth; the second is what every later view of a paint run costs.
  for (const std::string pass : {"view (cold)", "view (warm)"}) {
    RasterFrame frame;
    Image rgb_raw, z_cache;
    TrimapInputs ti;
    Trimap trimap;
    reset_peak_rss();
    const auto view_start = SteadyClock::now();
    const double view_cpu0 = cpu_seconds();
    timed((pass + " render").c_str(), [&] {
      rasterize_into(mesh, camera, frame);
      rgb_raw = render_from_frame(frame, atlas, &target, true);
      z_cache = render_from_frame(frame, meta, nullptr, false);
      return fmt("%.0f^2", size);
    });
    timed((pass + " trimap").c_str(), [&] {
      ti = trimap_inputs_from_render(frame, rgb_raw, z_cache);
      trimap = calculate_trimap(ti, TrimapMode::generation, cfg.trimap);
      return std::string();
    });
    timed((pass + " projection").c_str(), [&] {
      ProjectBackInputs pb;
      pb.frame = &frame;
      pb.background = target;
      pb.target = target;
      pb.update_mask = trimap.update;
      pb.z_normals = ti.z_normals;
      const ProjectionResult r = project_back(pb, z_cache, atlas, meta, cfg.projection);
      return fmt("direct, %.0f + %.0f CG iterations", r.iterations_rgb, r.iterations_meta);
    });
    std::printf("  %-20s %8.3f s wall %8.3f s cpu  peak %6.0f MiB\n", (pass + " total").c_str(),
                seconds_since(view_start), cpu_seconds() - view_cpu0, peak_rss_mib());
  }
  if (want("vertex")) vertex_view(mesh, cfg, camera, target);
  if (!want("fill")) return;
  // The atlas finishing after that one view (issue 28): everything the view did not paint --
  // more than half the surface -- is filled from the surface around it, then padded.
  std::vector<std::uint8_t> painted(static_cast<std::size_t>(n) * n, 0);
  for (std::size_t i = 0; i < painted.size(); ++i) {
    float l1 = 0.f;
    for (int c = 0; c < 3; ++c) l1 += std::fabs(atlas.data[3 * i + c] - dc[c]);
    painted[i] = l1 >= cfg.trimap.sentinel_l1;
  }
  SurfaceFillStats fill;
  const double fill_cpu0 = cpu_seconds();
  timed("fill + pad", [&] {
    finish_atlas(mesh, atlas, painted, cfg.atlas.gutter, nullptr, &fill);
    return fmt("%.0f texels filled, %.0f levels", fill.filled_texels, fill.levels);
  });
  std::printf("  %-20s %8.3f s wall (fill alone) %8.3f s cpu (fill + pad)\n", "fill", fill.seconds,
              cpu_seconds() - fill_cpu0);
}

}  // namespace
}  // namespace texture

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  texture::keep_freed_memory_for_reuse();
  std::vector<int> levels = {0, 1, 2, 3};
  std::string keep, name = "bunny00", stages = "load,unwrap,export,view";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--levels" && i + 1 < argc) {
      levels.clear();
      std::stringstream ss(argv[++i]);
      for (std::string t; std::getline(ss, t, ',');) levels.push_back(std::atoi(t.c_str()));
    } else if (a == "--keep" && i + 1 < argc) {
      keep = argv[++i];
    } else if (a == "--stages" && i + 1 < argc) {
      stages = argv[++i];
    } else if (a == "--mesh" && i + 1 < argc) {
      name = argv[++i];
    } else {
      std::fprintf(stderr,
                   "usage: dense_bench [--levels 0,1,2,3] [--stages "
                   "load,unwrap,export,view] [--keep DIR] [--mesh CGAL_NAME]\n");
      return 1;
    }
  }
  const std::string source = texture::bench::cgal_mesh_path(name);
  if (!fs::exists(source)) {
    std::fprintf(stderr, "error: missing %s (install libcgal-demo)\n", source.c_str());
    return 1;
  }
  const fs::path dir =
      keep.empty() ? fs::temp_directory_path() / ("texture-dense-" + std::to_string(getpid())) : fs::path(keep);
  fs::create_directories(dir);
  int status_all = 0;
  for (int level : levels) {
    std::fflush(stdout);
    const pid_t pid = fork();
    if (pid == 0) {
      try {
        texture::run_level(source, level, dir, stages);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        std::_Exit(1);
      }
      std::fflush(stdout);
      std::_Exit(0);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      std::fprintf(stderr, "level %d failed (status %d)\n", level, status);
      status_all = 1;
    }
  }
  if (keep.empty()) fs::remove_all(dir);
  return status_all;
}
