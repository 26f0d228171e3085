// PNG/JPEG read and PNG write through stb (the implementation is Debian's libstb, linked as PkgConfig::stb).
#include <stb_image.h>
#include <stb_image_write.h>

#include <algorithm>
#include <cctype>
#include <climits>
#include <cstring>
#include <string>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/huge_pages.h"
#include "formats/mesh_io.h"

namespace dh {

namespace {

// Largest decoded image we accept: 256 MB (8192² RGBA). A header asking for more is refused before stb
// allocates: a 1 KB PNG can claim 16000² pixels.
constexpr std::size_t kMaxImageBytes = std::size_t(1) << 28;

void check_image(const Image& image, const std::string& name) {
  if (image.width <= 0 || image.height <= 0 || image.channels < 1 || image.channels > 4)
    throw Error(name + ": cannot encode image: size " + std::to_string(image.width) + "x" +
                std::to_string(image.height) + "x" + std::to_string(image.channels) +
                ", expected width, height > 0 and 1..4 channels");
  const std::size_t expected =
      std::size_t(image.width) * std::size_t(image.height) * std::size_t(image.channels);
  if (image.pixels.size() != expected)
    throw Error(name + ": cannot encode image: " + std::to_string(image.pixels.size()) +
                " pixel bytes, expected width*height*channels = " + std::to_string(expected));
}

void append_bytes(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(context);
  const auto* bytes = static_cast<const std::uint8_t*>(data);
  out->insert(out->end(), bytes, bytes + size);
}

// stb_image 2.27 (Debian 12's) builds a JPEG Huffman table without checking that its 16 code counts add up to
// at most 256, the size of its tables, and writes past them when they do not (found by tests/fuzz; stb_image
// 2.28 checks). So the DHT segments are checked here before stb sees the bytes, walking the markers as stb
// does: bytes between segments skipped one by one, 0xFF fill bytes, the entropy-coded data after SOS
// skipped up to the next marker (0xFF followed by neither 0x00 nor a restart marker), each DHT segment's
// tables read while its length lasts (a count past the end of the file reads as 0, as stb's do). A file is
// a JPEG to stb when it starts with SOI after any number of 0xFF fill bytes.
void check_jpeg_huffman_tables(std::span<const std::uint8_t> bytes, const std::string& name) {
  const std::size_t size = bytes.size();
  auto at = [&](std::size_t i) -> unsigned { return i < size ? bytes[i] : 0u; };
  std::size_t p = 0;
  while (p < size && bytes[p] == 0xFF) ++p;
  if (p == 0 || p >= size || bytes[p] != 0xD8) return;  // not a JPEG
  ++p;  // after SOI
  while (p < size) {
    if (bytes[p] != 0xFF) {
      ++p;
      continue;
    }
    while (p < size && bytes[p] == 0xFF) ++p;
    if (p >= size) break;
    const unsigned marker = bytes[p++];
    if (marker == 0x00 || marker == 0x01 || marker == 0xD8 || marker == 0xD9 || (marker >= 0xD0 && marker <= 0xD7))
      continue;  // no length field
    const std::size_t length = at(p) << 8 | at(p + 1);
    if (marker == 0xC4) {
      long remaining = static_cast<long>(length) - 2;
      std::size_t q = p + 2;
      while (remaining > 0) {
        unsigned codes = 0;
        for (std::size_t i = 1; i <= 16; ++i) codes += at(q + i);
        if (codes > 256)
          throw file_error(name, "byte " + std::to_string(q) + " (JPEG Huffman table, DHT segment)",
                           "the table declares " + std::to_string(codes) + " codes, expected at most 256");
        q += 17 + codes;
        remaining -= 17 + static_cast<long>(codes);
      }
    }
    p += length;
    if (marker == 0xDA)  // start of scan: entropy-coded data up to the next marker
      while (p + 1 < size && !(bytes[p] == 0xFF && bytes[p + 1] != 0x00 && (bytes[p + 1] < 0xD0 || bytes[p + 1] > 0xD7)))
        ++p;
  }
}

// stb_image reserves a PNG chunk's declared length before reading it (IDAT: realloc to the sum of the
// lengths so far), so 171 bytes declaring a 1.5 GB IDAT made it allocate 1.5 GB (found by tests/fuzz). The
// chunk lengths are checked against the file first, up to IEND.
void check_png_chunks(std::span<const std::uint8_t> bytes, const std::string& name) {
  std::size_t p = 8;  // after the signature
  while (p + 8 <= bytes.size()) {
    const std::size_t length = std::size_t(bytes[p]) << 24 | std::size_t(bytes[p + 1]) << 16 |
                               std::size_t(bytes[p + 2]) << 8 | std::size_t(bytes[p + 3]);
    std::string type;
    for (std::size_t i = p + 4; i < p + 8; ++i)
      type += std::isprint(bytes[i]) ? static_cast<char>(bytes[i]) : '?';
    if (length > bytes.size() - p - 8)
      throw file_error(name, "byte " + std::to_string(p) + " (PNG chunk '" + type + "')",
                       "the chunk declares " + std::to_string(length) + " bytes of data, but the file ends " +
                           std::to_string(bytes.size() - p - 8) + " bytes further");
    if (type == "IEND") return;
    p += 12 + length;  // length, type, data, CRC
  }
}

}  // namespace

Image decode_image(std::span<const std::uint8_t> bytes, const std::string& name) {
  if (bytes.size() > std::size_t(INT_MAX))
    throw file_error(name, "", "image of " + std::to_string(bytes.size()) + " bytes is too large");
  const int len = static_cast<int>(bytes.size());
  // Only PNG and JPEG reach stb: it would decode BMP, GIF, PSD, TGA, HDR, PIC and PNM too, parsers no
  // texture of ours needs and that the checks here do not cover.
  static constexpr std::uint8_t kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  const bool png = bytes.size() >= 8 && std::equal(kPngSignature, kPngSignature + 8, bytes.begin());
  const bool jpeg = bytes.size() >= 2 && bytes[0] == 0xFF;  // SOI after 0xFF fill bytes, as stb finds it
  if (!png && !jpeg)
    throw file_error(name, "byte 0", "not a readable PNG or JPEG image (no PNG signature or JPEG SOI marker)");
  if (png) check_png_chunks(bytes, name);
  if (jpeg) check_jpeg_huffman_tables(bytes, name);
  int w = 0, h = 0, c = 0;
  if (!stbi_info_from_memory(bytes.data(), len, &w, &h, &c))
    throw file_error(name, "byte 0",
                     std::string("not a readable PNG or JPEG image (") + stbi_failure_reason() + ")");
  if (w <= 0 || h <= 0 || c < 1 || c > 4 || std::size_t(w) * std::size_t(h) * std::size_t(c) > kMaxImageBytes)
    throw file_error(name, "image header",
                     "size " + std::to_string(w) + "x" + std::to_string(h) + "x" + std::to_string(c) +
                         " is out of range (at most " + std::to_string(kMaxImageBytes) + " bytes decoded)");
  unsigned char* data = stbi_load_from_memory(bytes.data(), len, &w, &h, &c, 0);
  if (!data)
    throw file_error(name, "image data", std::string("cannot decode image (") + stbi_failure_reason() + ")");
  Image image;
  image.width = w;
  image.height = h;
  image.channels = c;
  const std::size_t size = std::size_t(w) * std::size_t(h) * std::size_t(c);
  image.pixels.reserve(size);
  advise_huge_pages(image.pixels.data(), size);  // a 1024² texture: 3 MB of fresh pages to fill
  image.pixels.assign(data, data + size);
  stbi_image_free(data);
  return image;
}

Image read_image(const std::filesystem::path& path) {
  const std::string bytes = read_file_bytes(path);
  return decode_image(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()),
                      path.string());
}

std::vector<std::uint8_t> encode_png(const Image& image) {
  check_image(image, "PNG");
  std::vector<std::uint8_t> out;
  if (!stbi_write_png_to_func(append_bytes, &out, image.width, image.height, image.channels,
                              image.pixels.data(), image.width * image.channels))
    throw Error("cannot encode PNG image");
  return out;
}

void write_png(const std::filesystem::path& path, const Image& image) {
  check_image(image, path.string());
  const std::vector<std::uint8_t> png = encode_png(image);
  write_file_atomic(path, std::as_bytes(std::span(png)));
}

}  // namespace dh
