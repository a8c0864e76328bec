// Atlas packing alone (issue 19): takes a mesh that already has a UV atlas (for instance the
// `_uv.obj` / `_uv.glb` that `texture unwrap` or dense_bench --keep wrote), splits it into its UV
// charts (faces joined through shared UV vertices), packs those charts again with
// atlas::pack_charts and prints the packing's wall and CPU time, the chart count and the resulting
// utilisation and overlap (atlas_stats.h, atlas_check.py's definitions). The charts keep their shapes
// and relative sizes, so this times the packer on real dense-mesh charts without the segmentation
// and LSCM work in front of it.
//   ./build/bench/pack_bench MESH [--resolution 1024] [--gutter 4] [--repeat 1]
// Not a Google Benchmark: one packing of a 4.8M-face atlas takes seconds.
#include <sys/resource.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numeric>
#include <string>
#include <vector>

#include "atlas/atlas_stats.h"
#include "atlas/pack.h"
#include "core/error.h"
#include "core/stopwatch.h"
#include "io/mesh_io.h"

namespace texture {
namespace {

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

int find_root(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

// The mesh's UV charts as packer input, in texel units of the atlas they came from (every chart of
// one atlas shares one density, so their relative sizes are kept). *slot maps each UV index to
// (chart, local vertex).
std::vector<atlas::PackChart> uv_charts(const Mesh& mesh, int resolution, std::vector<std::pair<int, int>>* slot) {
  std::vector<int> parent(mesh.uvs.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& t : mesh.uv_faces) {
    if (t[0] < 0) continue;
    for (int k = 1; k < 3; ++k) {
      const int a = find_root(parent, t[0]), b = find_root(parent, t[k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  std::vector<int> chart_of_root(mesh.uvs.size(), -1);
  std::vector<atlas::PackChart> charts;
  slot->assign(mesh.uvs.size(), {-1, -1});
  for (const auto& t : mesh.uv_faces) {
    if (t[0] < 0 || t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;  // degenerate: no texel
    const int root = find_root(parent, t[0]);
    if (chart_of_root[root] < 0) {
      chart_of_root[root] = static_cast<int>(charts.size());
      charts.emplace_back();
    }
    const int c = chart_of_root[root];
    Eigen::Vector3i tri;
    for (int k = 0; k < 3; ++k) {
      auto& s = (*slot)[t[k]];
      if (s.first < 0) {
        s = {c, static_cast<int>(charts[c].points.size())};
        charts[c].points.push_back(mesh.uvs[t[k]].cast<double>() * resolution);
      }
      tri[k] = s.second;
    }
    charts[c].triangles.push_back(tri);
  }
  return charts;
}

int run(int argc, char** argv) {
  std::string path;
  int resolution = 1024, gutter = 4, repeat = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() {
      if (i + 1 >= argc) fail("pack_bench: " + a + " needs a value");
      return std::atoi(argv[++i]);
    };
    if (a == "--resolution")
      resolution = value();
    else if (a == "--gutter")
      gutter = value();
    else if (a == "--repeat")
      repeat = value();
    else if (!a.empty() && a[0] == '-')
      fail("pack_bench: unknown option " + a);
    else
      path = a;
  }
  if (path.empty())
    fail(
        "usage: pack_bench MESH_WITH_UVS [--resolution N] [--gutter N] "
        "[--repeat N]");
  const auto load_start = SteadyClock::now();
  Mesh mesh = load_mesh(path);
  if (!mesh.has_uvs()) fail("pack_bench: " + path + " has no UVs");
  std::printf("loaded %s: %zu faces in %.2f s\n", path.c_str(), mesh.faces.size(), seconds_since(load_start));
  std::vector<std::pair<int, int>> slot;
  const std::vector<atlas::PackChart> input = uv_charts(mesh, resolution, &slot);
  size_t triangles = 0;
  for (const auto& c : input) triangles += c.triangles.size();
  std::printf("%zu charts, %zu triangles\n", input.size(), triangles);
  // Chart sizes in texels of the input atlas: the gutter around each chart costs most where there
  // are many small ones.
  const double bounds[] = {16, 64, 256, 1024, 1e300};
  int count[5] = {0};
  double area[5] = {0};
  for (const auto& c : input) {
    double a = 0;
    for (const auto& t : c.triangles) {
      const Eigen::Vector2d e1 = c.points[t[1]] - c.points[t[0]], e2 = c.points[t[2]] - c.points[t[0]];
      a += 0.5 * std::abs(e1.x() * e2.y() - e1.y() * e2.x());
    }
    int b = 0;
    while (a >= bounds[b]) ++b;
    ++count[b], area[b] += a;
  }
  std::printf(
      "charts by area in input texels: <16: %d (%.0f), <64: %d (%.0f), "
      "<256: %d (%.0f), <1024: %d (%.0f), "
      "more: %d (%.0f)\n",
      count[0], area[0], count[1], area[1], count[2], area[2], count[3], area[3], count[4], area[4]);
  for (int r = 0; r < repeat; ++r) {
    std::vector<atlas::PackChart> charts = input;
    const double cpu0 = cpu_seconds();
    const auto start = SteadyClock::now();
    const atlas::PackResult result = atlas::pack_charts(charts, resolution, gutter);
    const double wall = seconds_since(start), cpu = cpu_seconds() - cpu0;
    for (size_t v = 0; v < mesh.uvs.size(); ++v)
      if (slot[v].first >= 0) mesh.uvs[v] = charts[slot[v].first].points[slot[v].second].cast<float>();
    const UnwrapStats s = atlas::measure_atlas(mesh, resolution);
    std::printf(
        "pack: wall %.2f s, cpu %.2f s, gutter %d, utilisation %.4f, "
        "overlap %.6f, charts %d\n",
        wall, cpu, result.gutter, s.utilization, s.overlap, s.charts);
  }
  return 0;
}

}  // namespace
}  // namespace texture

int main(int argc, char** argv) {
  try {
    return texture::run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
