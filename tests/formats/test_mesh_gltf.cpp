// glTF/GLB mesh reading: the real Lee Perry-Smith scan, small files built here with known values in the
// accessor forms the spec allows (interleaved, normalized integers, no indices, embedded PNG), and bad files.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>

#include "formats/mesh_io.h"
#include "test_mesh_util.h"

using dh::test::check_error;
using dh::test::mesh_test_dir;
using dh::test::put;
using dh::test::write_bytes;
using nlohmann::json;

namespace {

// A .glb from a JSON document and a BIN chunk (both padded to 4 bytes as the spec requires).
std::string make_glb(const json& doc, std::string bin) {
  std::string text = doc.dump();
  while (text.size() % 4) text += ' ';
  while (bin.size() % 4) bin += '\0';
  std::string out = "glTF";
  put<std::uint32_t>(out, 2);
  put<std::uint32_t>(out,
                     static_cast<std::uint32_t>(12 + 8 + text.size() + (bin.empty() ? 0 : 8 + bin.size())));
  put<std::uint32_t>(out, static_cast<std::uint32_t>(text.size()));
  out += "JSON";
  out += text;
  if (!bin.empty()) {
    put<std::uint32_t>(out, static_cast<std::uint32_t>(bin.size()));
    out += std::string("BIN\0", 4);
    out += bin;
  }
  return out;
}

// Four vertices of a square (interleaved POSITION float3 + TEXCOORD_0 normalized ushort2, stride 16),
// NORMAL as normalized bytes, two triangles as ubyte indices, and an embedded 2×1 PNG base colour.
struct SmallGlb {
  json doc;
  std::string bin;
};

SmallGlb small_glb() {
  SmallGlb g;
  const float xyz[4][3] = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 1.5f}};
  const std::uint16_t uv[4][2] = {{0, 0}, {65535, 0}, {65535, 65535}, {0, 32768}};
  for (int v = 0; v < 4; ++v) {  // bytes 0..63: interleaved
    for (const float c : xyz[v]) put(g.bin, c);
    put(g.bin, uv[v][0]);
    put(g.bin, uv[v][1]);
  }
  for (int v = 0; v < 4; ++v) {  // bytes 64..79: normals (0, 0, 127) as bytes, padded to 4
    put<std::int8_t>(g.bin, 0);
    put<std::int8_t>(g.bin, -128);  // -128 clamps to -1
    put<std::int8_t>(g.bin, 127);
    put<std::int8_t>(g.bin, 0);
  }
  for (const std::uint8_t i : {0, 1, 2, 0, 2, 3}) put(g.bin, i);  // bytes 80..85
  g.bin += std::string(2, '\0');
  dh::Image image;
  image.width = 2;
  image.height = 1;
  image.channels = 3;
  image.pixels = {255, 0, 0, 0, 255, 0};
  const std::vector<std::uint8_t> png = dh::encode_png(image);
  const std::size_t png_at = g.bin.size();
  g.bin.append(reinterpret_cast<const char*>(png.data()), png.size());
  g.doc = json::parse(R"({
    "asset": {"version": "2.0"},
    "bufferViews": [
      {"buffer": 0, "byteOffset": 0, "byteLength": 64, "byteStride": 16},
      {"buffer": 0, "byteOffset": 64, "byteLength": 16, "byteStride": 4},
      {"buffer": 0, "byteOffset": 80, "byteLength": 6}],
    "accessors": [
      {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [10, 10, 1.5]},
      {"bufferView": 0, "byteOffset": 12, "componentType": 5123, "normalized": true, "count": 4, "type": "VEC2"},
      {"bufferView": 1, "componentType": 5120, "normalized": true, "count": 4, "type": "VEC3"},
      {"bufferView": 2, "componentType": 5121, "count": 6, "type": "SCALAR"}],
    "images": [{"bufferView": 3, "mimeType": "image/png"}],
    "textures": [{"source": 0}],
    "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1, "NORMAL": 2},
                                "indices": 3, "material": 0}]}],
    "nodes": [{"mesh": 0}],
    "scenes": [{"nodes": [0]}],
    "scene": 0})");
  g.doc["buffers"] = json::array({json{{"byteLength", g.bin.size()}}});
  g.doc["bufferViews"].push_back(json{{"buffer", 0}, {"byteOffset", png_at}, {"byteLength", png.size()}});
  return g;
}

}  // namespace

