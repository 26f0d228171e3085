// PLY: write/read round trips (binary and ascii, texture beside), byte-level files in every encoding and
// property layout we claim to read, and one bad file per way a PLY can be wrong.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>

#include "common/atomic_file.h"
#include "formats/mesh_io.h"
#include "test_mesh_util.h"

using dh::test::check_error;
using dh::test::mesh_test_dir;
using dh::test::put;
using dh::test::write_bytes;

namespace {

dh::Mesh random_mesh(int vertices, int triangles, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coord(-100.0f, 100.0f), unit(0.0f, 1.0f);
  std::uniform_int_distribution<int> index(0, vertices - 1);
  dh::Mesh mesh;
  mesh.positions.resize(vertices, 3);
  mesh.normals.resize(vertices, 3);
  mesh.uvs.resize(vertices, 2);
  for (int v = 0; v < vertices; ++v) {
    mesh.positions.row(v) << coord(rng), coord(rng), coord(rng);
    const Eigen::Vector3f n(coord(rng), coord(rng), coord(rng) + 0.5f);
    mesh.normals.row(v) = n.normalized().transpose();
    mesh.uvs.row(v) << unit(rng), unit(rng);
  }
  mesh.triangles.resize(triangles, 3);
  for (int f = 0; f < triangles; ++f) mesh.triangles.row(f) << index(rng), index(rng), index(rng);
  mesh.texture.width = 4;
  mesh.texture.height = 3;
  mesh.texture.channels = 3;
  for (int i = 0; i < 36; ++i) mesh.texture.pixels.push_back(static_cast<std::uint8_t>(rng()));
  mesh.texture_name = "albedo.png";
  return mesh;
}

void check_same(const dh::Mesh& a, const dh::Mesh& b) {
  REQUIRE(a.vertex_count() == b.vertex_count());
  REQUIRE(a.triangle_count() == b.triangle_count());
  CHECK(a.positions == b.positions);  // floats written and read exactly
  CHECK(a.normals == b.normals);
  CHECK(a.triangles == b.triangles);
  REQUIRE(a.uvs.rows() == b.uvs.rows());
  // v is stored flipped (1 − v): one float rounding each way.
  CHECK((a.uvs - b.uvs).cwiseAbs().maxCoeff() <= 1e-6f);
}

// A 4-vertex PLY header with a quad; `vertex_props` and `face_props` are the property lines.
std::string header(const std::string& format, const std::string& vertex_props, const std::string& face_props,
                   int vertices = 4, int faces = 1, const std::string& extra = "") {
  return "ply\nformat " + format + " 1.0\ncomment made by a test\n" + extra + "element vertex " +
         std::to_string(vertices) + "\n" + vertex_props + "element face " + std::to_string(faces) + "\n" +
         face_props + "end_header\n";
}

}  // namespace

TEST_CASE("PLY: binary and ascii round trips keep positions, normals, UVs, triangles and the texture") {
  const auto dir = mesh_test_dir("ply_roundtrip");
  const dh::Mesh mesh = random_mesh(200, 350, 7);
  for (const bool binary : {true, false}) {
    CAPTURE(binary);
    const auto path = dir / (binary ? "bin.ply" : "text.ply");
    dh::write_ply(path, mesh, {.binary = binary});
    const dh::Mesh back = dh::read_ply(path);
    check_same(mesh, back);
    CHECK(back.texture_name == "albedo.png");
    CHECK(std::filesystem::exists(dir / "albedo.png"));
    CHECK(back.texture.width == 4);
    CHECK(back.texture.pixels == mesh.texture.pixels);
    const std::string text = dh::read_file_bytes(path);
    CHECK(text.find(binary ? "format binary_little_endian 1.0" : "format ascii 1.0") != std::string::npos);
    CHECK(text.find("comment TextureFile albedo.png\n") != std::string::npos);
  }
  // No leftover temporaries from the atomic writes.
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    CHECK(entry.path().string().find(".tmp-") == std::string::npos);
}

