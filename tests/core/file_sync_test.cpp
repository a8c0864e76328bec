// Atomic writes must survive a power cut, not only a killed process: the temporary file is
// flushed to disk before the rename and its folder after it. fsync is interposed here (this
// binary's definition wins over libc's for the statically linked core) to see the order.
#include <dlfcn.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "core/disk_sync.h"
#include "core/file_util.h"

namespace fs = std::filesystem;

namespace {
struct Sync {
  std::string path;
  bool target_existed;  // whether the renamed file was in place when this fsync ran
};
std::vector<Sync> g_syncs;
fs::path g_target;
}  // namespace

extern "C" int fsync(int fd) {
  static auto real = reinterpret_cast<int (*)(int)>(dlsym(RTLD_NEXT, "fsync"));
  char buffer[4096];
  const ssize_t n = readlink(("/proc/self/fd/" + std::to_string(fd)).c_str(), buffer, sizeof(buffer) - 1);
  if (n > 0) {
    std::error_code ec;
    g_syncs.push_back({std::string(buffer, static_cast<size_t>(n)), fs::exists(g_target, ec)});
  }
  return real(fd);
}

namespace texture {
namespace {

TEST(FileSync, AtomicWriteSyncsTheFileBeforeTheRenameAndTheFolderAfter) {
  const fs::path dir = fs::canonical(fs::temp_directory_path()) / ("texture_file_sync_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  g_target = dir / "out.txt";
  g_syncs.clear();
  write_text_atomically(g_target, "hello\n");
  ASSERT_EQ(g_syncs.size(), 2u);
  EXPECT_EQ(fs::path(g_syncs[0].path).parent_path(), dir);
  EXPECT_NE(g_syncs[0].path.find(".out.txt.tmp"), std::string::npos) << g_syncs[0].path;
  EXPECT_FALSE(g_syncs[0].target_existed) << "the file was synced after the rename";
  EXPECT_EQ(fs::path(g_syncs[1].path), dir);
  EXPECT_TRUE(g_syncs[1].target_existed) << "the folder was synced before the rename";
  fs::remove_all(dir);
}

TEST(FileSync, StagedFolderTreeIsSynced) {
  const fs::path dir = fs::canonical(fs::temp_directory_path()) / ("texture_tree_sync_" + std::to_string(::getpid()));
  fs::create_directories(dir / "sub");
  write_text_atomically(dir / "sub" / "a.txt", "a");
  g_syncs.clear();
  sync_tree_to_disk(dir);
  std::vector<std::string> paths;
  for (const auto& s : g_syncs) paths.push_back(s.path);
  EXPECT_NE(std::find(paths.begin(), paths.end(), (dir / "sub" / "a.txt").string()), paths.end());
  EXPECT_NE(std::find(paths.begin(), paths.end(), (dir / "sub").string()), paths.end());
  EXPECT_EQ(paths.back(), dir.string());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace texture
