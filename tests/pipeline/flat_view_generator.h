// A ViewGenerator for the pipeline tests that need no diffusion: every view is one flat grey,
// a different one per view (0.2 + 0.05 * (view index mod 10)), so views can be told apart.
#pragma once

#include <functional>

#include "image/image.h"
#include "pipeline/painter.h"

namespace texture::test {

class FlatViewGenerator : public ViewGenerator {
 public:
  explicit FlatViewGenerator(int size) : size_(size) {}
  Image generate(const ViewDiffusionInput& input, const std::function<void(int, int)>&) override {
    return Image(size_, size_, 3, 0.2f + 0.05f * static_cast<float>(input.view_index % 10));
  }

 private:
  int size_;
};

}  // namespace texture::test
