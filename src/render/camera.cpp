#include "render/camera.h"

#include <cmath>
#include <filesystem>
#include <sstream>

#include <Eigen/Geometry>

#include "core/error.h"
#include "core/file_util.h"

namespace texture {
namespace {

constexpr float kPi = 3.14159265358979323846f;
float radians(float deg) { return deg * (kPi / 180.f); }

}  // namespace

Eigen::Vector3f Camera::forward() const {
  const Eigen::Vector3f f = target - eye;
  const float n = f.norm();
  return n > 0.f ? Eigen::Vector3f(f / n) : Eigen::Vector3f(0.f, 0.f, -1.f);
}

Eigen::Vector3f Camera::right() const {
  Eigen::Vector3f r = forward().cross(up);
  const float n = r.norm();
  // Looking straight along `up`: camera_check.py's fallback, so both agree at polar 0 / 180.
  if (n < 1e-6f) return Eigen::Vector3f(1.f, 0.f, 0.f);
  return r / n;
}

Eigen::Vector3f Camera::camera_up() const { return right().cross(forward()); }

Eigen::Matrix4f Camera::view_matrix() const {
  const Eigen::Vector3f r = right(), u = camera_up(), b = backward();
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m.block<1, 3>(0, 0) = r.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = b.transpose();
  m(0, 3) = -r.dot(eye);
  m(1, 3) = -u.dot(eye);
  m(2, 3) = -b.dot(eye);
  return m;
}

float Camera::tan_half_y() const { return std::tan(radians(fov_deg) * 0.5f); }
float Camera::tan_half_x() const {
  const float aspect = height > 0 ? static_cast<float>(width) / height : 1.f;
  return tan_half_y() * aspect;
}

Eigen::Matrix4f Camera::projection_matrix(float near_plane, float far_plane) const {
  Eigen::Matrix4f p = Eigen::Matrix4f::Zero();
  p(0, 0) = 1.f / tan_half_x();
  p(1, 1) = 1.f / tan_half_y();
  p(2, 2) = -(far_plane + near_plane) / (far_plane - near_plane);
  p(2, 3) = -2.f * far_plane * near_plane / (far_plane - near_plane);
  p(3, 2) = -1.f;
  return p;
}

Eigen::Vector3f Camera::to_camera(const Eigen::Vector3f& world) const {
  const Eigen::Vector3f d = world - eye;
  return {d.dot(right()), d.dot(camera_up()), d.dot(backward())};
}

Eigen::Vector3f Camera::project(const Eigen::Vector3f& world) const {
  const Eigen::Vector3f c = to_camera(world);
  const float depth = -c.z();
  const float xn = c.x() / (depth * tan_half_x());  // NDC, +1 at the right edge
  const float yn = c.y() / (depth * tan_half_y());  // NDC, +1 at the top edge
  return {(xn + 1.f) * 0.5f * width, (1.f - yn) * 0.5f * height, depth};
}

Eigen::Vector3f Camera::ray(float pixel_x, float pixel_y) const {
  const float xn = 2.f * pixel_x / width - 1.f;
  const float yn = 1.f - 2.f * pixel_y / height;
  const Eigen::Vector3f d = forward() + right() * (xn * tan_half_x()) + camera_up() * (yn * tan_half_y());
  return d.normalized();
}

Camera orbit_camera(const ViewSpec& view, const CameraConfig& config, int size) {
  if (!std::isfinite(view.azimuth_deg) || !std::isfinite(view.polar_deg) || !std::isfinite(view.radius))
    fail("view: non-finite angle or radius");
  if (!(view.radius > 0.f)) fail("view: the radius must be positive");
  if (size < 1) fail("view: the render size must be positive");
  if (!(config.fov_deg > 0.f && config.fov_deg < 180.f)) fail("camera: fov_deg must be in (0, 180)");
  const float a = radians(view.azimuth_deg), p = radians(view.polar_deg), r = view.radius;
  Camera cam;
  cam.eye = Eigen::Vector3f(r * std::sin(p) * std::sin(a), r * std::cos(p), r * std::sin(p) * std::cos(a));
  cam.target = Eigen::Vector3f(config.look_at[0], config.look_at[1], config.look_at[2]);
  cam.up = Eigen::Vector3f(0.f, 1.f, 0.f);
  cam.fov_deg = config.fov_deg;
  cam.width = size;
  cam.height = size;
  return cam;
}

std::string direction_word(const ViewSpec& view, const CameraConfig& config) {
  const float az = view.azimuth_deg, polar = view.polar_deg;
  const float half = config.front_half_deg, over = config.overhead_deg;
  if (!std::isfinite(az) || !std::isfinite(polar)) fail("view: non-finite angle");
  if (config.direction_rule == "fixed") {
    if (polar <= over) return "overhead";
    if (polar >= 180.f - over) return "bottom";
    float a = std::fmod(az, 360.f);
    if (a < 0.f) a += 360.f;
    if (a < half || a >= 360.f - half) return "front";
    if (a < 180.f - half) return "left";
    if (a < 180.f + half) return "back";
    return "right";
  }
  if (config.direction_rule == "reference") {
    // get_view_direction(thetas, phis, overhead, front) with front = front_range = 2 * half:
    // res starts at 0 (front); its own front test (phi >= 2pi - front/2 AND phi < front/2)
    // is never true; the other sectors are assigned in this order, then overhead / bottom.
    std::string word = "front";
    if (az >= half && az < 180.f - half) word = "left";
    if (az >= 180.f - half && az < 180.f + half) word = "back";
    if (az >= 180.f + half && az < 360.f - half) word = "right";
    if (polar <= over) word = "overhead";
    if (polar >= 180.f - over) word = "bottom";
    return word;
  }
  fail("camera: unknown direction_rule '" + config.direction_rule + "' (fixed | reference)");
}

ViewSpec parse_view_spec(const std::string& text) {
  float values[3];
  std::size_t pos = 0;
  for (int i = 0; i < 3; ++i) {
    const std::size_t end = text.find(',', pos);
    if ((i < 2) != (end != std::string::npos)) fail("--view " + text + ": expected AZ,POLAR,R");
    const std::string part = text.substr(pos, i < 2 ? end - pos : std::string::npos);
    std::size_t used = 0;
    try {
      values[i] = std::stof(part, &used);
    } catch (const std::exception&) {
      fail("--view " + text + ": expected AZ,POLAR,R (numbers)");
    }
    if (used != part.size() || !std::isfinite(values[i])) fail("--view " + text + ": expected AZ,POLAR,R (numbers)");
    pos = end + 1;
  }
  if (!(values[2] > 0.f)) fail("--view " + text + ": the radius must be positive");
  if (values[1] < 0.f || values[1] > 180.f) fail("--view " + text + ": the polar angle must be in [0, 180]");
  return ViewSpec{values[0], values[1], values[2]};
}

std::vector<ViewSpec> parse_view_list(const std::string& text) {
  std::string list = text;
  if (std::filesystem::is_regular_file(text)) {
    list.clear();
    std::stringstream file(read_file_text(text));
    std::string line;
    while (std::getline(file, line)) {
      const auto hash = line.find('#');
      if (hash != std::string::npos) line.resize(hash);
      line.erase(0, line.find_first_not_of(" \t\r"));
      line.erase(line.find_last_not_of(" \t\r") + 1);
      if (!line.empty()) list += (list.empty() ? "" : ";") + line;
    }
  }
  std::vector<ViewSpec> views;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ';'))
    if (!item.empty()) views.push_back(parse_view_spec(item));
  if (views.empty()) fail("--views " + text + ": no views");
  return views;
}

}  // namespace texture
