#include "nn/diffusion/weights.h"

#include <sys/mman.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include <ATen/ATen.h>
#include <torch/utils.h>

#include "core/error.h"
#include "core/file_util.h"

namespace texture::diffusion {
namespace fs = std::filesystem;
namespace {

std::string shape_string(c10::IntArrayRef s) {
  std::string r = "[";
  for (std::size_t i = 0; i < s.size(); ++i) r += (i ? ", " : "") + std::to_string(s[i]);
  return r + "]";
}

c10::ScalarType torch_dtype(DType d, const std::string& where) {
  switch (d) {
    case DType::F64: return c10::kDouble;
    case DType::F32: return c10::kFloat;
    case DType::F16: return c10::kHalf;
    case DType::BF16: return c10::kBFloat16;
    case DType::I64: return c10::kLong;
    case DType::I32: return c10::kInt;
    case DType::I16: return c10::kShort;
    case DType::I8: return c10::kChar;
    case DType::U8: return c10::kByte;
    case DType::BOOL: return c10::kBool;
  }
  fail(where + ": unknown dtype");
}

bool is_float(DType d) { return d == DType::F64 || d == DType::F32 || d == DType::F16 || d == DType::BF16; }

// A read-only torch view of the mapped bytes (never written through; copied out at once).
torch::Tensor borrow(const TensorView& v, const std::string& where) {
  return at::from_blob(const_cast<std::uint8_t*>(v.data), v.shape, at::TensorOptions().dtype(torch_dtype(v.dtype, where)));
}

// Gives the mapped file pages of a tensor that has been copied back to the kernel, so that
// loading a 1.7 GB UNet does not hold the file's pages and the converted copy at once (peak
// RSS with both UNets, VAE and text encoder). Only whole pages inside the tensor; the mapping
// is read-only and private, so dropped pages would just be read again from the file.
void release_pages(const TensorView& v) {
  static const std::uintptr_t page = static_cast<std::uintptr_t>(sysconf(_SC_PAGESIZE));
  const auto begin = reinterpret_cast<std::uintptr_t>(v.data);
  const std::uintptr_t first = (begin + page - 1) / page * page;
  const std::uintptr_t last = (begin + v.nbytes) / page * page;
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_DONTNEED);
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

void load_weights(torch::nn::Module& m, const SafetensorsFile& f, c10::ScalarType dtype,
                  const std::function<std::string(const std::string&)>& rename) {
  torch::NoGradGuard no_grad;
  std::map<std::string, torch::Tensor> targets;
  for (const auto& p : m.named_parameters(/*recurse=*/true)) targets[p.key()] = p.value();
  for (const auto& b : m.named_buffers(/*recurse=*/true)) targets[b.key()] = b.value();
  std::map<std::string, bool> loaded;

  for (const TensorView& v : f.tensors()) {
    const std::string name = rename ? rename(v.name) : v.name;
    if (name.empty()) continue;
    auto it = targets.find(name);
    if (it == targets.end()) {
      if (ends_with(name, "position_ids")) continue;  // non-persistent buffer of old checkpoints
      fail_file(f.path(), "unexpected tensor " + v.name + " (the model has no such weight; wrong model kind or config?)");
    }
    if (!is_float(v.dtype))
      fail_file(f.path(), "tensor " + v.name + " has dtype " + dtype_name(v.dtype) + ", expected F32, F16 or BF16");
    if (loaded.count(name)) fail_file(f.path(), "tensor " + name + " appears twice (after renaming " + v.name + ")");
    torch::Tensor& target = it->second;
    torch::Tensor src = borrow(v, f.path() + ": " + v.name);
    if (src.sizes() != target.sizes()) {
      // LDM / SD1 checkpoints store some linear layers as 1x1 convs [out, in, 1, 1].
      const bool squeezable = target.dim() == 2 && src.dim() == 4 && src.size(2) == 1 && src.size(3) == 1 &&
                              src.size(0) == target.size(0) && src.size(1) == target.size(1);
      if (!squeezable)
        fail_file(f.path(), "tensor " + v.name + " has shape " + shape_string(src.sizes()) + ", the model expects " +
                                shape_string(target.sizes()));
      src = src.view(target.sizes());
    }
    if (target.scalar_type() != dtype) target.set_data(at::empty(target.sizes(), target.options().dtype(dtype)));
    target.copy_(src);
    release_pages(v);
    loaded[name] = true;
  }
  std::vector<std::string> missing;
  for (const auto& [name, t] : targets)
    if (!loaded.count(name)) missing.push_back(name);
  if (!missing.empty()) {
    std::string msg = "missing tensor " + missing.front();
    if (missing.size() > 1) msg += " (and " + std::to_string(missing.size() - 1) + " more)";
    fail_file(f.path(), msg + "; is this the right model kind and config.json?");
  }
}

void save_weights(const torch::nn::Module& m, const std::string& path, DType dtype) {
  c10::ScalarType st;
  switch (dtype) {
    case DType::F32: st = c10::kFloat; break;
    case DType::F16: st = c10::kHalf; break;
    case DType::BF16: st = c10::kBFloat16; break;
    default: fail(path + ": weights can be saved as F32, F16 or BF16 only");
  }
  // The writer reads each tensor's memory when it writes (add_view): a float32 CPU model is
  // written without a copy of its weights; converted tensors live in `keep` until then.
  SafetensorsWriter w;
  std::vector<torch::Tensor> keep;
  auto add = [&](const std::string& name, const torch::Tensor& t) {
    keep.push_back(t.detach().to(at::kCPU).to(st).contiguous());
    const auto& c = keep.back();
    w.add_view(name, dtype, std::vector<std::int64_t>(c.sizes().begin(), c.sizes().end()), c.data_ptr(), c.nbytes());
  };
  for (const auto& p : m.named_parameters(true)) add(p.key(), p.value());
  for (const auto& b : m.named_buffers(true)) add(b.key(), b.value());
  w.set_metadata("format", "pt");
  w.write(path);
}

std::string find_weights_file(const std::string& component_dir, const std::string& stem) {
  const fs::path dir(component_dir);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) fail_file(component_dir, "no such model folder");
  for (const char* suffix : {".safetensors", ".fp16.safetensors"}) {
    const fs::path p = dir / (stem + suffix);
    if (fs::is_regular_file(p, ec)) return p.string();
  }
  for (const char* suffix : {".bin", ".fp16.bin", ".ckpt"}) {
    if (fs::exists(dir / (stem + suffix), ec))
      fail_file(component_dir, "only " + stem + suffix +
                                   " (a Python pickle) is here; texture reads safetensors only: convert it with "
                                   "diffusers' save_pretrained(..., safe_serialization=True)");
  }
  fail_file(component_dir, "no " + stem + ".safetensors (or " + stem + ".fp16.safetensors) in this folder");
}

nlohmann::json read_component_config(const std::string& component_dir) {
  const fs::path dir(component_dir);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) fail_file(component_dir, "no such model folder");
  const fs::path path = dir / "config.json";
  if (!fs::exists(path, ec)) fail_file(path.string(), "missing (every model folder needs its config.json)");
  const std::string text = read_file_text(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    fail_file(path.string(), std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object()) fail_file(path.string(), "not a JSON object");
  return j;
}

void require_class_name(const nlohmann::json& config, const std::string& config_path, const std::string& expected) {
  std::string found;
  if (config.contains("_class_name") && config["_class_name"].is_string())
    found = config["_class_name"].get<std::string>();
  else if (config.contains("architectures") && config["architectures"].is_array() && !config["architectures"].empty() &&
           config["architectures"][0].is_string())
    found = config["architectures"][0].get<std::string>();
  if (!found.empty() && found != expected) fail_file(config_path, "is a " + found + ", expected a " + expected);
}

ModelSize model_size(const torch::nn::Module& m) {
  ModelSize s;
  auto add = [&](const torch::Tensor& t) {
    s.parameters += t.numel();
    s.bytes += static_cast<std::int64_t>(t.nbytes());
  };
  for (const auto& p : m.parameters(true)) add(p);
  for (const auto& b : m.buffers(true)) add(b);
  return s;
}

std::string describe_model_size(const ModelSize& s) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.1f M parameters, %.2f GB", double(s.parameters) / 1e6, double(s.bytes) / 1e9);
  return buf;
}

torch::Tensor tensor_from_view(const TensorView& v, c10::ScalarType float_dtype) {
  torch::Tensor t = borrow(v, v.name);
  return is_float(v.dtype) ? t.to(float_dtype, /*non_blocking=*/false, /*copy=*/true)
                           : t.to(c10::kLong, /*non_blocking=*/false, /*copy=*/true);
}

void add_tensor(SafetensorsWriter& w, const std::string& name, const torch::Tensor& t) {
  auto c = t.detach().to(at::kCPU);
  const std::vector<std::int64_t> shape(c.sizes().begin(), c.sizes().end());
  if (c.is_floating_point()) {
    c = c.to(at::kFloat).contiguous();
    w.add(name, DType::F32, shape, c.data_ptr(), c.nbytes());
  } else {
    c = c.to(at::kLong).contiguous();
    w.add(name, DType::I64, shape, c.data_ptr(), c.nbytes());
  }
}

}  // namespace texture::diffusion
