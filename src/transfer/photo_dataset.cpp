#include "transfer/photo_dataset.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <system_error>

#include "core/error.h"
#include "core/seed_mix.h"
#include "geometry/augment.h"
#include "image/image_io.h"
#include "image/ops.h"
#include "image/photo_orientation.h"
#include "transfer/dataset.h"

namespace fs = std::filesystem;

namespace texture {
namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool is_image_name(const fs::path& p) {
  const std::string ext = lower(p.extension().string());
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg";
}

// One stream per (seed, index), unrelated to the mesh data set's (another odd constant).
std::uint64_t photo_stream_seed(std::uint64_t seed, std::int64_t index) {
  return mix64(seed ^ 0x70686f746f73ull ^ (kGoldenGamma * (static_cast<std::uint64_t>(index) + 1)));
}

void check_photo_numbers(const MethodConfig& config) {
  const TransferConfig& t = config.transfer;
  if (!(t.photo_saliency_threshold > 0.f && t.photo_saliency_threshold < 1.f))
    fail("config: transfer.photo_saliency_threshold must be in (0, 1)");
  if (!(t.photo_mask_min_coverage >= 0.f && t.photo_mask_max_coverage <= 1.f &&
        t.photo_mask_min_coverage < t.photo_mask_max_coverage))
    fail("config: transfer.photo_mask_min_coverage / photo_mask_max_coverage must satisfy 0 <= min < max <= 1");
  if (!(t.photo_scale_min > 0.f && t.photo_scale_max >= t.photo_scale_min && t.photo_scale_max <= 1.f))
    fail("config: transfer.photo_scale_min / photo_scale_max must satisfy 0 < min <= max <= 1");
  if (!(t.photo_crop_probability >= 0.f && t.photo_crop_probability <= 1.f))
    fail("config: transfer.photo_crop_probability must be in [0, 1]");
  if (!(t.photo_crop_min > 0.f && t.photo_crop_min <= 1.f)) fail("config: transfer.photo_crop_min must be in (0, 1]");
  if (t.dataset_image_size < 8 || t.dataset_image_size > 8192)
    fail("config: transfer.dataset_image_size must be in [8, 8192]");
  if (!(std::isfinite(config.crop.crop_scale) && config.crop.crop_scale >= 1.f))
    fail("config: crop.crop_scale must be at least 1");
}

// Area-average resize (each output pixel the mean of the source pixels under its footprint,
// fractional at the edges): photos are reduced up to ~10x, where image/ops' reference-parity
// resizes (no antialiasing) would alias.
Image resize_area(const Image& in, int width, int height) {
  if (width == in.width && height == in.height) return in;
  // Separable: rows first, then columns; weights are the overlap of [i, i+1) * step with pixels.
  auto pass = [](const Image& src, int out_w, int out_h, bool horizontal) {
    Image out(out_w, out_h, src.channels);
    const int n_in = horizontal ? src.width : src.height, n_out = horizontal ? out_w : out_h;
    const double step = double(n_in) / n_out;
    for (int o = 0; o < n_out; ++o) {
      const double a = o * step, b = (o + 1) * step;
      const int i0 = static_cast<int>(std::floor(a)), i1 = std::min(n_in, static_cast<int>(std::ceil(b)));
      for (int other = 0; other < (horizontal ? out_h : out_w); ++other)
        for (int c = 0; c < src.channels; ++c) {
          double sum = 0;
          for (int i = i0; i < i1; ++i) {
            const double w = std::min<double>(i + 1, b) - std::max<double>(i, a);
            sum += w * (horizontal ? src.at(i, other, c) : src.at(other, i, c));
          }
          (horizontal ? out.at(o, other, c) : out.at(other, o, c)) = static_cast<float>(sum / step);
        }
    }
    return out;
  };
  const Image rows = pass(in, width, in.height, true);
  return pass(rows, width, height, false);
}

// The matte's box (> 0.5) and coverage; box empty (x1 <= x0) when nothing is set.
void measure_matte(Photo& p) {
  p.box_x0 = p.matte.width, p.box_y0 = p.matte.height, p.box_x1 = 0, p.box_y1 = 0;
  std::size_t n = 0;
  for (int y = 0; y < p.matte.height; ++y)
    for (int x = 0; x < p.matte.width; ++x)
      if (p.matte.at(x, y) > 0.5f) {
        ++n;
        p.box_x0 = std::min(p.box_x0, x), p.box_x1 = std::max(p.box_x1, x + 1);
        p.box_y0 = std::min(p.box_y0, y), p.box_y1 = std::max(p.box_y1, y + 1);
      }
  p.coverage = static_cast<float>(double(n) / (double(p.matte.width) * p.matte.height));
}

// One channel of a mask file: its alpha when it has a varying one (a cut-out saved as a mask),
// else the mean of its colour channels (grey, or white-on-black RGB).
Image mask_from_file(const Image& m) {
  Image out(m.width, m.height, 1);
  const bool alpha = m.channels == 2 || m.channels == 4;
  bool alpha_varies = false;
  if (alpha)
    for (int y = 0; y < m.height && !alpha_varies; ++y)
      for (int x = 0; x < m.width; ++x)
        if (m.at(x, y, m.channels - 1) != m.at(0, 0, m.channels - 1)) {
          alpha_varies = true;
          break;
        }
  const int colours = alpha ? m.channels - 1 : m.channels;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      if (alpha_varies) {
        out.at(x, y) = m.at(x, y, m.channels - 1);
        continue;
      }
      float s = 0;
      for (int c = 0; c < colours; ++c) s += m.at(x, y, c);
      out.at(x, y) = s / colours;
    }
  return out;
}

