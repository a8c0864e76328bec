// `texture batch run / submit / status`: texture a manifest of meshes (docs/BATCH.md). In
// texture-nn, since `batch run` paints and takes paint's options (paint_options.h).
#include <CLI/CLI.hpp>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>

#include "batch/batch_folder.h"
#include "batch/manifest.h"
#include "batch/slurm.h"
#include "cli/batch_command.h"
#include "cli/network_commands.h"
#include "cli/registry.h"
#include "core/error.h"
#include "core/file_util.h"

namespace fs = std::filesystem;

namespace texture::cli {
namespace {

// The manifest, checked whole; a bad line is one line on stderr and exit status 2.
batch::BatchManifest checked_manifest(const std::string& path) {
  try {
    return batch::load_batch_manifest(path);
  } catch (const batch::ManifestError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    throw CLI::RuntimeError(batch::kExitBadManifest);
  }
}

// Flags of `batch run` / `batch submit` that are not paint's (and not passed on per item).
const std::set<std::string> kBatchOnlyFlags = {"manifest", "output",        "array",
                                               "dry-run",  "signal-before", "sbatch-args"};

void add_run_options(CLI::App& cmd, BatchRunOptions& o) {
  cmd.add_option("manifest", o.manifest, "Manifest: JSON Lines or CSV with a header (docs/BATCH.md)")->required();
  cmd.add_option("-o,--output", o.out, "Batch folder: OUT/items/ID/ per item, OUT/index.html")->required();
  add_paint_options(cmd, o.paint, false);
  cmd.add_option("--retries", o.retries, "Try a failed item again this many times")->capture_default_str();
  cmd.add_option("--stale-after", o.stale_after,
                 "Seconds without a heartbeat after which another host takes a worker's item over")
      ->capture_default_str();
  cmd.add_option("--heartbeat", o.heartbeat_every, "Seconds between a worker's heartbeats")
      ->capture_default_str()
      ->group("");  // tests
}

// The flags typed for every item (paint's, --retries, ...), as "--name value" words.
std::vector<std::string> run_flags_of(const CLI::App& cmd) {
  std::vector<std::string> words;
  for (const CLI::Option* opt : cmd.get_options()) {
    if (opt->count() == 0 || opt->get_positional()) continue;
    const std::string name = opt->get_lnames().empty() ? opt->get_name() : opt->get_lnames().front();
    if (kBatchOnlyFlags.count(name) || name == "help") continue;
    if (opt->get_expected_max() == 0) {  // a flag
      for (std::size_t i = 0; i < opt->count(); ++i) words.push_back("--" + name);
    } else {
      for (const auto& v : opt->results()) {
        words.push_back("--" + name);
        words.push_back(v);
      }
    }
  }
  return words;
}

void check_run_options(const BatchRunOptions& o) {
  if (o.paint.prompt) fail("batch: give each item's prompt in the manifest, not --prompt");
  if (o.retries < 0 || o.retries > 100) fail("--retries must be in [0, 100]");
  if (o.heartbeat_every <= 0 || o.stale_after < 2 * o.heartbeat_every)
    fail("--stale-after must be at least two heartbeats (" + std::to_string(o.heartbeat_every) + " s each)");
}

void run_command(BatchRunOptions& o, const CLI::App& cmd) {
  check_run_options(o);
  checked_manifest(o.manifest);
  o.given = flags_given(cmd);
  o.paint_flags = run_flags_of(cmd);
  const int status = run_batch(o);
  if (status != 0) throw CLI::RuntimeError(status);
}

void status_command(const std::string& out, bool as_json, double stale_after) {
  const batch::BatchStatus status = batch::batch_status(out, stale_after);
  if (as_json)
    std::printf("%s\n", batch::status_to_json(status).dump(2).c_str());
  else
    std::printf("%s", batch::status_text(status).c_str());
}

std::string find_in_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const fs::path candidate = fs::path(dir.empty() ? "." : dir) / program;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
  }
  return "";
}

struct SubmitOptions {
  int array = 1;
  bool dry_run = false;
  int signal_before = 300;
  std::vector<std::string> sbatch_args;
};

