// A ViewGenerator for the surface fill's tests (issue 28): every view paints the same colour
// field, a smooth function of surface position, so the atlas is that field wherever a view
// painted it and the fill can be measured against it elsewhere. The generator renders its view
// again (the fixed schedule's view input.view_index) to know the position under each pixel of
// the crop, using the painter's crop box.
#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>

#include "core/method_config.h"
#include "geometry/mesh.h"
#include "image/image.h"
#include "image/mask.h"
#include "paint/crop.h"
#include "pipeline/painter.h"
#include "render/camera.h"
#include "render/rasterizer.h"

namespace texture::test {

class GradientViewGenerator : public ViewGenerator {
 public:
  using Field = std::function<std::array<float, 3>(const Eigen::Vector3f&)>;
  GradientViewGenerator(const Mesh& mesh, const MethodConfig& config, Field field)
      : mesh_(mesh), config_(config), field_(std::move(field)) {}

  Image generate(const ViewDiffusionInput& input, const std::function<void(int, int)>&) override {
    const int size = config_.crop.image_size, render = config_.camera.render_size;
    const RasterFrame frame =
        rasterize(mesh_, orbit_camera(config_.camera.views.at(input.view_index), config_.camera, render));
    Mask object(frame.width, frame.height);
    object.data = frame.mask;
    const CropBox box = get_nonzero_region(object, config_.crop.crop_scale);
    Image out(size, size, 3, 0.5f);
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const int rx = std::min(render - 1, box.min_w + static_cast<int>((x + 0.5f) * box.width() / size));
        const int ry = std::min(render - 1, box.min_h + static_cast<int>((y + 0.5f) * box.height() / size));
        const std::size_t p = static_cast<std::size_t>(ry) * render + rx;
        const int f = frame.face_id[p];
        if (f < 0) continue;
        const auto& t = mesh_.faces[f];
        const Eigen::Vector3f pos = frame.barycentric[3 * p] * mesh_.positions[t[0]] +
                                    frame.barycentric[3 * p + 1] * mesh_.positions[t[1]] +
                                    frame.barycentric[3 * p + 2] * mesh_.positions[t[2]];
        const auto c = field_(pos);
        for (int ch = 0; ch < 3; ++ch) out.at(x, y, ch) = c[ch];
      }
    return out;
  }

 private:
  const Mesh& mesh_;
  const MethodConfig& config_;
  Field field_;
};

}  // namespace texture::test
