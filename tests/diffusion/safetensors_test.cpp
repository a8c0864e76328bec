// safetensors reader / writer: round trips, every dtype conversion, the reference fixtures,
// and every malformed-header case the format forbids (each must be a texture::Error).
#include "io/safetensors.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_support.h"

namespace texture {
namespace {

namespace fs = std::filesystem;

std::vector<std::uint8_t> file_image(const std::string& header, const std::vector<std::uint8_t>& data,
                                     std::uint64_t header_len_field) {
  std::vector<std::uint8_t> out;
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(header_len_field >> (8 * i)));
  out.insert(out.end(), header.begin(), header.end());
  out.insert(out.end(), data.begin(), data.end());
  return out;
}

std::vector<std::uint8_t> file_image(const std::string& header, const std::vector<std::uint8_t>& data) {
  return file_image(header, data, header.size());
}

void write_bytes(const fs::path& p, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// Parses from memory and from a file on disk; both must agree on the outcome.
std::string parse_error(const std::vector<std::uint8_t>& bytes) {
  std::string mem_error, file_error;
  try {
    parse_safetensors(bytes.data(), bytes.size(), "mem");
  } catch (const Error& e) {
    mem_error = e.what();
  }
  const fs::path p = test::temp_dir("safetensors_bad") / "bad.safetensors";
  write_bytes(p, bytes);
  try {
    SafetensorsFile::open(p.string());
  } catch (const Error& e) {
    file_error = e.what();
    EXPECT_NE(file_error.find(p.string()), std::string::npos) << "message must name the file: " << file_error;
  }
  EXPECT_EQ(mem_error.empty(), file_error.empty());
  return mem_error;
}

TEST(Safetensors, RoundTripEveryDtypeAndMetadata) {
  SafetensorsWriter w;
  w.add_f32("b.f32", {2, 3}, {1.5f, -2.f, 0.f, 3.25f, 1e-8f, -7.f});
  w.add_i64("a.i64", {3}, {-5, 0, 1ll << 40});
  w.add_u8("c.u8", {2, 2}, {0, 1, 200, 255});
  const double f64[] = {0.1, -1e300};
  w.add("d.f64", DType::F64, {2}, f64, sizeof(f64));
  // 1, -2, 65504 (max), 2^-24 (smallest subnormal), +inf, 0.5 in IEEE half.
  const std::uint16_t f16[] = {0x3C00, 0xC000, 0x7BFF, 0x0001, 0x7C00, 0x3800};
  w.add("e.f16", DType::F16, {6}, f16, sizeof(f16));
  const std::uint16_t bf16[] = {0x3F80, 0xC040, 0x0000};  // 1, -3, 0
  w.add("f.bf16", DType::BF16, {3}, bf16, sizeof(bf16));
  const std::int32_t i32[] = {-70000, 5};
  w.add("g.i32", DType::I32, {1, 2}, i32, sizeof(i32));
  const std::int16_t i16[] = {-300};
  w.add("h.i16", DType::I16, {1}, i16, sizeof(i16));
  const std::int8_t i8[] = {-128, 127};
  w.add("i.i8", DType::I8, {2}, i8, sizeof(i8));
  const std::uint8_t b[] = {0, 1, 1};
  w.add("j.bool", DType::BOOL, {3}, b, sizeof(b));
  w.add("k.empty", DType::F32, {0, 4}, nullptr, 0);
  w.set_metadata("format", "pt");
  w.set_metadata("quote\"key", "value with \"quotes\"");
  const fs::path p = test::temp_dir("safetensors_rt") / "rt.safetensors";
  w.write(p.string());

  auto f = SafetensorsFile::open(p.string());
  EXPECT_EQ(f->metadata().at("format"), "pt");
  EXPECT_EQ(f->metadata().at("quote\"key"), "value with \"quotes\"");
  ASSERT_EQ(f->tensors().size(), 11u);
  // Data laid out in name order, so file order is name order here.
  for (std::size_t i = 1; i < f->tensors().size(); ++i)
    EXPECT_LT(f->tensors()[i - 1].name, f->tensors()[i].name);

  EXPECT_EQ(f->get("b.f32").shape, (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ(f->get("b.f32").to_f32(), (std::vector<float>{1.5f, -2.f, 0.f, 3.25f, 1e-8f, -7.f}));
  EXPECT_EQ(f->get("a.i64").to_i64(), (std::vector<std::int64_t>{-5, 0, 1ll << 40}));
  EXPECT_EQ(f->get("c.u8").to_f32(), (std::vector<float>{0, 1, 200, 255}));
  EXPECT_EQ(f->get("d.f64").to_f64(), (std::vector<double>{0.1, -1e300}));
  const auto h = f->get("e.f16").to_f32();
  EXPECT_EQ(h[0], 1.f);
  EXPECT_EQ(h[1], -2.f);
  EXPECT_EQ(h[2], 65504.f);
  EXPECT_EQ(h[3], std::ldexp(1.f, -24));
  EXPECT_TRUE(std::isinf(h[4]) && h[4] > 0);
  EXPECT_EQ(h[5], 0.5f);
  EXPECT_EQ(f->get("f.bf16").to_f32(), (std::vector<float>{1.f, -3.f, 0.f}));
  EXPECT_EQ(f->get("g.i32").to_i64(), (std::vector<std::int64_t>{-70000, 5}));
  EXPECT_EQ(f->get("h.i16").to_f64(), (std::vector<double>{-300}));
  EXPECT_EQ(f->get("i.i8").to_i64(), (std::vector<std::int64_t>{-128, 127}));
  EXPECT_EQ(f->get("j.bool").to_i64(), (std::vector<std::int64_t>{0, 1, 1}));
  EXPECT_EQ(f->get("k.empty").numel(), 0);
  EXPECT_EQ(f->find("missing"), nullptr);
  EXPECT_THROW(f->get("missing"), Error);
  // Integral floats convert to integers; fractional ones are an error, not a silent floor.
  EXPECT_EQ(f->get("d.f64").dtype, DType::F64);
  EXPECT_THROW(f->get("b.f32").to_i64(), Error);

  // Header padded with spaces to a multiple of 8, as the reference writer does.
  std::ifstream in(p, std::ios::binary);
  std::uint8_t len_bytes[8];
  in.read(reinterpret_cast<char*>(len_bytes), 8);
  std::uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | len_bytes[i];
  EXPECT_EQ(n % 8, 0u);
  std::string header(n, '\0');
  in.read(header.data(), static_cast<std::streamsize>(n));
  EXPECT_EQ(header.front(), '{');
  const auto last = header.find_last_not_of(' ');
  EXPECT_EQ(header[last], '}');
}

TEST(Safetensors, WriterRejectsInconsistentSizes) {
  SafetensorsWriter w;
  EXPECT_THROW(w.add_f32("x", {2, 2}, {1.f, 2.f, 3.f}), Error);
  EXPECT_THROW(w.add_f32("x", {-1}, {}), Error);
  EXPECT_THROW(w.add_f32("__metadata__", {1}, {1.f}), Error);
}

// add_view borrows the caller's bytes (the multi-gigabyte UNet is written without a copy): the
// file is the same as with add()'s copy, and what it holds is the memory as it is at write().
TEST(Safetensors, ViewsAreWrittenFromTheCallersMemory) {
  const fs::path dir = test::temp_dir("safetensors_views");
  std::vector<float> big(100000), small{1.f, 2.f, 3.f};
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = 0.5f * float(i);
  SafetensorsWriter copied, viewed;
  copied.add("big", DType::F32, {100000}, big.data(), big.size() * sizeof(float));
  copied.add_f32("small", {3}, small);
  viewed.add_view("big", DType::F32, {100000}, big.data(), big.size() * sizeof(float));
  viewed.add_view("small", DType::F32, {3}, small.data(), small.size() * sizeof(float));
  viewed.set_metadata("format", "pt");
  copied.set_metadata("format", "pt");
  copied.write((dir / "copied.safetensors").string());
  viewed.write((dir / "viewed.safetensors").string());
  std::ifstream a(dir / "copied.safetensors", std::ios::binary), b(dir / "viewed.safetensors", std::ios::binary);
  const std::string bytes_a((std::istreambuf_iterator<char>(a)), {}), bytes_b((std::istreambuf_iterator<char>(b)), {});
  EXPECT_EQ(bytes_a, bytes_b);
  EXPECT_GT(bytes_a.size(), 400000u);

  big[7] = -1.f;  // after add_view, before write: the view sees it, the copy does not
  viewed.write((dir / "viewed.safetensors").string());
  copied.write((dir / "copied.safetensors").string());
  EXPECT_EQ(SafetensorsFile::open((dir / "viewed.safetensors").string())->get("big").to_f32()[7], -1.f);
  EXPECT_EQ(SafetensorsFile::open((dir / "copied.safetensors").string())->get("big").to_f32()[7], 3.5f);
  EXPECT_THROW(viewed.add_view("x", DType::F32, {2}, small.data(), 4), Error);  // 2 floats are 8 bytes
}

TEST(Safetensors, WriteIsAtomicOverAnOldFile) {
  const fs::path p = test::temp_dir("safetensors_atomic") / "x.safetensors";
  SafetensorsWriter w;
  w.add_f32("x", {1}, {42.f});
  w.write(p.string());
  SafetensorsWriter w2;
  w2.add_f32("y", {2}, {1.f, 2.f});
  w2.write(p.string());
  auto f = SafetensorsFile::open(p.string());
  ASSERT_EQ(f->tensors().size(), 1u);
  EXPECT_EQ(f->tensors()[0].name, "y");
  for (const auto& entry : fs::directory_iterator(p.parent_path()))
    EXPECT_EQ(entry.path().filename(), "x.safetensors") << "temporary left behind";
}

TEST(Safetensors, ReadsReferenceFixtures) {
  const fs::path ref = test::reference_dir();
  auto unet = SafetensorsFile::open((ref / "unet_depth/diffusion_pytorch_model.safetensors").string());
  EXPECT_EQ(unet->metadata().at("format"), "pt");
  const auto& conv_in = unet->get("conv_in.weight");
  EXPECT_EQ(conv_in.dtype, DType::F16);
  EXPECT_EQ(conv_in.shape, (std::vector<std::int64_t>{32, 5, 3, 3}));  // in_channels 5 (depth)
  std::int64_t params = 0;
  for (const auto& t : unet->tensors()) params += t.numel();
  EXPECT_EQ(params, 2447076);  // the count the fixture README states

  auto ac = SafetensorsFile::open((ref / "schedulers/alphas_cumprod.safetensors").string());
  const auto betas = ac->get("betas").to_f32();
  const auto acp = ac->get("alphas_cumprod").to_f32();
  ASSERT_EQ(betas.size(), 1000u);
  ASSERT_EQ(acp.size(), 1000u);
  EXPECT_NEAR(betas[0], 0.00085f, 1e-7f);
  EXPECT_NEAR(acp[0], 1.f - betas[0], 1e-7f);
}

TEST(Safetensors, TruncatedAndCorruptedRealFileFailCleanly) {
  const fs::path src = test::reference_dir() / "vae/case_decode_nonsquare.safetensors";
  std::ifstream in(src, std::ios::binary);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 1000u);
  for (std::size_t cut : {std::size_t{0}, std::size_t{4}, std::size_t{8}, std::size_t{100}, bytes.size() / 2,
                          bytes.size() - 1}) {
    std::vector<std::uint8_t> truncated(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(cut));
    EXPECT_FALSE(parse_error(truncated).empty()) << "cut at " << cut;
  }
  // Random byte flips inside the header: either still valid or an Error, never a crash.
  std::uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | bytes[i];
  std::mt19937 rng(7);
  int errors = 0;
  for (int trial = 0; trial < 300; ++trial) {
    auto mutated = bytes;
    const std::size_t pos = std::uniform_int_distribution<std::size_t>(0, 8 + n - 1)(rng);
    mutated[pos] = static_cast<std::uint8_t>(rng());
    try {
      auto c = parse_safetensors(mutated.data(), mutated.size(), "mutated");
      for (const auto& t : c.tensors) (void)t.to_f64();
    } catch (const Error&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, 0);
}

struct BadCase {
  const char* label;
  std::string header;
  std::size_t data_bytes;
  const char* expect;  // part of the message
};

TEST(Safetensors, EveryMalformedHeaderIsAnError) {
  const std::vector<BadCase> cases = {
      {"not json", "{\"a\": ", 0, "not valid JSON"},
      {"array", "[1, 2]", 0, "not a JSON object"},
      {"string", "\"x\"", 0, "not a JSON object"},
      {"entry not object", "{\"a\": 3}", 0, "not a JSON object"},
      {"unknown dtype", R"({"a":{"dtype":"F8","shape":[1],"data_offsets":[0,1]}})", 1, "unknown dtype"},
      {"lowercase dtype", R"({"a":{"dtype":"f32","shape":[1],"data_offsets":[0,4]}})", 4, "unknown dtype"},
      {"missing dtype", R"({"a":{"shape":[1],"data_offsets":[0,4]}})", 4, "dtype"},
      {"missing shape", R"({"a":{"dtype":"F32","data_offsets":[0,4]}})", 4, "shape"},
      {"missing offsets", R"({"a":{"dtype":"F32","shape":[1]}})", 4, "data_offsets"},
      {"one offset", R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0]}})", 4, "data_offsets"},
      {"negative shape", R"({"a":{"dtype":"F32","shape":[-1],"data_offsets":[0,4]}})", 4, "negative"},
      {"float shape", R"({"a":{"dtype":"F32","shape":[1.5],"data_offsets":[0,4]}})", 4, "non-negative integer"},
      {"negative offset", R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[-4,0]}})", 4, "negative"},
      {"size mismatch", R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,4]}})", 4, "need 8 bytes"},
      {"end before begin", R"({"a":{"dtype":"F32","shape":[0],"data_offsets":[4,0]}})", 4, "end before begin"},
      {"past buffer", R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})", 4, "outside the data buffer"},
      {"overflowing shape",
       R"({"a":{"dtype":"F64","shape":[4294967296,4294967296,16],"data_offsets":[0,8]}})", 8, "overflows"},
      {"overlap",
       R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},"b":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})",
       8, "overlaps"},
      {"duplicate range",
       R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},"b":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})",
       8, "overlaps"},
      {"hole",
       R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},"b":{"dtype":"F32","shape":[1],"data_offsets":[8,12]}})",
       12, "hole"},
      {"leading hole", R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})", 8, "hole"},
      {"trailing bytes", R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})", 12, "not described"},
      {"metadata array", R"({"__metadata__":[1]})", 0, "__metadata__"},
      {"metadata number value", R"({"__metadata__":{"k":1}})", 0, "__metadata__"},
  };
  for (const auto& c : cases) {
    const std::string err = parse_error(file_image(c.header, std::vector<std::uint8_t>(c.data_bytes, 0)));
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.label << ": got '" << err << "'";
    EXPECT_THROW(validate_safetensors_header(c.header, c.data_bytes), Error) << c.label;
  }
  // The same minimal header, well-formed, parses: the cases above fail for their own reason.
  const std::string ok = R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},"__metadata__":{"k":"v"}})";
  EXPECT_TRUE(parse_error(file_image(ok, std::vector<std::uint8_t>(4, 0))).empty());
  EXPECT_NO_THROW(validate_safetensors_header(ok, 4));
}

TEST(Safetensors, HeaderLengthFieldIsChecked) {
  const std::string ok = R"({"a":{"dtype":"U8","shape":[1],"data_offsets":[0,1]}})";
  EXPECT_NE(parse_error(file_image(ok, {7}, 200ull * 1000 * 1000)).find("100 MB"), std::string::npos);
  EXPECT_NE(parse_error(file_image(ok, {7}, ok.size() + 2)).find("past the end"), std::string::npos);
  EXPECT_NE(parse_error(file_image(ok, {7}, ~0ull)).find("100 MB"), std::string::npos);
  EXPECT_NE(parse_error({1, 2, 3}).find("too short"), std::string::npos);
  EXPECT_TRUE(parse_error(file_image(ok, {7})).empty());
}

TEST(Safetensors, MissingFileAndDirectoryAreErrors) {
  const fs::path dir = test::temp_dir("safetensors_missing");
  EXPECT_THROW(SafetensorsFile::open((dir / "nope.safetensors").string()), Error);
  EXPECT_THROW(SafetensorsFile::open(dir.string()), Error);
}

}  // namespace
}  // namespace texture
