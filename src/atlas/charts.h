// Chart segmentation: the surface is cut into charts that are close to developable, so that
// each one flattens with little stretch. Region growing on face normals (in the spirit of
// xatlas and of Sander et al. 2001's chart merging): a chart grows from a seed face through
// manifold edges while every new face stays inside a normal cone around the chart's mean
// normal; compact charts are preferred (a face that closes a concavity is taken first), since
// a short border means short seams and a tight packing.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "geometry/mesh.h"

namespace texture::atlas {

// Per-face geometry and manifold adjacency of a mesh, computed once per unwrap.
struct Surface {
  const Mesh* mesh = nullptr;
  std::vector<Eigen::Vector3d> normals;  // unit face normals (zero for unusable faces)
  std::vector<double> areas;
  std::vector<char> usable;  // distinct indices and a non-zero area
  // neighbor[f][k]: the face across edge (v_k, v_k+1) of f, or -1 when that edge is a border,
  // non-manifold (3+ faces), or joins faces of opposite orientation (they cannot share a chart
  // without folding). neighbor_edge[f][k] is the matching edge index in the neighbour.
  std::vector<std::array<int, 3>> neighbor;
  std::vector<std::array<signed char, 3>> neighbor_edge;
  std::vector<std::array<double, 3>> corner_angles;  // interior angle of each face corner
  std::vector<int> vertex_faces;                     // usable faces around each vertex
};

Surface build_surface(const Mesh& mesh);

// The position of each face of a subset within the subset (-1 for faces outside it), in a
// per-thread array over all faces of the surface: O(1) look-ups without a hash map, and the
// array is cleared (only the subset's entries) when the index goes out of scope. One per
// thread at a time.
class LocalIndex {
 public:
  LocalIndex(const Surface& surface, const std::vector<int>& faces);
  ~LocalIndex();
  LocalIndex(const LocalIndex&) = delete;
  LocalIndex& operator=(const LocalIndex&) = delete;
  int operator()(int face) const { return face < 0 ? -1 : (*slots_)[face]; }

 private:
  const std::vector<int>& faces_;
  std::vector<int>* slots_;
  bool* in_use_;
};

// Groups `faces` (usable faces of `surface`) into charts. Faces join a chart across manifold
// edges only, and only while their normal is within `max_angle_rad` of the chart's
// area-weighted mean normal, and never so that a border vertex of the chart gathers 2 pi of
// surface angle or more (the flattened fan around it would overlap itself). Returns the chart number (0..count-1) of every entry of `faces`,
// numbered in the order charts were started. Deterministic.
std::vector<int> grow_charts(const Surface& surface, const std::vector<int>& faces, double max_angle_rad,
                             int* chart_count);

// Cuts `faces` into two compact halves: two far-apart seed faces (a double sweep of
// shortest paths over face centroids) and a simultaneous shortest-path growth from both, so
// every face goes to its nearer seed. Returns 0/1 per entry of `faces` (2 for faces that no
// seed reaches, when `faces` is not connected). Deterministic.
// With SplitSeeds::extent the seeds are the two faces farthest apart along the longest side
// of the faces' bounding box instead (one shortest-path growth rather than three: cutting a
// chart of a dense scan down to size, where the halves need to be compact, not exactly
// balanced).
enum class SplitSeeds { geodesic, extent };
std::vector<int> split_in_two(const Surface& surface, const std::vector<int>& faces,
                              SplitSeeds seeds = SplitSeeds::geodesic);

}  // namespace texture::atlas
