// File helpers shared by every writer and reader: atomic writes (a failed run never leaves a
// half-written file where a good one was) and checked reads (directories, missing files and
// unreadable files are clear errors).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace texture {

// Checks that `path` names a readable regular file (not a directory); throws Error otherwise.
void require_regular_file(const std::filesystem::path& path);

// Reads a whole file; throws Error naming the file on any failure. `max_bytes` guards against
// absurd inputs.
std::vector<std::uint8_t> read_file_bytes(const std::filesystem::path& path,
                                          std::uint64_t max_bytes = (1ull << 34));
std::string read_file_text(const std::filesystem::path& path);

// `path` absolute, with links and "." / ".." resolved as far as it exists (run.json records
// paths so).
std::string absolute_path(const std::string& path);

// Writes `path` by calling `write(tmp)` on a temporary sibling and renaming it over `path`
// only when `write` returns normally. On an exception the temporary is removed and the old
// file (if any) stays untouched. The temporary is flushed to disk before the rename and the
// folder after it (core/disk_sync.h), so the write also survives a power cut.
void write_atomically(const std::filesystem::path& path,
                      const std::function<void(const std::filesystem::path& tmp)>& write);
void write_file_atomically(const std::filesystem::path& path, const void* data, std::size_t size);
void write_text_atomically(const std::filesystem::path& path, const std::string& text);

}  // namespace texture