TEST_CASE("PLY: per-corner texcoords round trip, and a mesh without extras writes only positions") {
  const auto dir = mesh_test_dir("ply_corner");
  dh::Mesh mesh = random_mesh(30, 40, 3);
  mesh.corner_uvs = dh::RowMatrixX2f::Random(3 * 40, 2).cwiseAbs();
  mesh.uvs.resize(0, 2);
  mesh.texture = {};
  dh::write_ply(dir / "c.ply", mesh);
  const dh::Mesh back = dh::read_ply(dir / "c.ply");
  REQUIRE(back.corner_uvs.rows() == 120);
  CHECK((back.corner_uvs - mesh.corner_uvs).cwiseAbs().maxCoeff() <= 1e-6f);
  // Per-vertex UVs come from each vertex's first corner.
  for (int k = 0; k < 120; ++k) {
    const int v = back.triangles(k / 3, k % 3);
    int first = 0;
    while (back.triangles(first / 3, first % 3) != v) ++first;
    CHECK(back.uvs(v, 0) == back.corner_uvs(first, 0));
  }
  CHECK(back.texture.empty());
  dh::Mesh bare;
  bare.positions = mesh.positions;
  bare.triangles = mesh.triangles;
  dh::write_ply(dir / "bare.ply", bare, {.binary = false});
  const dh::Mesh bare_back = dh::read_ply(dir / "bare.ply");
  CHECK(bare_back.positions == bare.positions);
  CHECK(bare_back.normals.rows() == 0);
  CHECK(bare_back.uvs.rows() == 0);
}

TEST_CASE("PLY: binary big endian, double coordinates, s t UVs, uint/ushort lists, skipped elements") {
  const auto dir = mesh_test_dir("ply_big");
  const double xyz[4][3] = {{0.1, 0.2, 0.3}, {1e3, -2.5, 3.25}, {-7, 8, 9}, {1.0 / 3, 2.0 / 3, 1}};
  std::string bytes = header("binary_big_endian",
                             "property double x\nproperty double y\nproperty double z\nproperty uchar red\n"
                             "property list uchar int extra\nproperty float s\nproperty float t\n",
                             "property uchar flags\nproperty list uint ushort vertex_indices\n", 4, 1,
                             "element material 2\nproperty float shininess\n");
  // 'material' is declared before vertex (header() puts `extra` first), so its data comes first.
  put(bytes, 1.5f, true);
  put(bytes, 2.5f, true);
  for (int v = 0; v < 4; ++v) {
    for (int c = 0; c < 3; ++c) put(bytes, xyz[v][c], true);
    put<std::uint8_t>(bytes, 200);
    put<std::uint8_t>(bytes, 2);
    put<std::int32_t>(bytes, 77, true);
    put<std::int32_t>(bytes, 78, true);
    put(bytes, 0.25f * v, true);
    put(bytes, 0.125f * v, true);
  }
  put<std::uint8_t>(bytes, 9);
  put<std::uint32_t>(bytes, 4, true);
  for (const std::uint16_t i : {3, 2, 1, 0}) put(bytes, i, true);
  write_bytes(dir / "big.ply", bytes);
  const dh::Mesh mesh = dh::read_ply(dir / "big.ply");
  REQUIRE(mesh.vertex_count() == 4);
  for (int v = 0; v < 4; ++v)
    for (int c = 0; c < 3; ++c) CHECK(mesh.positions(v, c) == static_cast<float>(xyz[v][c]));
  REQUIRE(mesh.triangle_count() == 2);
  CHECK(mesh.triangles.row(0) == Eigen::RowVector3i(3, 2, 1));
  CHECK(mesh.triangles.row(1) == Eigen::RowVector3i(3, 1, 0));
  REQUIRE(mesh.uvs.rows() == 4);
  CHECK(mesh.uvs(2, 0) == 0.5f);
  CHECK(mesh.uvs(2, 1) == 0.75f);  // t = 0.25 flipped
  CHECK(mesh.normals.rows() == 0);
}

