// `texture batch submit`: the Slurm array job whose every task runs `texture batch run` on the
// same manifest and folder (the claims split the work, so a task needs no index logic).
#pragma once

#include <string>
#include <vector>

namespace texture::batch {

struct SlurmJob {
  std::string texture;   // the `texture` executable, absolute
  std::string manifest;  // absolute
  std::string out;       // absolute
  std::string workdir;   // where relative paths of run_args are (sbatch --chdir)
  int array_size = 1;
  // Seconds before the time limit at which Slurm sends USR1: the task checkpoints its view,
  // gives its item back and requeues itself.
  int signal_seconds = 300;
  std::vector<std::string> run_args;  // model and config flags for every `batch run`
};

std::string shell_quoted(const std::string& word);
// OUT/slurm/batch.sbatch's text.
std::string sbatch_script(const SlurmJob& job);

}  // namespace texture::batch
