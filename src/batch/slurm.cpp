#include "batch/slurm.h"

namespace texture::batch {

std::string shell_quoted(const std::string& word) {
  if (!word.empty() &&
      word.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789@%+=:,./-_") ==
          std::string::npos)
    return word;
  std::string out = "'";
  for (char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

namespace {

// @NAME@ is replaced by sbatch_script(); a line that becomes empty is dropped.
const char* const kScript = R"SH(#!/bin/bash
# Written by `texture batch submit`. Every task of the array runs `texture batch run` on the same
# manifest and folder: the items' claims split the work, so tasks can start, die and be requeued
# in any order. sbatch options given after `--` to `texture batch submit` override these lines.
#SBATCH --job-name=texture-batch
#SBATCH --array=0-@LAST_TASK@
#SBATCH --output=@OUT@/slurm/task-%A_%a.log
#SBATCH --open-mode=append
#SBATCH --requeue
@CHDIR@
#SBATCH --signal=B:USR1@@SIGNAL_SECONDS@
set -u
mkdir -p @LOGS@
echo "texture batch: task ${SLURM_ARRAY_TASK_ID:-0} of job ${SLURM_ARRAY_JOB_ID:-?} on $(hostname -s)"
# One worker per GPU of the task (CUDA_VISIBLE_DEVICES from --gres / --gpus), one on a CPU node.
gpus=()
if [ -n "${CUDA_VISIBLE_DEVICES:-}" ] && [ "$CUDA_VISIBLE_DEVICES" != NoDevFiles ]; then
  IFS=, read -ra gpus <<< "$CUDA_VISIBLE_DEVICES"
fi
pids=()
requeue=0
# USR1 (the time limit is near): the workers checkpoint their view, give their item back, and the
# task is requeued. TERM (scancel): the same, without the requeue.
trap 'requeue=1; kill -USR1 "${pids[@]}" 2>/dev/null' USR1
trap 'kill -TERM "${pids[@]}" 2>/dev/null' TERM
if [ ${#gpus[@]} -le 1 ]; then
  @RUN@ &
  pids+=($!)
else
  for gpu in "${gpus[@]}"; do
    CUDA_VISIBLE_DEVICES=$gpu @RUN@ &
    pids+=($!)
  done
fi
status=0
for pid in "${pids[@]}"; do
  # wait returns early when a trapped signal arrives: wait again until the worker has ended.
  while :; do
    wait "$pid"; code=$?
    kill -0 "$pid" 2>/dev/null || break
  done
  [ "$code" -ne 0 ] && status=$code
done
if [ "$requeue" = 1 ] && [ -n "${SLURM_ARRAY_JOB_ID:-}" ]; then
  scontrol requeue "${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}"
  exit 0
fi
exit $status
)SH";

void replace_all(std::string& text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
}

}  // namespace

std::string sbatch_script(const SlurmJob& job) {
  std::string run =
      shell_quoted(job.texture) + " batch run " + shell_quoted(job.manifest) + " -o " + shell_quoted(job.out);
  for (const std::string& a : job.run_args) run += " " + shell_quoted(a);
  std::string s = kScript;
  replace_all(s, "@LAST_TASK@", std::to_string(job.array_size - 1));
  replace_all(s, "@OUT@", job.out);
  replace_all(s, "@CHDIR@\n", job.workdir.empty() ? "" : "#SBATCH --chdir=" + job.workdir + "\n");
  replace_all(s, "@SIGNAL_SECONDS@", std::to_string(job.signal_seconds));
  replace_all(s, "@LOGS@", shell_quoted(job.out + "/slurm"));
  replace_all(s, "@RUN@", run);
  return s;
}

}  // namespace texture::batch