TEST_CASE("PLY: ascii with texture_u texture_v, vertex_index, MeshLab texcoord list and TextureFile") {
  const auto dir = mesh_test_dir("ply_ascii");
  dh::Image image;
  image.width = 2;
  image.height = 2;
  image.channels = 4;
  image.pixels = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};
  dh::write_png(dir / "tex.png", image);
  const std::string text =
      header("ascii",
             "property float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\n"
             "property float nz\nproperty float texture_u\nproperty float texture_v\n",
             "property list uchar int vertex_index\nproperty list uchar float texcoord\n", 4, 2,
             "comment TextureFile tex.png\n") +
      "0 0 0 0 0 1 0 0\n1 0 0 0 0 1 1 0\n1 1 0 0 0 1 1 1\n0 1 0 0 0 1 0 1\n"
      "3 0 1 2 6 0 0 1 0 1 1\n"
      "3 0 2 3 6 0.5 0.5 1 1 0 1\n";
  write_bytes(dir / "a.ply", text);
  const dh::Mesh mesh = dh::read_ply(dir / "a.ply");
  CHECK(mesh.vertex_count() == 4);
  CHECK(mesh.triangle_count() == 2);
  CHECK(mesh.normals.rows() == 4);
  CHECK(mesh.uvs(2, 1) == 0.0f);  // texture_v = 1 flipped
  REQUIRE(mesh.corner_uvs.rows() == 6);
  CHECK(mesh.corner_uvs(3, 0) == 0.5f);
  CHECK(mesh.corner_uvs(3, 1) == 0.5f);
  CHECK(mesh.corner_uvs(5, 1) == 0.0f);
  CHECK(mesh.texture.channels == 4);
  CHECK(mesh.texture.pixels == image.pixels);
  CHECK(dh::read_mesh(dir / "a.ply").triangles == mesh.triangles);
}