// The photo's alpha as a matte, when it has one that is not fully opaque.
bool alpha_matte(const Image& photo, Image& matte) {
  if (photo.channels != 2 && photo.channels != 4) return false;
  bool transparent = false;
  matte = Image(photo.width, photo.height, 1);
  for (int y = 0; y < photo.height; ++y)
    for (int x = 0; x < photo.width; ++x) {
      const float a = photo.at(x, y, photo.channels - 1);
      matte.at(x, y) = a;
      transparent = transparent || a < 1.f;
    }
  return transparent;
}

Image rgb_of(const Image& photo) {
  Image out(photo.width, photo.height, 3);
  for (int y = 0; y < photo.height; ++y)
    for (int x = 0; x < photo.width; ++x)
      for (int c = 0; c < 3; ++c) out.at(x, y, c) = photo.at(x, y, photo.channels >= 3 ? c : 0);
  return out;
}

// The mask files of `dir` by stem; a stem given twice (a.png and a.jpg) is ambiguous.
std::map<std::string, std::string> mask_files(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) fail_file(dir, "--masks must be a folder of mask images");
  std::map<std::string, std::string> out;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file(ec) || !is_image_name(e.path())) continue;
    const std::string stem = e.path().stem().string();
    if (out.count(stem))
      fail_file(dir, "two mask files for '" + stem + "' (" + out[stem] + ", " + e.path().string() + ")");
    out[stem] = e.path().string();
  }
  if (ec) fail_file(dir, "cannot list the folder (" + ec.message() + ")");
  return out;
}

bool is_direction(const std::string& w) {
  for (const char* d : kConceptDirections)
    if (w == d) return true;
  return false;
}

// Bilinear lookup with pixel centres at i + 0.5; false outside the image (background there).
bool bilinear(const Image& img, double x, double y, float* out) {
  if (x < 0 || y < 0 || x >= img.width || y >= img.height) return false;
  const double fx = std::clamp(x - 0.5, 0.0, double(img.width - 1)),
               fy = std::clamp(y - 0.5, 0.0, double(img.height - 1));
  const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
  const int x1 = std::min(x0 + 1, img.width - 1), y1 = std::min(y0 + 1, img.height - 1);
  const float ax = static_cast<float>(fx - x0), ay = static_cast<float>(fy - y0);
  for (int c = 0; c < img.channels; ++c) {
    const float top = img.at(x0, y0, c) * (1 - ax) + img.at(x1, y0, c) * ax;
    const float bottom = img.at(x0, y1, c) * (1 - ax) + img.at(x1, y1, c) * ax;
    out[c] = top * (1 - ay) + bottom * ay;
  }
  return true;
}

}  // namespace