TEST_CASE("glTF: the Lee Perry-Smith scan reads with its counts, normals and UVs") {
  const std::filesystem::path path =
      std::filesystem::path(DENSEHEAD_TEST_DATA_DIR) / "leeperrysmith/LeePerrySmith.glb";
  REQUIRE_MESSAGE(std::filesystem::exists(path), "test data missing: " << path);
  const dh::Mesh mesh = dh::read_mesh(path);
  CHECK(mesh.vertex_count() == 9279);
  CHECK(mesh.triangle_count() == 17684);
  REQUIRE(mesh.normals.rows() == 9279);
  CHECK((mesh.normals.rowwise().norm().array() - 1.0f).abs().maxCoeff() < 1e-3f);
  CHECK(mesh.uvs.rows() == 9279);
  // The accessor's min/max (from the file) bound the positions exactly.
  CHECK(mesh.positions.col(0).maxCoeff() == doctest::Approx(4.276320934295654));
  CHECK(mesh.positions.col(2).minCoeff() == doctest::Approx(-2.5903775691986084));
  CHECK(mesh.triangles.maxCoeff() == 9278);
}

TEST_CASE("glTF: interleaved floats, normalized integers, byte indices and an embedded PNG") {
  const auto dir = mesh_test_dir("gltf_small");
  const SmallGlb g = small_glb();
  write_bytes(dir / "small.glb", make_glb(g.doc, g.bin));
  const dh::Mesh mesh = dh::read_gltf_mesh(dir / "small.glb");
  REQUIRE(mesh.vertex_count() == 4);
  CHECK(mesh.positions(3, 2) == 1.5f);
  CHECK(mesh.positions(2, 0) == 10.0f);
  REQUIRE(mesh.uvs.rows() == 4);
  CHECK(mesh.uvs(1, 0) == 1.0f);
  CHECK(mesh.uvs(3, 1) == doctest::Approx(32768.0 / 65535.0));
  REQUIRE(mesh.normals.rows() == 4);
  CHECK(mesh.normals(0, 1) == -1.0f);
  CHECK(mesh.normals(0, 2) == 1.0f);
  REQUIRE(mesh.triangle_count() == 2);
  CHECK(mesh.triangles.row(1) == Eigen::RowVector3i(0, 2, 3));
  CHECK(mesh.texture.width == 2);
  CHECK(mesh.texture.pixels == std::vector<std::uint8_t>{255, 0, 0, 0, 255, 0});

  // The same as .gltf text with the buffer as a data URI is the same mesh.
  json text = g.doc;
  static const char* b64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string encoded;
  for (std::size_t i = 0; i < g.bin.size(); i += 3) {
    const std::uint32_t n = (std::uint8_t(g.bin[i]) << 16) |
                            (i + 1 < g.bin.size() ? std::uint8_t(g.bin[i + 1]) << 8 : 0) |
                            (i + 2 < g.bin.size() ? std::uint8_t(g.bin[i + 2]) : 0);
    encoded += b64[(n >> 18) & 63];
    encoded += b64[(n >> 12) & 63];
    encoded += i + 1 < g.bin.size() ? b64[(n >> 6) & 63] : '=';
    encoded += i + 2 < g.bin.size() ? b64[n & 63] : '=';
  }
  text["buffers"][0]["uri"] = "data:application/octet-stream;base64," + encoded;
  write_bytes(dir / "small.gltf", text.dump(1));
  const dh::Mesh same = dh::read_mesh(dir / "small.gltf");
  CHECK(same.positions == mesh.positions);
  CHECK(same.triangles == mesh.triangles);
  CHECK(same.texture.pixels == mesh.texture.pixels);

  // .gltf with an external .bin buffer and an external PNG, both beside it.
  json external = g.doc;
  external["buffers"][0]["uri"] = "small data.bin";  // percent-decoding is tinygltf's: use a plain space
  write_bytes(dir / "small data.bin", g.bin);
  const std::size_t png_at = external["bufferViews"][3]["byteOffset"];
  const std::size_t png_size = external["bufferViews"][3]["byteLength"];
  write_bytes(dir / "albedo.png", g.bin.substr(png_at, png_size));
  external["images"][0] = {{"uri", "albedo.png"}};
  write_bytes(dir / "external.gltf", external.dump(1));
  const dh::Mesh outside = dh::read_gltf_mesh(dir / "external.gltf");
  CHECK(outside.positions == mesh.positions);
  CHECK(outside.texture.pixels == mesh.texture.pixels);
  CHECK(outside.texture_name == "albedo.png");
  std::filesystem::remove(dir / "albedo.png");
  check_error([&] { dh::read_gltf_mesh(dir / "external.gltf"); }, {"external.gltf", "albedo.png"});

  // No indices: vertices 0,1,2 / 3,… taken in order (here 3 of the 4 would not divide; use 3 vertices).
  json no_indices = g.doc;
  no_indices["meshes"][0]["primitives"][0].erase("indices");
  no_indices["accessors"][0]["count"] = 3;
  no_indices["accessors"][1]["count"] = 3;
  no_indices["accessors"][2]["count"] = 3;
  write_bytes(dir / "no_indices.glb", make_glb(no_indices, g.bin));
  const dh::Mesh plain = dh::read_gltf_mesh(dir / "no_indices.glb");
  REQUIRE(plain.triangle_count() == 1);
  CHECK(plain.triangles.row(0) == Eigen::RowVector3i(0, 1, 2));
}

