// The two binaries (docs/ARCHITECTURE.md, "Two binaries"): `texture` runs the
// commands that need no network without loading libtorch, lists every command
// in --help, and hands the others to texture-nn with the same argv, exit status
// and output.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "cli/paint_cli_fixtures.h"
#include "support/test_support.h"

namespace texture {
namespace {
namespace fs = std::filesystem;
using test::shell_quote;

// Runs the front end with the dynamic loader reporting every library it loads
// (on stderr).
test::CliResult run_with_loader_log(const std::string &args) {
  setenv("LD_DEBUG", "libs", 1);
  auto r = test::run_cli(args, 120);
  unsetenv("LD_DEBUG");
  return r;
}

bool loads_libtorch(const std::string &loader_log) {
  return loader_log.find("libtorch") != std::string::npos || loader_log.find("libc10") != std::string::npos;
}

std::string section(const std::string &help, const std::string &title) {
  const auto at = help.find(title);
  return at == std::string::npos ? std::string() : help.substr(at);
}

std::string network_binary() { return (test::cli_path().parent_path() / "texture-nn").string(); }

std::string run_capture(const std::string &cmd) {
  std::string out;
  if (FILE *p = popen(cmd.c_str(), "r")) {
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    pclose(p);
  }
  return out;
}

TEST(FrontEnd, LightCommandsDoNotLoadLibtorch) {
  const std::string mesh = (test::source_dir() / "examples" / "vase.obj").string();
  const auto out = test::temp_dir("front-end-light");
  // views, tokenize and dataset (from a textured mesh: the bundled vase) need no network either.
  const std::string vocab = (test::reference_dir() / "tokenizer" / "bpe_simple_vocab_16e6.txt.gz").string();
  test::write_text(out / "small.json", R"({"transfer": {"dataset_image_size": 64, "dataset_render_size": 96}})");
  for (const std::string args : {std::string("--help"), "info " + shell_quote(mesh),
                                 "convert " + shell_quote(mesh) + " " + shell_quote((out / "v.glb").string()),
                                 std::string("project --help"), std::string("render --help"),
                                 "views " + shell_quote(mesh) + " --render-size 64 --samples 2000 --json",
                                 "tokenize --vocab " + shell_quote(vocab) + " 'a photo of a vase'",
                                 "dataset " + shell_quote(mesh) + " --images-per-direction 1 --config " +
                                     shell_quote((out / "small.json").string()) + " -o " +
                                     shell_quote((out / "dataset").string())}) {
    const auto r = run_with_loader_log(args);
    EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.err.substr(0, 2000);
    EXPECT_NE(r.err.find("find library="), std::string::npos) << "no loader log for " << args;
    EXPECT_FALSE(loads_libtorch(r.err)) << args << " loaded libtorch";
  }
  // The check sees libtorch where it is loaded: a network command, through the
  // front end.
  const auto nn = run_with_loader_log("paint --help");
  EXPECT_EQ(nn.exit_code, 0) << nn.err.substr(0, 2000);
  EXPECT_TRUE(loads_libtorch(nn.err));
}

TEST(FrontEnd, ElfNeedsNoLibtorch) {
  const std::string dynamic = run_capture("readelf -d " + shell_quote(test::cli_path().string()) + " 2>&1");
  ASSERT_NE(dynamic.find("(NEEDED)"), std::string::npos) << "readelf (binutils) missing?\n" << dynamic;
  EXPECT_EQ(dynamic.find("libtorch"), std::string::npos) << dynamic;
  EXPECT_EQ(dynamic.find("libc10"), std::string::npos) << dynamic;
  const std::string nn = run_capture("readelf -d " + shell_quote(network_binary()) + " 2>&1");
  EXPECT_NE(nn.find("libtorch"), std::string::npos) << nn;
}

TEST(FrontEnd, HelpListsEveryCommandOfTheNetworkBinary) {
  const auto front = test::run_cli("--help");
  ASSERT_EQ(front.exit_code, 0);
  const std::string nn = run_capture(shell_quote(network_binary()) + " --help");
  const std::string commands = section(nn, "Subcommands:");
  ASSERT_NE(commands.find("paint"), std::string::npos) << nn;
  EXPECT_EQ(section(front.out, "Subcommands:"), commands);
}

TEST(FrontEnd, NetworkCommandsKeepOutputAndExitStatus) {
  const auto help = test::run_cli("learn --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("--steps"), std::string::npos) << help.out;
  // A usage error: texture-nn's own exit status and message, through the front
  // end.
  const auto bad = test::run_cli("learn --no-such-option");
  const std::string direct_err =
      run_capture(shell_quote(network_binary()) + " learn --no-such-option 2>&1 >/dev/null; echo $?");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_EQ(bad.err + std::to_string(bad.exit_code) + "\n", direct_err);
}

}  // namespace
}  // namespace texture