std::vector<std::string> collect_photo_paths(const std::vector<std::string>& inputs, std::vector<std::string>* notes) {
  if (inputs.empty()) fail("--images: give a folder of photos or image files");
  std::vector<std::string> out;
  for (const auto& in : inputs) {
    std::error_code ec;
    if (fs::is_directory(in, ec)) {
      std::vector<std::string> found, other;
      for (const auto& e : fs::directory_iterator(in, ec)) {
        if (!e.is_regular_file(ec)) continue;
        (is_image_name(e.path()) ? found : other).push_back(e.path().string());
      }
      if (ec) fail_file(in, "cannot list the folder (" + ec.message() + ")");
      if (found.empty()) fail_file(in, "no PNG or JPEG images in this folder");
      std::sort(found.begin(), found.end());
      std::sort(other.begin(), other.end());
      if (!other.empty() && notes)
        notes->push_back(in + ": ignored " + std::to_string(other.size()) + " file(s) that are not PNG / JPEG (" +
                         fs::path(other.front()).filename().string() + (other.size() > 1 ? ", ..." : "") + ")");
      out.insert(out.end(), found.begin(), found.end());
    } else if (fs::exists(in, ec)) {
      out.push_back(in);
    } else {
      fail_file(in, "no such file or folder");
    }
  }
  return out;
}

Image largest_component_mask(const Image& saliency, float threshold) {
  const int w = saliency.width, h = saliency.height;
  Image out(w, h, 1, 0.f);
  // Component labels by flood fill (an explicit stack: no recursion depth on large blobs).
  // Hand-written: the project links no image-processing library that labels components.
  std::vector<int> label(static_cast<std::size_t>(w) * h, -1);
  std::vector<int> stack;
  int best = -1;
  std::size_t best_size = 0;
  int next = 0;
  for (int start = 0; start < w * h; ++start) {
    if (label[start] >= 0 || !(saliency.data[static_cast<std::size_t>(start) * saliency.channels] > threshold))
      continue;
    std::size_t size = 0;
    stack.push_back(start);
    label[start] = next;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      ++size;
      const int x = i % w, y = i / w;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx, ny = y + dy;
          if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
          const int j = ny * w + nx;
          if (label[j] >= 0 || !(saliency.data[static_cast<std::size_t>(j) * saliency.channels] > threshold)) continue;
          label[j] = next;
          stack.push_back(j);
        }
    }
    if (size > best_size) best_size = size, best = next;
    ++next;
  }
  for (int i = 0; i < w * h; ++i)
    if (best >= 0 && label[i] == best) out.data[i] = 1.f;
  return out;
}

