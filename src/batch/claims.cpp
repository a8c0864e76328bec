#include "batch/claims.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <chrono>
#include <fstream>
#include <regex>
#include <sstream>

#include "core/error.h"
#include "core/file_util.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace texture::batch {
namespace {

// Field 22 of /proc/PID/stat (start time in clock ticks since boot), "" when there is none.
std::string process_start_of(long pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  const auto paren = text.rfind(')');  // the command name may hold spaces
  if (paren == std::string::npos) return "";
  std::istringstream rest(text.substr(paren + 2));
  std::string field;
  for (int i = 3; i <= 22 && rest >> field; ++i) {
  }
  return field;
}

bool process_alive(long pid, const std::string& start) {
  if (pid <= 0) return false;
  if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) return false;
  return start.empty() || process_start_of(pid) == start;
}

AttemptRecord attempt_from_json(const json& j) {
  AttemptRecord a;
  a.attempt = j.value("attempt", 0);
  a.host = j.value("host", "");
  a.pid = j.value("pid", 0L);
  a.process_start = j.value("process_start", "");
  a.started = j.value("started", 0.0);
  a.heartbeat = j.value("heartbeat", 0.0);
  a.ended = j.value("ended", 0.0);
  a.end = j.value("end", "");
  return a;
}

}  // namespace

double unix_now() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

std::string this_host() {
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) != 0) return "unknown";
  return name;
}

json attempt_to_json(const AttemptRecord& a) {
  return {{"attempt", a.attempt}, {"host", a.host},           {"pid", a.pid},     {"process_start", a.process_start},
          {"started", a.started}, {"heartbeat", a.heartbeat}, {"ended", a.ended}, {"end", a.end}};
}

std::vector<AttemptRecord> read_attempts(const fs::path& item_dir) {
  static const std::regex name("attempt\\.([0-9]+)\\.json");
  std::vector<AttemptRecord> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(item_dir, ec)) {
    std::smatch match;
    const std::string file = entry.path().filename().string();
    if (!std::regex_match(file, match, name)) continue;
    AttemptRecord a;
    try {
      a = attempt_from_json(json::parse(read_file_text(entry.path())));
    } catch (const std::exception&) {
      // Unreadable (a disk error): counted as an attempt whose worker is unknown, so it ends stale.
    }
    a.attempt = std::stoi(match[1]);
    out.push_back(a);
  }
  std::sort(out.begin(), out.end(),
            [](const AttemptRecord& a, const AttemptRecord& b) { return a.attempt < b.attempt; });
  return out;
}

bool attempt_alive(const AttemptRecord& a, double stale_after) {
  if (!a.end.empty()) return false;
  if (a.host == this_host() && !process_alive(a.pid, a.process_start)) return false;
  return unix_now() - std::max(a.heartbeat, a.started) < stale_after;
}

std::unique_ptr<Claim> Claim::try_create(const fs::path& item_dir, int attempt, double heartbeat_every,
                                         std::function<void()> on_lost) {
  std::unique_ptr<Claim> c(new Claim);
  c->dir_ = item_dir;
  c->file_ = item_dir / ("attempt." + std::to_string(attempt) + ".json");
  c->on_lost_ = std::move(on_lost);
  AttemptRecord& r = c->record_;
  r.attempt = attempt;
  r.host = this_host();
  r.pid = static_cast<long>(getpid());
  r.process_start = process_start_of(r.pid);
  r.started = r.heartbeat = unix_now();
  fs::create_directories(item_dir);
  static std::atomic<int> serial{0};  // claims of one process may be made from several threads
  const fs::path tmp = item_dir / (".claim." + r.host + "." + std::to_string(r.pid) + "." + std::to_string(serial++));
  write_text_atomically(tmp, attempt_to_json(r).dump() + "\n");
  const int linked = ::link(tmp.c_str(), c->file_.c_str());
  const int error = errno;
  std::error_code ec;
  fs::remove(tmp, ec);
  if (linked != 0) {
    if (error == EEXIST) return nullptr;
    fail_file(c->file_.string(), std::string("cannot claim the item: ") + std::strerror(error));
  }
  c->thread_ = std::thread([claim = c.get(), heartbeat_every] { claim->heartbeat_loop(heartbeat_every); });
  return c;
}

Claim::~Claim() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void Claim::write_record() {
  if (lost_) return;  // the file is the newer worker's history now; leave it as it was
  try {
    write_text_atomically(file_, attempt_to_json(record_).dump() + "\n");
  } catch (const std::exception&) {
    // A missed heartbeat is harmless; the next one retries.
  }
}

void Claim::heartbeat_loop(double every) {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopping_) {
    wake_.wait_for(lock, std::chrono::duration<double>(every));
    if (stopping_) break;
    std::error_code ec;
    if (fs::exists(dir_ / ("attempt." + std::to_string(record_.attempt + 1) + ".json"), ec)) {
      if (!lost_.exchange(true) && on_lost_) on_lost_();
      continue;
    }
    record_.heartbeat = unix_now();
    write_record();
  }
}

void Claim::finish(const std::string& end) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    record_.end = end;
    record_.heartbeat = record_.ended = unix_now();
    write_record();
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

}  // namespace texture::batch
