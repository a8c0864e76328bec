// Claims on the items of a batch folder, safe for any number of workers on any number of hosts
// sharing the folder (NFS included: only link(2) and rename(2) are relied on). Attempt N of an
// item is the file OUT/items/ID/attempt.N.json, created with link(2), which fails for all but
// one worker; it records host, pid, start time and a heartbeat its worker renews. A worker
// takes over an item whose last attempt died (same host: the process is gone; elsewhere: no
// heartbeat for `stale_after` seconds) by creating attempt N+1, and the item resumes from its
// checkpoint. The attempt files are also the item's history (`batch status`).
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

namespace texture::batch {

struct AttemptRecord {
  int attempt = 0;
  std::string host;
  long pid = 0;
  std::string process_start;  // /proc/PID/stat's start time: a reused pid is another process
  double started = 0;         // Unix seconds
  double heartbeat = 0;
  double ended = 0;
  std::string end;  // "" (running or died), "done", "failed", "released" (interrupted, resumable)
};

// Unix seconds now.
double unix_now();
std::string this_host();

std::vector<AttemptRecord> read_attempts(const std::filesystem::path& item_dir);
// The attempt's worker is still at work: it has not ended, and it is alive (this host) or its
// heartbeat is younger than `stale_after` seconds (other hosts; also this host's hung ones).
bool attempt_alive(const AttemptRecord& a, double stale_after);

// A claim this process holds. Its thread renews the heartbeat every `heartbeat_every` seconds;
// when it finds a newer attempt (another worker took the item over: this one was thought
// dead), `lost()` becomes true and `on_lost` runs once.
class Claim {
 public:
  ~Claim();
  // Claims attempt `attempt` of the item; nullopt when another worker created it first.
  static std::unique_ptr<Claim> try_create(const std::filesystem::path& item_dir, int attempt, double heartbeat_every,
                                           std::function<void()> on_lost);
  int attempt() const { return record_.attempt; }
  bool lost() const { return lost_.load(); }
  // Ends the attempt ("done", "failed", "released") and stops the heartbeat.
  void finish(const std::string& end);

 private:
  Claim() = default;
  void write_record();
  void heartbeat_loop(double every);

  std::filesystem::path dir_, file_;
  AttemptRecord record_;
  std::function<void()> on_lost_;
  std::atomic<bool> lost_{false};
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  std::thread thread_;
};

nlohmann::json attempt_to_json(const AttemptRecord& a);

}  // namespace texture::batch