std::vector<Photo> load_photos(const std::vector<std::string>& paths, const MethodConfig& config,
                               const PhotoLoadOptions& options, std::vector<std::string>* warnings) {
  check_photo_numbers(config);
  const TransferConfig& t = config.transfer;
  const std::map<std::string, std::string> masks =
      options.masks_dir.empty() ? std::map<std::string, std::string>{} : mask_files(options.masks_dir);

  // --direction WORD=PHOTO: PHOTO names a photo by path, file name or stem.
  std::vector<std::string> labels(paths.size());
  for (const auto& spec : options.directions) {
    const auto eq = spec.find('=');
    const std::string word = eq == std::string::npos ? spec : spec.substr(0, eq);
    const std::string name = eq == std::string::npos ? "" : spec.substr(eq + 1);
    if (!is_direction(word) || name.empty())
      fail("--direction '" + spec +
           "': expected WORD=PHOTO with WORD one of front, left, back, right, overhead, bottom");
    bool matched = false;
    for (std::size_t i = 0; i < paths.size(); ++i) {
      const fs::path p(paths[i]);
      if (paths[i] != name && p.filename().string() != name && p.stem().string() != name) continue;
      if (!labels[i].empty() && labels[i] != word)
        fail("--direction: " + paths[i] + " is labelled both " + labels[i] + " and " + word);
      labels[i] = word;
      matched = true;
    }
    if (!matched) fail("--direction '" + spec + "': no photo '" + name + "' among the --images");
  }

  std::vector<Photo> photos;
  for (std::size_t i = 0; i < paths.size(); ++i) {
    const std::string& path = paths[i];
    const Image file = load_photo(path);  // as displayed (EXIF orientation)
    if (file.width < kMinPhotoSide || file.height < kMinPhotoSide)
      fail_file(path, std::to_string(file.width) + "x" + std::to_string(file.height) +
                          " pixels is too small for a photo (at least " + std::to_string(kMinPhotoSide) +
                          " on each side)");
    Photo p;
    p.path = path;
    p.direction = labels[i];
    p.source_width = file.width, p.source_height = file.height;
    const auto mask = masks.find(fs::path(path).stem().string());
    if (mask != masks.end()) {
      p.matte = mask_from_file(load_photo(mask->second));  // as displayed, like the photo
      if (p.matte.width != file.width || p.matte.height != file.height)
        fail_file(mask->second, "mask is " + std::to_string(p.matte.width) + "x" + std::to_string(p.matte.height) +
                                    " but the photo " + path + " is " + std::to_string(file.width) + "x" +
                                    std::to_string(file.height));
      p.mask_source = "mask file " + mask->second;
    } else if (alpha_matte(file, p.matte)) {
      p.mask_source = "alpha";
    } else if (options.saliency) {
      Image s = options.saliency(rgb_of(file));
      if (s.empty() || s.channels < 1) fail_file(path, "the saliency model returned no mask");
      if (s.width != file.width || s.height != file.height) s = resize_bilinear(s, file.width, file.height);
      p.matte = largest_component_mask(s, t.photo_saliency_threshold);
      p.mask_source = "saliency";
    } else {
      fail_file(path, std::string("has no alpha mask (no transparent pixels)") +
                          (options.masks_dir.empty() ? "" : " and no mask in " + options.masks_dir) +
                          ": give --saliency-model DIR (U2-Net) or --masks DIR to find the object");
    }
    p.rgb = rgb_of(file);
    measure_matte(p);
    if (p.coverage < t.photo_mask_min_coverage || p.box_x1 <= p.box_x0) {
      if (warnings) warnings->push_back(path + ": skipped, its object mask (" + p.mask_source + ") is empty");
      continue;
    }
    if (p.coverage > t.photo_mask_max_coverage) {
      if (warnings)
        warnings->push_back(path + ": skipped, its object mask (" + p.mask_source + ") covers " +
                            std::to_string(static_cast<int>(std::lround(100 * p.coverage))) +
                            "% of the frame (no object to cut out)");
      continue;
    }
    // Reduce once: the largest window a sample takes (smallest crop of the largest scale) then
    // maps to about dataset_image_size pixels; training never needs more resolution.
    const double extent = std::max(p.box_x1 - p.box_x0, p.box_y1 - p.box_y0);
    const double needed = extent * config.crop.crop_scale / t.photo_scale_max * t.photo_crop_min;
    const double r = std::min(1.0, t.dataset_image_size / needed);
    if (r < 1.0) {
      const int w = std::max(1, static_cast<int>(std::lround(file.width * r)));
      const int h = std::max(1, static_cast<int>(std::lround(file.height * r)));
      p.rgb = resize_area(p.rgb, w, h);
      p.matte = resize_area(p.matte, w, h);
      measure_matte(p);
      if (p.box_x1 <= p.box_x0) {  // a thin object lost its > 0.5 pixels: keep its box
        p.box_x0 = static_cast<int>(r * p.box_x0), p.box_y0 = static_cast<int>(r * p.box_y0);
        p.box_x1 = p.box_x0 + 1, p.box_y1 = p.box_y0 + 1;
      }
    }
    photos.push_back(std::move(p));
  }
  if (photos.empty())
    fail("no usable photo: every object mask was empty or covered the whole frame (" + std::to_string(paths.size()) +
         " photo(s) given)");
  return photos;
}

PhotoDataset::PhotoDataset(std::vector<Photo> photos, const MethodConfig& config, const PhotoDatasetOptions& options,
                           DepthFunction depth)
    : photos_(std::move(photos)), config_(config), options_(options), depth_(std::move(depth)) {
  check_photo_numbers(config_);
  if (photos_.empty()) fail("photo data set: no photos");
  const int size = config_.transfer.dataset_image_size;
  if (options_.latent_size == 0 && size % 8 != 0)
    fail("config: transfer.dataset_image_size must be a multiple of 8 (the VAE's downsample factor)");
  if (options_.latent_size < 0 || options_.latent_size > size)
    fail("photo data set: the latent size must be in [1, dataset_image_size] (0 = dataset_image_size / 8)");
  latent_size_ = options_.latent_size > 0 ? options_.latent_size : size / 8;
  for (const Photo& p : photos_) {
    if (p.rgb.channels != 3 || p.matte.channels != 1 || p.rgb.width != p.matte.width ||
        p.rgb.height != p.matte.height || p.box_x1 <= p.box_x0 || p.box_y1 <= p.box_y0)
      fail("photo data set: " + p.path + " has no object box or a matte of another size");
    Image pm = p.rgb;
    for (int y = 0; y < pm.height; ++y)
      for (int x = 0; x < pm.width; ++x)
        for (int c = 0; c < 3; ++c) pm.at(x, y, c) *= std::clamp(p.matte.at(x, y), 0.f, 1.f);
    premultiplied_.push_back(std::move(pm));
  }
}

