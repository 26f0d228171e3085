// Images through stb: PNG write/read exact for 1-4 channels, the real JPEG colour map, and bad images.
#include <doctest/doctest.h>

#include <random>

#include "common/atomic_file.h"
#include "formats/mesh_io.h"
#include "test_mesh_util.h"

using dh::test::check_error;
using dh::test::mesh_test_dir;
using dh::test::write_bytes;

TEST_CASE("Images: PNG round trip is exact for 1 to 4 channels") {
  const auto dir = mesh_test_dir("image_png");
  std::mt19937 rng(9);
  for (int channels = 1; channels <= 4; ++channels) {
    CAPTURE(channels);
    dh::Image image;
    image.width = 13;
    image.height = 7;
    image.channels = channels;
    for (int i = 0; i < 13 * 7 * channels; ++i) image.pixels.push_back(static_cast<std::uint8_t>(rng()));
    std::string name = std::to_string(channels);
    name += "_channels.png";  // (not "c" + to_string(): GCC 12 warns falsely, -Wrestrict)
    const auto path = dir / name;
    dh::write_png(path, image);
    const dh::Image back = dh::read_image(path);
    CHECK(back.width == 13);
    CHECK(back.height == 7);
    CHECK(back.channels == channels);
    CHECK(back.pixels == image.pixels);
    const std::vector<std::uint8_t> png = dh::encode_png(image);
    CHECK(dh::decode_image(png, "memory").pixels == image.pixels);
  }
}

TEST_CASE("Images: the Lee Perry-Smith JPEG colour map reads") {
  const std::filesystem::path path =
      std::filesystem::path(DENSEHEAD_TEST_DATA_DIR) / "leeperrysmith/Map-COL.jpg";
  REQUIRE_MESSAGE(std::filesystem::exists(path), "test data missing: " << path);
  const dh::Image image = dh::read_image(path);
  CHECK(image.width == 1024);
  CHECK(image.height == 1024);
  CHECK(image.channels == 3);
  REQUIRE(image.pixels.size() == 1024u * 1024u * 3u);
  // A photographic skin map: neither black nor saturated on average, red above blue.
  double r = 0, b = 0;
  for (std::size_t i = 0; i < image.pixels.size(); i += 3) {
    r += image.pixels[i];
    b += image.pixels[i + 2];
  }
  r /= 1024.0 * 1024.0;
  b /= 1024.0 * 1024.0;
  CHECK(r > 40);
  CHECK(r < 250);
  CHECK(r > b);
}

TEST_CASE("Images: bad files and bad images are refused") {
  const auto dir = mesh_test_dir("image_bad");
  dh::Image image;
  image.width = 4;
  image.height = 4;
  image.channels = 3;
  image.pixels.assign(48, 7);
  const std::vector<std::uint8_t> png = dh::encode_png(image);
  const std::string good(png.begin(), png.end());
  write_bytes(dir / "text.png", "hello");
  check_error([&] { dh::read_image(dir / "text.png"); },
              {"text.png", "byte 0", "not a readable PNG or JPEG"});
  write_bytes(dir / "truncated.png", good.substr(0, good.size() / 2));
  check_error([&] { dh::read_image(dir / "truncated.png"); }, {"truncated.png", "cannot decode"});
  // IHDR claiming 16000 × 16000 RGB pixels = 768 MB (stb does not check CRCs): refused before decoding.
  std::string huge = good;
  for (const std::size_t at : {std::size_t(16), std::size_t(20)}) {
    huge[at] = 0;
    huge[at + 1] = 0;
    huge[at + 2] = char(0x3e);
    huge[at + 3] = char(0x80);
  }
  write_bytes(dir / "huge.png", huge);
  check_error([&] { dh::read_image(dir / "huge.png"); },
              {"huge.png", "image header", "16000x16000x3", "out of range"});
  check_error([&] { dh::read_image(dir / "absent.png"); }, {"absent.png", "cannot open"});
  dh::Image inconsistent = image;
  inconsistent.pixels.pop_back();
  check_error([&] { dh::write_png(dir / "x.png", inconsistent); }, {"x.png", "47 pixel bytes", "48"});
  inconsistent = image;
  inconsistent.channels = 5;
  check_error([&] { dh::encode_png(inconsistent); }, {"1..4 channels"});
  CHECK_FALSE(std::filesystem::exists(dir / "x.png"));
}

