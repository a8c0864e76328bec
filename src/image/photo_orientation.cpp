#include "image/photo_orientation.h"

#include <libexif/exif-data.h>

#include <memory>

#include "core/file_util.h"
#include "image/image_io.h"

namespace texture {

int exif_orientation(const unsigned char* bytes, std::size_t size) {
  // exif_data_new_from_data finds the APP1 "Exif" segment of a whole JPEG itself; for other
  // files (PNG) it finds none.
  std::unique_ptr<ExifData, decltype(&exif_data_unref)> data(
      exif_data_new_from_data(bytes, static_cast<unsigned int>(size)), &exif_data_unref);
  if (!data) return 1;
  ExifEntry* entry = exif_content_get_entry(data->ifd[EXIF_IFD_0], EXIF_TAG_ORIENTATION);
  if (!entry || entry->format != EXIF_FORMAT_SHORT || entry->components < 1 || entry->size < 2) return 1;
  const int value = exif_get_short(entry->data, exif_data_get_byte_order(data.get()));
  return value >= 1 && value <= 8 ? value : 1;
}

Image apply_exif_orientation(const Image& stored, int orientation) {
  if (orientation < 2 || orientation > 8) return stored;
  const int w = stored.width, h = stored.height;
  const bool swap = orientation >= 5;  // 5-8 turn by a quarter
  Image out(swap ? h : w, swap ? w : h, stored.channels);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      // The stored pixel shown at (x, y).
      int sx = x, sy = y;
      switch (orientation) {
        case 2:  // mirrored left-right
          sx = w - 1 - x;
          break;
        case 3:  // 180 degrees
          sx = w - 1 - x, sy = h - 1 - y;
          break;
        case 4:  // mirrored top-bottom
          sy = h - 1 - y;
          break;
        case 5:  // transposed
          sx = y, sy = x;
          break;
        case 6:  // 90 degrees clockwise
          sx = y, sy = h - 1 - x;
          break;
        case 7:  // transversed
          sx = w - 1 - y, sy = h - 1 - x;
          break;
        case 8:  // 90 degrees counter-clockwise
          sx = w - 1 - y, sy = x;
          break;
      }
      for (int c = 0; c < stored.channels; ++c) out.at(x, y, c) = stored.at(sx, sy, c);
    }
  return out;
}

Image load_photo(const std::string& path) {
  const auto bytes = read_file_bytes(path, 1ull << 30);
  const Image stored = decode_image(bytes.data(), bytes.size(), path);
  return apply_exif_orientation(stored, exif_orientation(bytes.data(), bytes.size()));
}

}  // namespace texture