bool PhotoDataset::has_directions() const {
  for (const auto& p : photos_)
    if (!p.direction.empty()) return true;
  return false;
}

PhotoSample PhotoDataset::composite(std::int64_t index) const {
  if (index < 0) fail("photo data set: sample index must be non-negative");
  const TransferConfig& t = config_.transfer;
  PhotoSample s;
  s.index = index;
  s.photo = static_cast<int>(index % static_cast<std::int64_t>(photos_.size()));
  const Photo& p = photos_[static_cast<std::size_t>(s.photo)];
  const Image& premultiplied = premultiplied_[static_cast<std::size_t>(s.photo)];
  s.direction = p.direction;

  // Every draw, always in this order (a config change never shifts the later draws).
  AugmentRng rng(photo_stream_seed(options_.seed, index));
  for (float& c : s.background) c = static_cast<float>(rng.uniform01());
  s.scale = static_cast<float>(t.photo_scale_min + (t.photo_scale_max - t.photo_scale_min) * rng.uniform01());
  const double place_x = rng.uniform01(), place_y = rng.uniform01();
  const bool crop = rng.bernoulli(t.photo_crop_probability);
  const double crop_side = t.photo_crop_min + (1.0 - t.photo_crop_min) * rng.uniform01();
  const double crop_x = rng.uniform01(), crop_y = rng.uniform01();
  s.crop = crop ? static_cast<float>(crop_side) : 1.f;

  // Scale: the square frame is the painting's crop of the object (crop_scale x its longer side)
  // enlarged by 1 / scale; the object sits at a uniform position inside it, never cut.
  const double bw = p.box_x1 - p.box_x0, bh = p.box_y1 - p.box_y0;
  const double frame = std::max(bw, bh) * config_.crop.crop_scale / s.scale;
  const double fx = p.box_x0 - place_x * (frame - bw), fy = p.box_y0 - place_y * (frame - bh);
  // Crop: a random square part of the frame, zoomed to the full image (may cut the object).
  const double side = s.crop * frame;
  const double wx = fx + crop_x * (frame - side), wy = fy + crop_y * (frame - side);
  const double to_file = double(p.source_width) / p.rgb.width;
  s.window = {static_cast<float>(wx * to_file), static_cast<float>(wy * to_file), static_cast<float>(side * to_file)};

  // Paste on the background: n x n supersamples per pixel (n = photo pixels per output pixel)
  // so a reduction does not alias; outside the photo is background.
  const int size = t.dataset_image_size;
  const double step = side / size;
  const int n = std::clamp(static_cast<int>(std::ceil(step)), 1, 8);
  s.image = Image(size, size, 3);
  float rgb[3], m[1];
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      double acc[3] = {0, 0, 0};
      for (int sy = 0; sy < n; ++sy)
        for (int sx = 0; sx < n; ++sx) {
          const double px = wx + (x + (sx + 0.5) / n) * step, py = wy + (y + (sy + 0.5) / n) * step;
          // Premultiplied colour, so the photo's own surround never bleeds into the edge.
          float a = 0;
          if (bilinear(p.matte, px, py, m) && bilinear(premultiplied, px, py, rgb)) a = std::clamp(m[0], 0.f, 1.f);
          for (int c = 0; c < 3; ++c) acc[c] += (a > 0 ? rgb[c] : 0.f) + (1 - a) * s.background[c];
        }
      for (int c = 0; c < 3; ++c) s.image.at(x, y, c) = static_cast<float>(acc[c] / (n * n));
    }
  return s;
}

PhotoSample PhotoDataset::sample(std::int64_t index) const {
  PhotoSample s = composite(index);
  if (!depth_) fail("photo data set: no depth estimator");
  s.depth = depth_(s.image, latent_size_);
  if (s.depth.width != latent_size_ || s.depth.height != latent_size_ || s.depth.channels != 1)
    fail("photo data set: the depth estimator returned " + std::to_string(s.depth.width) + "x" +
         std::to_string(s.depth.height) + "x" + std::to_string(s.depth.channels) + ", not " +
         std::to_string(latent_size_) + "x" + std::to_string(latent_size_) + "x1");
  return s;
}

}  // namespace texture
