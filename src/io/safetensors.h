// safetensors reading and writing, without libtorch (tests, fixtures and tools use it too; the
// diffusion layer wraps the views into torch tensors). Format: 8-byte little-endian header
// length N, N bytes of JSON {name: {dtype, shape, data_offsets}, "__metadata__": {..}}, then
// the raw little-endian data. Files are memory-mapped; the header is validated exactly
// (see SafetensorsFile::open) so a malicious or truncated file is an Error, never a crash.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace texture {

enum class DType { F64, F32, F16, BF16, I64, I32, I16, I8, U8, BOOL };

const char* dtype_name(DType d);     // "F32", ...
std::size_t dtype_size(DType d);     // bytes per element

struct TensorView {
  std::string name;
  DType dtype = DType::F32;
  std::vector<std::int64_t> shape;
  const std::uint8_t* data = nullptr;  // into the mapping; valid while the file lives
  std::size_t nbytes = 0;

  std::int64_t numel() const;
  // Converts any numeric dtype to float32 / int64 / float64 (element order unchanged).
  std::vector<float> to_f32() const;
  std::vector<double> to_f64() const;
  std::vector<std::int64_t> to_i64() const;
};

class SafetensorsFile {
 public:
  // Throws Error("PATH: ...") on a missing file, a bad header (length > 100 MB or past the
  // end, not a JSON object, unknown dtype, negative shape, byte size != offsets, offsets out
  // of the buffer, overlaps or holes between tensors).
  static std::shared_ptr<SafetensorsFile> open(const std::string& path);
  ~SafetensorsFile();
  SafetensorsFile(const SafetensorsFile&) = delete;
  SafetensorsFile& operator=(const SafetensorsFile&) = delete;

  const std::string& path() const { return path_; }
  const std::vector<TensorView>& tensors() const { return tensors_; }  // in file order
  const TensorView* find(const std::string& name) const;               // nullptr if absent
  const TensorView& get(const std::string& name) const;                // Error if absent
  const std::map<std::string, std::string>& metadata() const { return metadata_; }

 private:
  SafetensorsFile() = default;
  std::string path_;
  void* map_ = nullptr;
  std::size_t map_size_ = 0;
  std::vector<TensorView> tensors_;
  std::map<std::string, std::size_t> index_;
  std::map<std::string, std::string> metadata_;
};

// Collects tensors and writes them atomically in one file (tensors sorted by name, header
// padded with spaces to a multiple of 8, as the reference implementation does). write()
// streams the header and then each tensor's bytes to the file: nothing is assembled in memory.
class SafetensorsWriter {
 public:
  // Copies the bytes.
  void add(const std::string& name, DType dtype, const std::vector<std::int64_t>& shape, const void* data,
           std::size_t nbytes);
  // Does not copy: the bytes are read by write(), so they must stay alive and unchanged until
  // then. For multi-gigabyte weights and optimizer states, which a copy would double.
  void add_view(const std::string& name, DType dtype, const std::vector<std::int64_t>& shape, const void* data,
                std::size_t nbytes);
  void add_f32(const std::string& name, const std::vector<std::int64_t>& shape, const std::vector<float>& values);
  void add_i64(const std::string& name, const std::vector<std::int64_t>& shape,
               const std::vector<std::int64_t>& values);
  void add_u8(const std::string& name, const std::vector<std::int64_t>& shape,
              const std::vector<std::uint8_t>& values);
  void set_metadata(const std::string& key, const std::string& value) { metadata_[key] = value; }
  void write(const std::string& path) const;

 private:
  struct Entry {
    DType dtype;
    std::vector<std::int64_t> shape;
    std::vector<std::uint8_t> owned;     // add()'s copy
    const std::uint8_t* data = nullptr;  // add_view()'s bytes; nullptr for a copy
    std::size_t nbytes = 0;
  };
  std::map<std::string, Entry> entries_;
  std::map<std::string, std::string> metadata_;
};

// Parses a header (the N JSON bytes) against a data buffer of `data_size` bytes; the fuzz
// target calls this directly.
void validate_safetensors_header(const std::string& json_text, std::size_t data_size);

// A whole file image already in memory (8-byte length, header, data), validated exactly as
// SafetensorsFile::open does (open() maps the file and calls this). The views point into
// `bytes`; `what` names the source in error messages.
struct SafetensorsContents {
  std::vector<TensorView> tensors;  // in data order
  std::map<std::string, std::string> metadata;
};
SafetensorsContents parse_safetensors(const std::uint8_t* bytes, std::size_t size, const std::string& what);

}  // namespace texture
