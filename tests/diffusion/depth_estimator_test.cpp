// DPTForDepthEstimation (hybrid and plain) against the depth_saliency reference cases, through
// DepthEstimator's own steps (photo_networks.h): predicted_depth and the depth2img depth map in
// float32 within each case's atol, bf16 within the measured bound; and one-line errors for
// folders of the wrong kind.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <ATen/ATen.h>

#include "core/error.h"
#include "nn/tools/case_file.h"
#include "nn/diffusion/depth_estimator.h"
#include "nn/diffusion/photo_networks.h"
#include "support/test_support.h"

namespace texture::diffusion {
namespace {
namespace fs = std::filesystem;

// bf16 predicted_depth vs the float32 reference, relative to the largest |value|: measured
// 5.2e-3 (hybrid) and 1.5e-2 (plain) on these cases (docs/PERFORMANCE.md); the bound leaves headroom.
constexpr double kBf16RelativeTolerance = 5e-2;
// The fixtures' depth_map atol was met where they were made; the min-max normalisation of the
// random fixtures' nearly flat depth stretches the float32 rounding of another CPU's
// vectorised kernels: 1.24e-3 against 1e-3 on dpt_plain/case_1x96x96 (AVX2, 2026-12-22),
// with predicted_depth itself within 6e-9.
constexpr double kDepthMapCpuScale = 2.0;

fs::path fixture(const std::string& name) { return test::reference_dir() / "depth_saliency" / name; }

void expect_case(const std::string& model, const std::string& case_name, const std::string& dtype) {
  DepthEstimatorOptions o;
  o.dtype = dtype;
  o.device = "cpu";
  const auto est = DepthEstimator::Impl::open(fixture(model).string(), o);
  CaseFile cs((fixture(model) / (case_name + ".safetensors")).string());
  std::map<std::string, at::Tensor> inter;
  est->model->capture_intermediates(&inter);
  const auto pred = est->predicted_depth(cs.tensor("pixel_values"));
  est->model->capture_intermediates(nullptr);
  const auto size = cs.tensor("depth_map_size");
  const auto map = depth2img_depth_map(pred, size[0].item<std::int64_t>(), size[1].item<std::int64_t>());
  for (const auto& [name, got] : std::map<std::string, at::Tensor>{{"predicted_depth", pred}, {"depth_map", map}}) {
    const auto expected = cs.tensor(name);
    const double err = max_abs_diff(got, expected);
    if (dtype == "fp32") {
      const double atol = cs.atol(name) * (name == "depth_map" ? kDepthMapCpuScale : 1.0);
      ASSERT_GT(atol, 0) << name;
      EXPECT_LE(err, atol) << model << "/" << case_name << " " << name;
    } else if (name == "predicted_depth") {
      // Only the network output is bounded in bf16: the random fixtures' depth varies by a few
      // percent of its magnitude, so the min-max of depth_map stretches bf16 rounding over
      // [-1, 1] (measured 1.2-1.7); a real estimator's depth spans its range.
      EXPECT_LE(err, kBf16RelativeTolerance * test::bf16_error_scale() * expected.abs().max().item<double>())
          << model << "/" << case_name << " " << name;
    }
    std::printf("%s/%s %s %s: max |error| %.3g (max |value| %.3g)\n", model.c_str(), case_name.c_str(), dtype.c_str(),
                name.c_str(), err, expected.abs().max().item<double>());
  }
  // The intermediates localise a mismatch; in float32 they agree to rounding too.
  if (dtype == "fp32")
    for (const char* name : {"embeddings", "neck_last"}) {
      const auto expected = cs.tensor(std::string("intermediate.") + name);
      EXPECT_LE(max_abs_diff(inter.at(name).to(at::kFloat), expected), 1e-4 * (1 + expected.abs().max().item<double>()))
          << name;
    }
}

TEST(DepthEstimatorTest, HybridMatchesReferenceFp32) {
  expect_case("dpt_hybrid", "case_1x64x64", "fp32");
  expect_case("dpt_hybrid", "case_2x64x64", "fp32");
}

TEST(DepthEstimatorTest, PlainMatchesReferenceFp32IncludingResizedPositions) {
  expect_case("dpt_plain", "case_1x64x64", "fp32");
  expect_case("dpt_plain", "case_1x96x96", "fp32");  // position embeddings resized 4x4 -> 6x6
}

TEST(DepthEstimatorTest, Bf16WithinMeasuredBound) {
  expect_case("dpt_hybrid", "case_2x64x64", "bf16");
  expect_case("dpt_plain", "case_1x96x96", "bf16");
}

TEST(DepthEstimatorTest, ImagesInDepthMapOut) {
  DepthEstimatorOptions o;
  o.device = "cpu";
  const auto est = DepthEstimator::load(fixture("dpt_hybrid").string(), o);
  Image rgb(90, 70, 4);  // any size, alpha ignored
  for (std::size_t i = 0; i < rgb.data.size(); ++i) rgb.data[i] = float((i * 7919) % 255) / 255.f;
  const auto depth = est->predict_depth(rgb);
  EXPECT_EQ(depth.width, 64);  // the hybrid runs at image_size
  EXPECT_EQ(depth.height, 64);
  EXPECT_EQ(depth.channels, 1);
  const auto map = est->depth_map(rgb, 12);
  ASSERT_EQ(map.width, 12);
  ASSERT_EQ(map.height, 12);
  float lo = 1e9f, hi = -1e9f;
  for (float v : map.data) lo = std::min(lo, v), hi = std::max(hi, v);
  EXPECT_FLOAT_EQ(lo, -1.f);
  EXPECT_FLOAT_EQ(hi, 1.f);
}

TEST(DepthEstimatorTest, FlatDepthGivesZerosNotNaN) {
  const auto flat = at::full({1, 8, 8}, 3.0f);
  const auto map = depth2img_depth_map(flat, 4, 4);
  EXPECT_EQ(map.abs().max().item<float>(), 0.f);
}

std::string load_error(const std::string& dir) {
  try {
    DepthEstimatorOptions o;
    o.device = "cpu";
    DepthEstimator::load(dir, o);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

TEST(DepthEstimatorTest, WrongFoldersAreOneLineErrors) {
  const auto root = test::temp_dir("depth_estimator_bad");
  fs::create_directories(root / "empty");
  write(root / "vit" / "config.json", R"({"model_type": "vit"})");
  write(root / "noweights" / "config.json", R"({"model_type": "dpt", "backbone_out_indices": [0],
      "neck_hidden_sizes": [8], "reassemble_factors": [1], "hidden_size": 8, "num_attention_heads": 2,
      "num_hidden_layers": 1, "image_size": 32, "patch_size": 16, "fusion_hidden_size": 8})");
  write(root / "pipeline" / "model_index.json", R"({"_class_name": "StableDiffusionPipeline"})");
  write(root / "broken" / "config.json", "{");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"empty", "is not a depth estimator"},
      {"vit", "is not a DPT config"},
      {"noweights", "model.safetensors"},
      {"pipeline", "without depth_estimator/"},
      {"broken", "config.json"},
      {"missing", "missing"},
  };
  for (const auto& [name, needle] : cases) {
    const auto msg = load_error((root / name).string());
    EXPECT_NE(msg.find(needle), std::string::npos) << name << ": " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << name << ": " << msg;
  }
}

}  // namespace
}  // namespace texture::diffusion