void submit_command(BatchRunOptions& o, const SubmitOptions& s, const CLI::App& cmd) {
  check_run_options(o);
  if (s.array < 1 || s.array > 100000) fail("--array must be in [1, 100000]");
  if (s.signal_before < 0) fail("--signal-before must not be negative");
  const batch::BatchManifest manifest = checked_manifest(o.manifest);
  const fs::path out = fs::absolute(o.out).lexically_normal();
  batch::record_batch(out, manifest);
  batch::SlurmJob job;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  job.texture = ec ? "texture" : (exe.parent_path() / "texture").string();
  job.manifest = manifest.path;
  job.out = out.string();
  job.array_size = s.array;
  job.signal_seconds = s.signal_before;
  job.run_args = run_flags_of(cmd);
  job.workdir = fs::current_path().string();
  fs::create_directories(out / "slurm");
  const fs::path script = out / "slurm" / "batch.sbatch";
  write_text_atomically(script, batch::sbatch_script(job));
  ::chmod(script.c_str(), 0755);
  std::string command = "sbatch --parsable";
  for (const std::string& a : s.sbatch_args) command += " " + batch::shell_quoted(a);
  command += " " + batch::shell_quoted(script.string());
  if (s.dry_run) {
    std::fprintf(stderr, "batch submit: wrote %s; not submitted (--dry-run). To submit:\n", script.c_str());
    std::printf("%s\n", command.c_str());
    return;
  }
  if (find_in_path("sbatch").empty())
    fail("batch submit: sbatch not found (is Slurm installed here? --dry-run writes " + script.string() + " only)");
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) fail("batch submit: cannot run sbatch");
  std::string reply;
  std::array<char, 512> chunk;
  while (std::fgets(chunk.data(), static_cast<int>(chunk.size()), pipe)) reply += chunk.data();
  const int status = ::pclose(pipe);
  while (!reply.empty() && (reply.back() == '\n' || reply.back() == '\r')) reply.pop_back();
  if (status != 0) fail("batch submit: sbatch failed: " + reply);
  const std::string job_id = reply.substr(reply.rfind('\n') == std::string::npos ? 0 : reply.rfind('\n') + 1);
  std::printf("%s\n", job_id.substr(0, job_id.find(';')).c_str());  // "ID;cluster" on federations
}

void setup(CLI::App& app) {
  auto* batch = app.add_subcommand("batch", network_command_description("batch"));
  batch->require_subcommand(1);

  auto run_options = std::make_shared<BatchRunOptions>();
  auto* run = batch->add_subcommand("run", "Paint every item of a manifest into OUT/items/ID/ (start it many times)");
  add_run_options(*run, *run_options);
  run->callback([run_options, run] { run_command(*run_options, *run); });

  auto submit_options = std::make_shared<BatchRunOptions>();
  auto submit_extra = std::make_shared<SubmitOptions>();
  auto* submit = batch->add_subcommand("submit", "Run the batch as a Slurm array job (-- SBATCH ARGS...)");
  add_run_options(*submit, *submit_options);
  submit->add_option("--array", submit_extra->array, "Tasks of the array (each runs `texture batch run`)")->required();
  submit->add_flag("--dry-run", submit_extra->dry_run, "Write OUT/slurm/batch.sbatch and print the sbatch line");
  submit
      ->add_option("--signal-before", submit_extra->signal_before,
                   "Seconds before the time limit to checkpoint and requeue (sbatch --signal=B:USR1@S)")
      ->capture_default_str();
  submit->add_option("sbatch-args", submit_extra->sbatch_args, "After --: arguments for sbatch");
  submit->callback([submit_options, submit_extra, submit] { submit_command(*submit_options, *submit_extra, *submit); });

  auto status_dir = std::make_shared<std::string>();
  auto status_json = std::make_shared<bool>(false);
  auto status_stale = std::make_shared<double>(batch::kDefaultStaleAfter);
  auto* status = batch->add_subcommand("status", "Items of a batch folder by state (pending, running, done, failed)");
  status->add_option("out", *status_dir, "Batch folder")->required();
  status->add_flag("--json", *status_json, "JSON: counts and per item id, state, attempts, seconds, error");
  status->add_option("--stale-after", *status_stale, "As for `batch run`")->capture_default_str();
  status->callback(
      [status_dir, status_json, status_stale] { status_command(*status_dir, *status_json, *status_stale); });
}

TEXTURE_COMMAND("batch", setup);

}  // namespace
}  // namespace texture::cli