// tests/fuzz (image target): a DHT segment whose 16 code counts add up to more than 256 made stb_image 2.27
// write past its Huffman tables (UBSan: index 257 out of bounds for 'stbi_uc[257]'), in stbi_info already.
TEST_CASE("Images: fuzz regression jpeg_huffman_table_over_256_codes: an error naming the table, no overflow") {
  const auto input = std::filesystem::path(DENSEHEAD_SOURCE_DIR) /
                     "tests/fuzz/regressions/image/jpeg_huffman_table_over_256_codes.jpg";
  check_error([&] { dh::read_image(input); },
              {"jpeg_huffman_table_over_256_codes.jpg", "at byte 151 (JPEG Huffman table, DHT segment)",
               "the table declares 324 codes, expected at most 256"});
}

// tests/fuzz (image target, -malloc_limit_mb): 171 bytes whose IDAT chunk declares 1 560 281 088 bytes made
// stb_image reserve that much before reading it.
TEST_CASE("Images: fuzz regression png_chunk_longer_than_file: an error naming the chunk, no 1.5 GB allocation") {
  const auto input =
      std::filesystem::path(DENSEHEAD_SOURCE_DIR) / "tests/fuzz/regressions/image/png_chunk_longer_than_file.png";
  check_error([&] { dh::read_image(input); },
              {"png_chunk_longer_than_file.png", "at byte 54 (PNG chunk 'IDAT')",
               "the chunk declares 1560281088 bytes of data, but the file ends 109 bytes further"});
}

// The same overflow, found again once the first was fixed: the file starts with a 0xFF fill byte before SOI,
// which stb skips (so it is a JPEG to stb) and the first check did not.
TEST_CASE("Images: fuzz regression jpeg_huffman_table_over_256_codes_after_fill_bytes: the same error") {
  const auto input = std::filesystem::path(DENSEHEAD_SOURCE_DIR) /
                     "tests/fuzz/regressions/image/jpeg_huffman_table_over_256_codes_after_fill_bytes.jpg";
  check_error([&] { dh::read_image(input); },
              {"jpeg_huffman_table_over_256_codes_after_fill_bytes.jpg",
               "at byte 133 (JPEG Huffman table, DHT segment)", "the table declares 930 codes, expected at most 256"});
}

// stb would decode this 1 × 1 BMP; only PNG and JPEG are handed to it (the formats the checks above cover).
TEST_CASE("Images: a BMP, which stb could decode, is refused: PNG and JPEG only") {
  const auto dir = mesh_test_dir("image_bmp");
  std::string bmp = "BM";
  auto u32 = [&](std::uint32_t v) { for (int i = 0; i < 4; ++i) bmp += char(v >> (8 * i) & 0xFF); };
  auto u16 = [&](std::uint16_t v) { bmp += char(v & 0xFF); bmp += char(v >> 8); };
  u32(58); u32(0); u32(54);                        // file size, reserved, pixel data offset
  u32(40); u32(1); u32(1); u16(1); u16(24); u32(0);  // BITMAPINFOHEADER: 1 × 1, 24 bits, no compression
  u32(4); u32(2835); u32(2835); u32(0); u32(0);
  bmp += std::string("\x10\x20\x30\x00", 4);        // one pixel, row padded to 4 bytes
  write_bytes(dir / "pixel.bmp", bmp);
  check_error([&] { dh::read_image(dir / "pixel.bmp"); },
              {"pixel.bmp", "at byte 0", "no PNG signature or JPEG SOI marker"});
}
