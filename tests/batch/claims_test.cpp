// Claims and item states of a batch folder (issue 24): one worker per attempt, dead workers
// seen as dead (this host: the process is gone; elsewhere: no heartbeat), states from the
// attempt files, done.json and error.json.
#include "batch/claims.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>

#include "batch/batch_folder.h"
#include "batch/gallery.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace texture::batch {
namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = test::temp_dir("batch_claims_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write_attempt(const fs::path& dir, const AttemptRecord& a) {
  std::ofstream(dir / ("attempt." + std::to_string(a.attempt) + ".json")) << attempt_to_json(a).dump();
}

TEST(BatchClaims, OnlyOneOfManyThreadsGetsAnAttempt) {
  const fs::path dir = fresh_dir("race");
  std::atomic<int> winners{0};
  std::vector<std::thread> threads;
  std::vector<std::unique_ptr<Claim>> held(8);
  for (int t = 0; t < 8; ++t)
    threads.emplace_back([&, t] {
      held[t] = Claim::try_create(dir, 1, 60, nullptr);
      if (held[t]) ++winners;
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(winners.load(), 1);
  EXPECT_EQ(read_attempts(dir).size(), 1u);
  EXPECT_FALSE(Claim::try_create(dir, 1, 60, nullptr));
  auto second = Claim::try_create(dir, 2, 60, nullptr);
  ASSERT_TRUE(second);
  second->finish("done");
  const auto attempts = read_attempts(dir);
  ASSERT_EQ(attempts.size(), 2u);
  EXPECT_EQ(attempts[1].end, "done");
  EXPECT_EQ(attempts[1].pid, static_cast<long>(getpid()));
  EXPECT_EQ(attempts[1].host, this_host());
}

TEST(BatchClaims, AliveWhileItsProcessLivesDeadOnceItIsGone) {
  const fs::path dir = fresh_dir("dead");
  auto mine = Claim::try_create(dir, 1, 60, nullptr);
  ASSERT_TRUE(mine);
  EXPECT_TRUE(attempt_alive(read_attempts(dir).at(0), 120));
  // A child claims attempt 2 and exits without ending it, as a kill -9 would leave it.
  const pid_t child = fork();
  if (child == 0) {
    auto claim = Claim::try_create(dir, 2, 60, nullptr);
    _exit(claim ? 0 : 1);  // no destructor, no finish()
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_EQ(WEXITSTATUS(status), 0);
  const auto attempts = read_attempts(dir);
  ASSERT_EQ(attempts.size(), 2u);
  EXPECT_EQ(attempts[1].pid, static_cast<long>(child));
  EXPECT_FALSE(attempt_alive(attempts[1], 120)) << "the child is gone: its claim is dead at once";
}

TEST(BatchClaims, AnotherHostsAttemptIsAliveUntilItsHeartbeatIsStale) {
  const fs::path dir = fresh_dir("stale");
  AttemptRecord a;
  a.attempt = 1;
  a.host = "some-other-node";
  a.pid = 1;
  a.started = unix_now() - 1000;
  a.heartbeat = unix_now() - 5;
  write_attempt(dir, a);
  EXPECT_TRUE(attempt_alive(read_attempts(dir).at(0), 120));
  a.heartbeat = unix_now() - 500;
  write_attempt(dir, a);
  EXPECT_FALSE(attempt_alive(read_attempts(dir).at(0), 120));
}

TEST(BatchClaims, HeartbeatRenewsAndANewerAttemptMeansLost) {
  const fs::path dir = fresh_dir("heartbeat");
  std::atomic<bool> told{false};
  auto claim = Claim::try_create(dir, 1, 0.05, [&] { told = true; });
  ASSERT_TRUE(claim);
  const double first = read_attempts(dir).at(0).heartbeat;
  for (int i = 0; i < 200 && read_attempts(dir).at(0).heartbeat == first; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_GT(read_attempts(dir).at(0).heartbeat, first);
  AttemptRecord taker;
  taker.attempt = 2;
  taker.host = "another";
  write_attempt(dir, taker);
  for (int i = 0; i < 200 && !claim->lost(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_TRUE(claim->lost());
  EXPECT_TRUE(told.load());
}

TEST(BatchFolder, ItemStatesFromAttemptsDoneAndErrors) {
  const fs::path out = fresh_dir("states");
  BatchManifest m;
  for (const char* id : {"a", "b", "c", "d", "e"}) {
    BatchItem item;
    item.id = id;
    item.mesh = "/x/" + std::string(id) + ".obj";
    item.prompt = std::string("prompt ") + id;
    m.items.push_back(item);
  }
  record_batch(out, m);
  // a: pending (nothing). b: running (a live claim). c: done. d: failed with no retry left.
  // e: its worker died, one failure, retry pending.
  auto b = Claim::try_create(item_dir(out, "b"), 1, 60, nullptr);
  fs::create_directories(item_dir(out, "c"));
  write_item_done(item_dir(out, "c"), 3.5, 1);
  fs::create_directories(item_dir(out, "d"));
  write_item_error(item_dir(out, "d"), "d.obj: truncated", 1, 2, true);
  AttemptRecord dead;
  dead.attempt = 1;
  dead.host = this_host();
  dead.pid = 999999999;  // no such process
  dead.started = dead.heartbeat = unix_now();
  fs::create_directories(item_dir(out, "e"));
  write_attempt(item_dir(out, "e"), dead);

  const BatchStatus s = batch_status(out);
  ASSERT_EQ(s.items.size(), 5u);
  EXPECT_EQ(s.items[0].state, "pending");
  EXPECT_EQ(s.items[1].state, "running");
  EXPECT_EQ(s.items[2].state, "done");
  EXPECT_EQ(s.items[3].state, "failed");
  EXPECT_EQ(s.items[3].error, "d.obj: truncated");
  EXPECT_EQ(s.items[4].state, "pending");
  EXPECT_EQ(s.items[4].failures, 1);
  const json j = status_to_json(s);
  EXPECT_EQ(j["counts"]["pending"], 2);
  EXPECT_EQ(j["counts"]["running"], 1);
  EXPECT_EQ(j["counts"]["done"], 1);
  EXPECT_EQ(j["counts"]["failed"], 1);
  EXPECT_EQ(j["items"][3]["error"], "d.obj: truncated");

  write_gallery(out, s);
  std::ifstream page(out / "index.html");
  const std::string html((std::istreambuf_iterator<char>(page)), {});
  for (const char* id : {"prompt a", "prompt b", "prompt c", "prompt d", "prompt e"})
    EXPECT_NE(html.find(id), std::string::npos) << id;
  EXPECT_NE(html.find("d.obj: truncated"), std::string::npos);

  // Another manifest's items in the same folder are refused.
  BatchManifest other = m;
  other.items.pop_back();
  EXPECT_THROW(record_batch(out, other), Error);
  EXPECT_NO_THROW(record_batch(out, m));
}

}  // namespace
}  // namespace texture::batch