TEST_CASE("PLY: bad input is refused with the file, the place and what was expected") {
  const auto dir = mesh_test_dir("ply_bad");
  const auto bad = [&](const std::string& name, const std::string& bytes,
                       std::initializer_list<std::string_view> parts) {
    CAPTURE(name);
    write_bytes(dir / name, bytes);
    check_error([&] { dh::read_ply(dir / name); }, parts);
  };
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  const std::string list = "property list uchar int vertex_indices\n";
  std::string good = header("binary_little_endian", xyz, list, 3, 1);
  const std::size_t data_start = good.size();
  for (int i = 0; i < 9; ++i) put(good, float(i));
  put<std::uint8_t>(good, 3);
  for (const int i : {0, 1, 2}) put<std::int32_t>(good, i);
  write_bytes(dir / "good.ply", good);
  REQUIRE(dh::read_ply(dir / "good.ply").triangle_count() == 1);

  bad("magic.ply", "PLY\n" + good.substr(4), {"magic.ply", "byte 0", "'ply'"});
  bad("empty.ply", "", {"byte 0"});
  bad("no_end_header.ply", good.substr(0, 40), {"end_header"});
  bad("format.ply", header("binary_middle_endian", xyz, list, 3, 1), {"line 2", "unknown format"});
  bad("keyword.ply", "ply\nformat ascii 1.0\nelemnt vertex 3\nend_header\n",
      {"line 3", "unknown header keyword"});
  bad("type.ply", header("ascii", "property float3 x\n", list), {"line 5", "unknown property type"});
  bad("count.ply", "ply\nformat ascii 1.0\nelement vertex -3\nend_header\n", {"line 3", "non-negative"});
  // Truncated binary: the face's last index is cut off.
  bad("truncated.ply", good.substr(0, good.size() - 2), {"truncated.ply", "byte", "truncated"});
  // Truncated after the vertex block: the header's face count cannot be met.
  bad("truncated_faces.ply", good.substr(0, data_start + 36), {"header", "face", "follow the header"});
  // Absurd size: 4 billion vertices in a file of a few hundred bytes, refused before allocating.
  {
    std::string absurd = header("binary_little_endian", xyz, list, 1, 1);
    absurd.replace(absurd.find("vertex 1"), 8, "vertex 4000000000");
    absurd += std::string(64, '\0');
    bad("absurd.ply", absurd, {"absurd.ply", "header", "4000000000", "follow the header"});
  }
  // A list count the file cannot hold.
  {
    std::string huge = header("binary_little_endian", xyz, "property list uint int vertex_indices\n", 3, 1);
    for (int i = 0; i < 9; ++i) put(huge, float(i));
    put<std::uint32_t>(huge, 0x7fffffff);
    put<std::int32_t>(huge, 0);
    bad("huge_list.ply", huge, {"byte", "list count 2147483647"});
  }
  {
    std::string out_of_range = good;
    const int seven = 7;
    std::memcpy(&out_of_range[out_of_range.size() - 4], &seven, 4);
    bad("index.ply", out_of_range, {"index.ply", "byte", "vertex index 7", "0..2"});
  }
  {
    std::string nan = good;
    const float value = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(&nan[data_start + 4 * 4], &value, 4);
    bad("nan.ply", nan, {"nan.ply", "byte " + std::to_string(data_start + 12), "vertex 1", "'y'", "finite"});
    std::string inf = good;
    const float infinity = std::numeric_limits<float>::infinity();
    std::memcpy(&inf[data_start], &infinity, 4);
    bad("inf.ply", inf, {"vertex 0", "'x'", "finite"});
  }
  const std::string ascii_header = header("ascii", xyz, list, 3, 1);  // data starts at line 11
  bad("ascii_nan.ply", ascii_header + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", {"line 12", "vertex 1", "finite"});
  bad("ascii_word.ply", ascii_header + "0 0 0\n1 one 0\n0 1 0\n3 0 1 2\n",
      {"line 12", "'one'", "not a number"});
  bad("ascii_truncated.ply", ascii_header + "0 0 0\n1 0 0\n0 1 0\n3 0 1\n", {"line 14", "truncated"});
  bad("ascii_float_index.ply", ascii_header + "0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n",
      {"line 14", "not an integer"});
  bad("ascii_two_corners.ply", ascii_header + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n", {"line 14", "2 vertices"});
  bad("no_xyz.ply", header("ascii", "property float x\nproperty float y\n", list), {"no x, y and z"});
  bad("no_faces.ply", "ply\nformat ascii 1.0\nelement vertex 1\n" + xyz + "end_header\n0 0 0\n",
      {"no 'element face'"});
  bad("no_indices.ply", header("ascii", xyz, "property list uchar int corners\n"), {"vertex_indices"});
  bad("texcoord_count.ply",
      header("ascii", xyz, list + "property list uchar float texcoord\n", 3, 1) +
          "0 0 0\n1 0 0\n0 1 0\n3 0 1 2 4 0 0 1 0\n",
      {"line 15", "4 texcoord values", "6"});
  bad("missing_texture.ply",
      header("ascii", xyz, list, 3, 1, "comment TextureFile gone.png\n") + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
      {"gone.png", "does not exist"});
  // A texture that is not an image.
  write_bytes(dir / "junk.png", "not a png at all");
  bad("junk_texture.ply",
      header("ascii", xyz, list, 3, 1, "comment TextureFile junk.png\n") + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
      {"junk.png", "not a readable PNG or JPEG"});
}

TEST_CASE("PLY write: inconsistent meshes are refused and leave no file") {
  const auto dir = mesh_test_dir("ply_write_bad");
  dh::Mesh mesh = random_mesh(10, 5, 1);
  mesh.triangles(2, 1) = 10;
  check_error([&] { dh::write_ply(dir / "x.ply", mesh); }, {"x.ply", "triangle index"});
  mesh.triangles(2, 1) = 0;
  mesh.normals.conservativeResize(9, 3);
  check_error([&] { dh::write_ply(dir / "x.ply", mesh); }, {"x.ply", "9 normals"});
  CHECK(std::filesystem::is_empty(dir));
  check_error([&] { dh::write_ply(dir / "no_such_folder" / "x.ply", random_mesh(3, 1, 2)); },
              {"does not exist"});
}
