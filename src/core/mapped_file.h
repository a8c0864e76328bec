// A whole file mapped read-only into memory. Large text meshes are parsed straight from the page
// cache: reading them into a std::vector zero-fills and copies every byte first, which cost as much
// as the parse of a 90 MB OBJ.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string_view>

namespace texture {

class MappedFile {
 public:
  // Throws Error naming the file when it is missing, not a regular file or cannot be mapped.
  explicit MappedFile(const std::filesystem::path& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  std::string_view text() const { return {static_cast<const char*>(data_), size_}; }
  std::size_t size() const { return size_; }

 private:
  void* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace texture
