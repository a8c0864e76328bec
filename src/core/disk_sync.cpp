#include "core/disk_sync.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>

#include "core/error.h"

namespace fs = std::filesystem;

namespace texture {

void sync_to_disk(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail_file(path.string(), std::string("cannot open to flush it to disk: ") + std::strerror(errno));
  const bool is_dir = fs::is_directory(path);
  int rc = 0;
  do {
    rc = ::fsync(fd);
  } while (rc != 0 && errno == EINTR);
  const int err = errno;
  ::close(fd);
  // Some file systems cannot sync a folder (EINVAL); the file itself was synced before.
  if (rc != 0 && !(is_dir && (err == EINVAL || err == ENOTSUP)))
    fail_file(path.string(), std::string("cannot flush to disk: ") + std::strerror(err));
}

void sync_tree_to_disk(const fs::path& dir) {
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (it->is_regular_file(ec) || it->is_directory(ec)) sync_to_disk(it->path());
  if (ec) fail_file(dir.string(), "cannot list to flush it to disk: " + ec.message());
  sync_to_disk(dir);
}

}  // namespace texture
