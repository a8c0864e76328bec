// Cameras and views (METHOD.md section 3). The camera is the reference's kaolin camera
// (Renderer.get_camera_from_view + generate_perspective_projection), written down explicitly:
//   eye = r (sin p sin a, cos p, sin p cos a), a = azimuth, p = polar angle from +Y,
//   looking at CameraConfig::look_at (0, 0.25, 0), up +Y, vertical field of view fov_deg.
// Camera space is kaolin's / OpenGL's: +x right, +y up, the camera looks down -z (so a face
// turned toward the camera has a camera-space normal with z > 0).
// Pixel space: x to the right, y DOWN, row 0 at the top of the image; pixel (col, row) covers
// [col, col + 1) x [row, row + 1), so its centre is (col + 0.5, row + 0.5). This is the
// convention of tests/tools/camera_check.py (OpenGL's look-at and perspective matrices).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/method_config.h"

namespace texture {

struct Camera {
  Eigen::Vector3f eye{0.f, 0.f, 1.5f};
  Eigen::Vector3f target{0.f, 0.f, 0.f};
  Eigen::Vector3f up{0.f, 1.f, 0.f};
  float fov_deg = 60.f;  // vertical field of view
  int width = 0;
  int height = 0;

  // Orthonormal camera basis in world coordinates. `backward` points from the target to the
  // eye (camera-space +z). When the view direction is parallel to `up` (polar 0 or 180),
  // right falls back to +X, as camera_check.py does.
  Eigen::Vector3f forward() const;
  Eigen::Vector3f right() const;
  Eigen::Vector3f camera_up() const;
  Eigen::Vector3f backward() const { return -forward(); }

  // World -> camera (rotation + translation), 4x4 homogeneous.
  Eigen::Matrix4f view_matrix() const;
  // Camera -> OpenGL clip space (x, y in [-w, w], z in [-w, w] between near and far).
  Eigen::Matrix4f projection_matrix(float near_plane, float far_plane) const;
  // tan(fov/2) * aspect and tan(fov/2): the camera-space x/z and y/z at the image edges.
  float tan_half_x() const;
  float tan_half_y() const;

  Eigen::Vector3f to_camera(const Eigen::Vector3f& world) const;
  // (pixel x, pixel y, view depth): view depth = distance along the view axis (> 0 in front
  // of the camera). For a point behind the eye the pixel coordinates are meaningless.
  Eigen::Vector3f project(const Eigen::Vector3f& world) const;
  // Unit world-space direction of the ray from the eye through pixel-space point (x, y)
  // (pixel centres are at +0.5).
  Eigen::Vector3f ray(float pixel_x, float pixel_y) const;
};

// The orbit camera of one view, rendering a square image of `size` x `size` pixels.
Camera orbit_camera(const ViewSpec& view, const CameraConfig& config, int size);

// The direction word appended to the prompt ("{prompt}, {dir} view"): front / left / back /
// right / overhead / bottom, by CameraConfig::direction_rule (see docs/RENDERING.md):
//   "fixed": azimuth taken modulo 360; front |azimuth| < front_half_deg, left
//            [front_half, 180 - front_half), back [180 - front_half, 180 + front_half),
//            right [180 + front_half, 360 - front_half); overhead polar <= overhead_deg,
//            bottom polar >= 180 - overhead_deg (these two override the azimuth).
//   "reference": the reference code's get_view_direction as it runs (front_range = 2 *
//            front_half_deg): its front test can never be true, so "front" is whatever no
//            other sector claims -- including every azimuth outside [0, 360).
// Throws Error for an unknown rule or a non-finite angle.
std::string direction_word(const ViewSpec& view, const CameraConfig& config);

// Parses "AZ,POLAR,R" (degrees, degrees, radius), as the CLI's --view takes it. Throws Error
// naming `text` when it is malformed, non-finite, the radius is not positive or the polar
// angle is outside [0, 180].
ViewSpec parse_view_spec(const std::string& text);

// --views: "AZ,POLAR,R;AZ,POLAR,R;..." or a file with one view a line ('#' starts a comment).
// Throws Error when the list holds no view.
std::vector<ViewSpec> parse_view_list(const std::string& text);

}  // namespace texture
