// The network commands through the built binary: debug run unet / vae-encode / vae-decode on
// reference cases (outputs compared with the case's expected tensors), make-tiny-model + bench
// on the folder it writes, and one-line errors for bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "io/safetensors.h"
#include "cli/debug_run_check.h"
#include "support/test_support.h"

namespace texture {
namespace {
namespace fs = std::filesystem;
using test::shell_quote;

TEST(NetworksCli, DebugRunUnetMatchesTheCase) {
  const auto ref = test::reference_dir();
  test::check_debug_run("unet", ref / "unet_depth", ref / "unet_depth" / "case_odd_size.safetensors", {"out_sample"});
  test::check_debug_run("unet", ref / "unet_inpaint", ref / "unet_inpaint" / "case_t981.safetensors", {"out_sample"});
}

TEST(NetworksCli, DebugRunVaeMatchesTheCases) {
  const auto ref = test::reference_dir() / "vae";
  test::check_debug_run("vae-encode", ref, ref / "case_encode_nonsquare.safetensors",
                  {"moments", "mean", "logvar", "std", "sample", "sample_scaled"});
  test::check_debug_run("vae-decode", ref, ref / "case_decode_nonsquare.safetensors", {"image"});
}

TEST(NetworksCli, DebugRunErrorsAreOneLine) {
  const auto ref = test::reference_dir();
  const auto out = test::temp_dir("cli_net_err") / "o.safetensors";
  // A VAE folder given as a UNet, and a case file that is not there.
  auto r = test::run_cli("debug run unet --model " + shell_quote((ref / "vae").string()) + " --case " +
                         shell_quote((ref / "unet_depth" / "case_t1.safetensors").string()) + " -o " +
                         shell_quote(out.string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("AutoencoderKL"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  r = test::run_cli("debug run vae-decode --model " + shell_quote((ref / "vae").string()) + " --case /nonexistent.st -o " +
                    shell_quote(out.string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_FALSE(fs::exists(out));
}

TEST(NetworksCli, MakeTinyModelThenBenchReadsIt) {
  const auto dir = test::temp_dir("cli_tiny_model") / "m";
  auto r = test::run_cli("make-tiny-model --kind inpaint " + shell_quote(dir.string()) + " --seed 3");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_regular_file(dir / "unet" / "diffusion_pytorch_model.safetensors"));
  r = test::run_cli("bench unet --model " + shell_quote(dir.string()) + " --dtype fp32 --repeat 1 --latent-size 16 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["dtype"], "fp32");
  ASSERT_EQ(j["rows"].size(), 1u);
  EXPECT_GT(j["rows"][0]["median_s"].get<double>(), 0);
  EXPECT_GT(j["rows"][0]["gflop"].get<double>(), 0);
  EXPECT_GT(j["parameters"].get<double>(), 1e6);
  // The process held at least the float32 weights, and less than the machine has: a wrong unit
  // (bytes, KiB) or an unset value falls outside.
  EXPECT_GE(j["peak_rss_gb"].get<double>(), j["parameters"].get<double>() * 4 / 1e9);
  EXPECT_LT(j["peak_rss_gb"].get<double>(), 64.0);
  r = test::run_cli("bench load --model " + shell_quote(dir.string()) + " --model " + shell_quote(dir.string()) +
                    " --dtype bf16 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["dtype"], "bf16");
  // A folder without a UNet is a clear error.
  r = test::run_cli("bench unet --model " + shell_quote((dir / "vae").string()) + " --repeat 1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unet"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace texture
