#include "core/file_util.h"

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <system_error>
#include <unistd.h>

#include "core/disk_sync.h"
#include "core/error.h"

namespace fs = std::filesystem;

namespace texture {

void require_regular_file(const fs::path& path) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (ec || !fs::exists(status)) fail_file(path.string(), "no such file");
  if (fs::is_directory(status)) fail_file(path.string(), "is a directory, expected a file");
  if (!fs::is_regular_file(status)) fail_file(path.string(), "not a regular file");
}

std::vector<std::uint8_t> read_file_bytes(const fs::path& path, std::uint64_t max_bytes) {
  require_regular_file(path);
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) fail_file(path.string(), "cannot read size: " + ec.message());
  if (size > max_bytes) fail_file(path.string(), "file is too large (" + std::to_string(size) + " bytes)");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail_file(path.string(), std::string("cannot open: ") + std::strerror(errno));
  std::vector<std::uint8_t> bytes(size);
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size)))
    fail_file(path.string(), "read failed");
  return bytes;
}

std::string read_file_text(const fs::path& path) {
  const auto bytes = read_file_bytes(path);
  return std::string(bytes.begin(), bytes.end());
}

void write_atomically(const fs::path& path, const std::function<void(const fs::path& tmp)>& write) {
  static std::atomic<unsigned> counter{0};
  const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::error_code ec;
  if (!parent.empty() && !fs::exists(parent, ec)) {
    fs::create_directories(parent, ec);
    if (ec) fail_file(parent.string(), "cannot create directory: " + ec.message());
  }
  if (fs::is_directory(path, ec)) fail_file(path.string(), "is a directory, cannot write a file there");
  const fs::path tmp = parent / ("." + path.filename().string() + ".tmp" + std::to_string(::getpid()) +
                                 "." + std::to_string(counter++));
  try {
    write(tmp);
    // The data must be on disk before the rename makes it the file: otherwise a power cut can
    // leave the new name pointing at an empty or partial file in place of the good old one.
    sync_to_disk(tmp);
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    fail_file(path.string(), "cannot write: " + ec.message());
  }
  sync_to_disk(parent);  // the rename itself is an entry of the folder
}

void write_file_atomically(const fs::path& path, const void* data, std::size_t size) {
  write_atomically(path, [&](const fs::path& tmp) {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) fail_file(path.string(), std::string("cannot write: ") + std::strerror(errno));
    const bool ok = std::fwrite(data, 1, size, f) == size;
    const bool closed = std::fclose(f) == 0;
    if (!ok || !closed) fail_file(path.string(), "write failed (disk full?)");
  });
}

void write_text_atomically(const fs::path& path, const std::string& text) {
  write_file_atomically(path, text.data(), text.size());
}

std::string absolute_path(const std::string& path) {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::weakly_canonical(std::filesystem::absolute(path), ec);
  return ec ? std::filesystem::absolute(path).lexically_normal().string() : p.string();
}

}  // namespace texture