TEST_CASE("glTF: bad input is refused with the file, the place and what was expected") {
  const auto dir = mesh_test_dir("gltf_bad");
  const SmallGlb g = small_glb();
  const std::string good = make_glb(g.doc, g.bin);
  const auto bad = [&](const std::string& name, const std::string& bytes,
                       std::initializer_list<std::string_view> parts) {
    CAPTURE(name);
    write_bytes(dir / name, bytes);
    check_error([&] { dh::read_gltf_mesh(dir / name); }, parts);
  };
  const auto bad_doc = [&](const std::string& name, const json& doc,
                           std::initializer_list<std::string_view> parts) {
    bad(name, make_glb(doc, g.bin), parts);
  };
  bad("magic.glb", "gLTF" + good.substr(4), {"magic.glb", "byte 0", "magic"});
  bad("short.glb", good.substr(0, 7), {"short.glb", "too short"});
  bad("truncated.glb", good.substr(0, good.size() - 9), {"truncated.glb", "byte 8", "truncated"});
  {
    std::string version = good;
    version[4] = 1;
    bad("version.glb", version, {"byte 4", "version 1"});
  }
  {
    std::string chunk = good;
    const std::uint32_t huge = 0x7ffffff0;
    std::memcpy(&chunk[12], &huge, 4);
    bad("chunk.glb", chunk, {"byte 12", "past the end"});
  }
  {
    std::string broken = make_glb(json::parse(R"({"asset":{"version":"2.0"}})"), "");
    broken[20] = '[';  // the JSON's opening brace
    bad("json.glb", broken, {"json.glb", "cannot parse glTF"});
  }
  {
    json doc = g.doc;
    doc.erase("meshes");
    doc["nodes"][0].erase("mesh");
    bad_doc("no_mesh.glb", doc, {"no mesh"});
  }
  {
    json doc = g.doc;
    doc["accessors"][0]["count"] = 5;  // 5 × stride 16 does not fit the 64-byte view
    bad_doc("count.glb", doc, {"POSITION", "accessor 0", "5 elements", "do not fit"});
  }
  {
    json doc = g.doc;
    doc["accessors"][2]["count"] = 3;
    bad_doc("normal_count.glb", doc, {"NORMAL", "3 elements, expected 4"});
  }
  {
    json doc = g.doc;
    doc["bufferViews"][2]["byteLength"] = 6000;
    bad_doc("view.glb", doc, {"indices", "outside its buffer"});
  }
  {
    std::string bin = g.bin;
    bin[83] = 9;  // index 3 of the triangles -> 9
    bad("index.glb", make_glb(g.doc, bin), {"index.glb", "indices", "= 9", "0..3"});
  }
  {
    std::string bin = g.bin;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(&bin[16 + 4], &nan, 4);  // vertex 1, y
    bad("nan.glb", make_glb(g.doc, bin), {"nan.glb", "POSITION", "element 1", "finite"});
  }
  {
    json doc = g.doc;
    doc["accessors"][0]["type"] = "VEC2";
    bad_doc("type.glb", doc, {"POSITION", "2 components", "expected 3"});
  }
  {
    json doc = g.doc;
    doc["meshes"][0]["primitives"][0]["mode"] = 1;
    bad_doc("mode.glb", doc, {"mode 1", "TRIANGLES"});
  }
  {
    json doc = g.doc;
    doc["meshes"][0]["primitives"][0]["indices"] = 42;
    bad_doc("missing_accessor.glb", doc, {"missing_accessor.glb"});
  }
  {
    std::string bin = g.bin;
    bin[g.bin.size() - 20] ^= 0x5a;  // damage the PNG's data
    bin[90] = 'X';                   // and its signature
    bad("png.glb", make_glb(g.doc, bin), {"png.glb", "image 0"});
  }
}
