// U2NETP against the depth_saliency reference cases through SaliencyModel's own steps
// (photo_networks.h): preprocessing, the seven side outputs and normPRED in float32 within each
// case's atol (160x224 exercises ceil-mode pooling and bilinear upsampling on odd sizes), bf16
// within the measured bound, and one-line errors for the wrong files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <ATen/ATen.h>

#include "core/error.h"
#include "nn/tools/case_file.h"
#include "nn/diffusion/photo_networks.h"
#include "nn/diffusion/saliency.h"
#include "support/test_support.h"

namespace texture::diffusion {
namespace {
namespace fs = std::filesystem;

// bf16 outputs are sigmoids in [0, 1]: measured up to 2e-2 absolute (docs/PERFORMANCE.md).
constexpr double kBf16Tolerance = 6e-2;

fs::path u2netp_dir() { return test::reference_dir() / "depth_saliency" / "u2netp"; }

void expect_case(const std::string& case_name, const std::string& dtype) {
  DepthEstimatorOptions o;
  o.dtype = dtype;
  o.device = "cpu";
  const auto model = SaliencyModel::Impl::open(u2netp_dir().string(), o);
  CaseFile cs((u2netp_dir() / (case_name + ".safetensors")).string());
  const auto input = u2net_preprocess(cs.tensor("image"));
  EXPECT_LE(max_abs_diff(input, cs.tensor("input")), 1e-5) << case_name << " input";
  const auto d = model->outputs(input);
  ASSERT_EQ(d.size(), 7u);
  std::map<std::string, at::Tensor> got{{"mask", norm_pred(d[0].select(1, 0))}};
  for (int i = 0; i < 7; ++i) got["d" + std::to_string(i)] = d[i];
  for (const auto& [name, t] : got) {
    const double err = max_abs_diff(t, cs.tensor(name));
    if (dtype == "fp32") {
      const double atol = cs.atol(name);
      ASSERT_GT(atol, 0) << name;
      EXPECT_LE(err, atol) << case_name << " " << name;
    } else {
      EXPECT_LE(err, kBf16Tolerance * test::bf16_error_scale()) << case_name << " " << name;
    }
    std::printf("u2netp/%s %s %s: max |error| %.3g\n", case_name.c_str(), dtype.c_str(), name.c_str(), err);
  }
}

// (The fixture set's case_320x320 is not in the repository: the same graph at 12 MB.)
TEST(SaliencyTest, U2NetPMatchesReferenceFp32) { expect_case("case_160x224", "fp32"); }

TEST(SaliencyTest, U2NetPBf16WithinMeasuredBound) { expect_case("case_160x224", "bf16"); }

TEST(SaliencyTest, ChannelCountsFromWeightShapes) {
  auto f = SafetensorsFile::open((u2netp_dir() / "model.safetensors").string());
  const auto c = U2NetConfig::from_weights(*f);
  const auto p = U2NetConfig::u2netp();
  for (std::size_t s = 0; s < c.stages.size(); ++s) {
    EXPECT_EQ(c.stages[s].in, p.stages[s].in) << s;
    EXPECT_EQ(c.stages[s].mid, p.stages[s].mid) << s;
    EXPECT_EQ(c.stages[s].out, p.stages[s].out) << s;
  }
  // U2NET is the same graph with other counts: 44.0 M parameters.
  U2Net big(U2NetConfig::u2net());
  std::int64_t n = 0;
  for (const auto& t : big->parameters()) n += t.numel();
  EXPECT_NEAR(double(n) / 1e6, 44.0, 0.1);
}

TEST(SaliencyTest, MaskAtInputSize) {
  DepthEstimatorOptions o;
  o.device = "cpu";
  const auto model = SaliencyModel::load(u2netp_dir().string(), o);
  Image rgb(75, 50, 3);
  for (std::size_t i = 0; i < rgb.data.size(); ++i) rgb.data[i] = float((i * 104729) % 255) / 255.f;
  const auto mask = model->predict_mask(rgb);
  EXPECT_EQ(mask.width, 75);
  EXPECT_EQ(mask.height, 50);
  EXPECT_EQ(mask.channels, 1);
  float lo = 1e9f, hi = -1e9f;
  for (float v : mask.data) lo = std::min(lo, v), hi = std::max(hi, v);
  EXPECT_GE(lo, 0.f);
  EXPECT_LE(hi, 1.f);
  EXPECT_GT(hi - lo, 0.5f);  // normPRED spreads the map over [0, 1]
}

TEST(SaliencyTest, WrongFilesAreOneLineErrors) {
  const auto root = test::temp_dir("saliency_bad");
  fs::create_directories(root / "empty");
  std::ofstream(root / "u2net.pth") << "PK";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {(root / "empty").string(), "model.safetensors"},
      {(root / "u2net.pth").string(), "docs/MODELS.md"},
      {(root / "missing").string(), "does not exist"},
      {(test::reference_dir() / "depth_saliency" / "dpt_plain").string(), "not a U^2-Net checkpoint"},
  };
  for (const auto& [path, needle] : cases) {
    std::string msg;
    try {
      DepthEstimatorOptions o;
      o.device = "cpu";
      SaliencyModel::load(path, o);
    } catch (const Error& e) {
      msg = e.what();
    }
    EXPECT_NE(msg.find(needle), std::string::npos) << path << ": " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

}  // namespace
}  // namespace texture::diffusion
