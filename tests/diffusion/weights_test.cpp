// load_weights / save_weights / find_weights_file: exact name and shape matching with clear
// errors, dtype conversion, the 1x1-conv squeeze, position_ids, and the weights-file choice.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <ATen/ATen.h>
#include <torch/utils.h>

#include "core/error.h"
#include "nn/diffusion/layers.h"
#include "nn/diffusion/weights.h"
#include "io/safetensors.h"
#include "support/test_support.h"

namespace texture::diffusion {
namespace {
namespace fs = std::filesystem;

// A two-layer module with nested names: "proj.weight", "proj.bias", "block.norm.weight", ...
struct TinyImpl : torch::nn::Module {
  TinyImpl() {
    proj = register_module("proj", Linear(3, 2, true, LayerAlloc{}));
    auto block = std::make_shared<torch::nn::Module>();
    norm = GroupNorm(1, 2, 1e-5, LayerAlloc{});
    block->register_module("norm", norm.ptr());
    register_module("block", block);
  }
  Linear proj{nullptr};
  GroupNorm norm{nullptr};
};

std::vector<float> iota(std::size_t n, float start) {
  std::vector<float> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = start + 0.5f * float(i);
  return v;
}

struct Files {
  SafetensorsWriter w;
  Files() {
    w.add_f32("proj.weight", {2, 3}, iota(6, 1));
    w.add_f32("proj.bias", {2}, iota(2, -1));
    w.add_f32("block.norm.weight", {2}, iota(2, 2));
    w.add_f32("block.norm.bias", {2}, iota(2, 3));
  }
  std::shared_ptr<SafetensorsFile> write(const std::string& name) {
    const auto path = test::temp_dir("weights_" + name) / "w.safetensors";
    w.write(path.string());
    return SafetensorsFile::open(path.string());
  }
};

std::string load_error(const SafetensorsFile& f) {
  TinyImpl m;
  try {
    load_weights(m, f, at::kFloat);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Weights, LoadsExactMatchAndConvertsToTheComputeDtype) {
  Files files;
  auto f = files.write("ok");
  TinyImpl m;
  load_weights(m, *f, at::kBFloat16);
  EXPECT_EQ(m.proj->weight.scalar_type(), at::kBFloat16);
  EXPECT_FLOAT_EQ(m.proj->weight[1][2].item<float>(), 3.5f);  // 1 + 0.5 * 5, exact in bf16
  EXPECT_FLOAT_EQ(m.norm->bias[1].item<float>(), 3.5f);
  const auto s = model_size(m);
  EXPECT_EQ(s.parameters, 12);  // 6 + 2 (linear) + 2 + 2 (norm)
  EXPECT_EQ(s.bytes, 24);       // bf16
}

TEST(Weights, Float16FileIntoFloat32) {
  SafetensorsWriter w;
  const std::vector<std::uint16_t> half = {0x3C00, 0xC000, 0x3800, 0x0000, 0x4200, 0x3400};  // 1 -2 .5 0 3 .25
  w.add("proj.weight", DType::F16, {2, 3}, half.data(), half.size() * 2);
  w.add_f32("proj.bias", {2}, {0, 0});
  w.add_f32("block.norm.weight", {2}, {1, 1});
  w.add_f32("block.norm.bias", {2}, {0, 0});
  w.add_i64("text_model.embeddings.position_ids", {1, 3}, {0, 1, 2});  // ignored
  const auto path = test::temp_dir("weights_f16") / "w.safetensors";
  w.write(path.string());
  TinyImpl m;
  load_weights(m, *SafetensorsFile::open(path.string()), at::kFloat);
  const float expected[] = {1, -2, 0.5f, 0, 3, 0.25f};
  for (int i = 0; i < 6; ++i) EXPECT_FLOAT_EQ(m.proj->weight.view({-1})[i].item<float>(), expected[i]);
}

TEST(Weights, MissingTensorIsNamed) {
  SafetensorsWriter w;
  w.add_f32("proj.weight", {2, 3}, iota(6, 1));
  w.add_f32("block.norm.weight", {2}, iota(2, 2));
  w.add_f32("block.norm.bias", {2}, iota(2, 3));
  const auto path = test::temp_dir("weights_missing") / "w.safetensors";
  w.write(path.string());
  const auto msg = load_error(*SafetensorsFile::open(path.string()));
  EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing tensor proj.bias"), std::string::npos) << msg;
}

TEST(Weights, UnexpectedTensorIsNamed) {
  Files files;
  files.w.add_f32("proj.extra", {1}, {0});
  const auto msg = load_error(*files.write("unexpected"));
  EXPECT_NE(msg.find("unexpected tensor proj.extra"), std::string::npos) << msg;
}

TEST(Weights, MismatchedShapeIsNamedWithBothShapes) {
  Files files;
  files.w.add_f32("proj.weight", {3, 2}, iota(6, 1));
  const auto msg = load_error(*files.write("shape"));
  EXPECT_NE(msg.find("proj.weight has shape [3, 2], the model expects [2, 3]"), std::string::npos) << msg;
}

TEST(Weights, IntegerTensorForAWeightIsAnError) {
  Files files;
  files.w.add_i64("proj.bias", {2}, {1, 2});
  EXPECT_NE(load_error(*files.write("int")).find("dtype I64"), std::string::npos);
}

TEST(Weights, OneByOneConvWeightsLoadIntoLinearLayers) {
  Files files;
  files.w.add_f32("proj.weight", {2, 3, 1, 1}, iota(6, 1));
  TinyImpl m;
  load_weights(m, *files.write("squeeze"), at::kFloat);
  EXPECT_FLOAT_EQ(m.proj->weight[1][0].item<float>(), 2.5f);
}

TEST(Weights, RenameMapsAndDrops) {
  Files files;
  files.w.add_f32("old.proj.weight", {2, 3}, iota(6, 10));
  files.w.add_f32("dropme", {1}, {0});
  auto f = files.write("rename");
  TinyImpl m;
  // The file has both proj.weight and old.proj.weight: mapping the old one onto proj.weight
  // while keeping the new one is a duplicate, which must be refused.
  EXPECT_THROW(load_weights(m, *f, at::kFloat,
                            [](const std::string& n) { return n == "dropme" ? "" : n.rfind("old.", 0) == 0 ? n.substr(4) : n; }),
               Error);
  load_weights(m, *f, at::kFloat, [](const std::string& n) {
    if (n == "dropme" || n == "proj.weight") return std::string();
    return n.rfind("old.", 0) == 0 ? n.substr(4) : n;
  });
  EXPECT_FLOAT_EQ(m.proj->weight[0][0].item<float>(), 10.f);
}

TEST(Weights, SaveThenLoadRoundTrips) {
  TinyImpl a;
  init_random_weights(a, 7);
  const auto path = (test::temp_dir("weights_save") / "m.safetensors").string();
  save_weights(a, path, DType::F32);
  auto f = SafetensorsFile::open(path);
  EXPECT_EQ(f->metadata().at("format"), "pt");
  TinyImpl b;
  load_weights(b, *f, at::kFloat);
  EXPECT_TRUE(at::equal(a.proj->weight, b.proj->weight));
  EXPECT_TRUE(at::equal(a.proj->bias, b.proj->bias));
  // Random init follows PyTorch's bound 1/sqrt(fan_in) and is not all zero.
  EXPECT_LE(a.proj->weight.abs().max().item<double>(), 1 / std::sqrt(3.0));
  EXPECT_GT(a.proj->weight.abs().max().item<double>(), 0);
}

TEST(Weights, FindWeightsFilePrefersSafetensorsAndAcceptsFp16) {
  const auto dir = test::temp_dir("weights_find");
  EXPECT_THROW(find_weights_file(dir.string(), "model"), Error);
  std::ofstream(dir / "model.bin") << "pickle";
  try {
    find_weights_file(dir.string(), "model");
    ADD_FAILURE() << "no error for a .bin-only folder";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("model.bin"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "model.fp16.safetensors") << "x";
  EXPECT_EQ(fs::path(find_weights_file(dir.string(), "model")).filename(), "model.fp16.safetensors");
  std::ofstream(dir / "model.safetensors") << "x";
  EXPECT_EQ(fs::path(find_weights_file(dir.string(), "model")).filename(), "model.safetensors");
  EXPECT_THROW(find_weights_file((dir / "nope").string(), "model"), Error);
}

TEST(Weights, ComponentConfigErrors) {
  const auto dir = test::temp_dir("weights_config");
  EXPECT_NE(std::string([&] {
              try {
                read_component_config(dir.string());
              } catch (const Error& e) {
                return std::string(e.what());
              }
              return std::string();
            }())
                .find("config.json: missing"),
            std::string::npos);
  std::ofstream(dir / "config.json") << "{not json";
  EXPECT_THROW(read_component_config(dir.string()), Error);
  std::ofstream(dir / "config.json", std::ios::trunc) << "[1, 2]";
  EXPECT_THROW(read_component_config(dir.string()), Error);
  std::ofstream(dir / "config.json", std::ios::trunc) << R"({"_class_name": "AutoencoderKL"})";
  const auto j = read_component_config(dir.string());
  EXPECT_THROW(require_class_name(j, "c.json", "UNet2DConditionModel"), Error);
  EXPECT_NO_THROW(require_class_name(j, "c.json", "AutoencoderKL"));
}

}  // namespace
}  // namespace texture::diffusion
