// OBJ reading: the real ICT face (counts and order against an independent count of the file's lines), a
// small file whose every value is known, and one bad file per way an OBJ can be wrong.
#include <doctest/doctest.h>

#include <fstream>
#include <sstream>

#include "formats/mesh_io.h"
#include "test_mesh_util.h"

using dh::test::check_error;
using dh::test::mesh_test_dir;
using dh::test::write_bytes;

TEST_CASE("OBJ: the ICT face keeps the file's vertex count and order, quads split") {
  const std::filesystem::path path =
      std::filesystem::path(DENSEHEAD_TEST_DATA_DIR) / "ict-face/generic_neutral_mesh.obj";
  REQUIRE_MESSAGE(std::filesystem::exists(path), "test data missing: " << path);
  // Independent count: v lines, vt lines and triangles = Σ (corners − 2) over f lines.
  std::ifstream in(path);
  std::string line;
  long long v = 0, vt = 0, triangles = 0;
  std::vector<float> first, last(3);
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string key;
    s >> key;
    if (key == "v") {
      float x, y, z;
      s >> x >> y >> z;
      if (v == 0) first = {x, y, z};
      last = {x, y, z};
      ++v;
    } else if (key == "vt") {
      ++vt;
    } else if (key == "f") {
      int corners = 0;
      std::string t;
      while (s >> t) ++corners;
      triangles += corners - 2;
    }
  }
  const dh::Mesh mesh = dh::read_obj(path);
  CHECK(v == 9409);
  CHECK(mesh.vertex_count() == v);
  CHECK(mesh.triangle_count() == triangles);
  CHECK(mesh.positions(0, 0) == first[0]);
  CHECK(mesh.positions(0, 1) == first[1]);
  CHECK(mesh.positions(0, 2) == first[2]);
  CHECK(mesh.positions(v - 1, 0) == last[0]);
  CHECK(mesh.positions(v - 1, 1) == last[1]);
  CHECK(mesh.positions(v - 1, 2) == last[2]);
  CHECK(vt == 9547);
  CHECK(mesh.corner_uvs.rows() == 3 * triangles);
  CHECK(mesh.uvs.rows() == v);
  CHECK(mesh.uvs.minCoeff() >= 0.0f);
  CHECK(mesh.uvs.maxCoeff() <= 1.0f);
  CHECK(mesh.triangles.minCoeff() >= 0);
  CHECK(mesh.triangles.maxCoeff() < v);
  CHECK(mesh.texture.empty());
}

TEST_CASE("OBJ: quad fan, negative indices, per-corner UVs flipped, normals, map_Kd texture") {
  const auto dir = mesh_test_dir("obj_small");
  dh::Image texture;
  texture.width = 3;
  texture.height = 2;
  texture.channels = 3;
  for (int i = 0; i < 18; ++i) texture.pixels.push_back(static_cast<std::uint8_t>(i * 13));
  dh::write_png(dir / "skin.png", texture);
  write_bytes(dir / "m.mtl", "newmtl skin\nKd 1 1 1\nmap_Kd skin.png\n");
  write_bytes(dir / "m.obj",
              "# a quad and a triangle\nmtllib m.mtl\n"
              "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0.5\n"
              "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.25 0.75\n"
              "vn 0 0 1\nvn 0 1 0\n"
              "usemtl skin\n"
              "f 1/1/1 2/2/1 3/3/1 4/4/1\n"
              "f -4/-4/-1 -1/-1/-1 -3/5/2\n");
  const dh::Mesh mesh = dh::read_obj(dir / "m.obj");
  REQUIRE(mesh.vertex_count() == 5);
  REQUIRE(mesh.triangle_count() == 3);
  CHECK(mesh.positions(4, 0) == 2.0f);
  CHECK(mesh.positions(4, 2) == 0.5f);
  // Fan of the quad: (0,1,2), (0,2,3); then the triangle 2,5,3 (1-based, from negative indices).
  const int expected[3][3] = {{0, 1, 2}, {0, 2, 3}, {1, 4, 2}};
  for (int f = 0; f < 3; ++f)
    for (int c = 0; c < 3; ++c) CHECK(mesh.triangles(f, c) == expected[f][c]);
  // Corner UVs with v flipped to top-down.
  REQUIRE(mesh.corner_uvs.rows() == 9);
  CHECK(mesh.corner_uvs(2, 0) == 1.0f);  // vt 3 = (1, 1) -> (1, 0)
  CHECK(mesh.corner_uvs(2, 1) == 0.0f);
  CHECK(mesh.corner_uvs(8, 0) == 0.25f);  // vt 5 = (0.25, 0.75) -> (0.25, 0.25)
  CHECK(mesh.corner_uvs(8, 1) == 0.25f);
  // Per-vertex UV = the first corner's: vertex 2 first appears with vt 3 in the quad.
  REQUIRE(mesh.uvs.rows() == 5);
  CHECK(mesh.uvs(2, 0) == 1.0f);
  CHECK(mesh.uvs(2, 1) == 0.0f);
  CHECK(mesh.uvs(1, 0) == 1.0f);  // vertex 2 first appears with vt 2 = (1, 0) -> (1, 1)
  CHECK(mesh.uvs(1, 1) == 1.0f);
  CHECK(mesh.uvs(4, 0) == 0.25f);  // vertex 5 (-1) first appears with vt -1 = 5 = (0.25, 0.75)
  CHECK(mesh.uvs(4, 1) == 0.25f);
  REQUIRE(mesh.normals.rows() == 5);
  CHECK(mesh.normals(0, 2) == 1.0f);
  CHECK(mesh.normals(4, 1) == 1.0f);  // vn -1 = (0 1 0)
  CHECK(mesh.texture.width == 3);
  CHECK(mesh.texture.height == 2);
  CHECK(mesh.texture.pixels == texture.pixels);
  CHECK(mesh.texture_name == "skin.png");
  // read_mesh picks the reader by extension.
  CHECK(dh::read_mesh(dir / "m.obj").positions == mesh.positions);
}

TEST_CASE("OBJ: bad input is refused with the file, the line and what was expected") {
  const auto dir = mesh_test_dir("obj_bad");
  const std::string three = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  const auto bad = [&](const std::string& name, const std::string& text,
                       std::initializer_list<std::string_view> parts) {
    CAPTURE(name);
    write_bytes(dir / name, text);
    check_error([&] { dh::read_obj(dir / name); }, parts);
  };
  bad("index_out_of_range.obj", three + "f 1 2 4\n", {"index_out_of_range.obj", "line 4", "vertex index 4"});
  bad("index_zero.obj", three + "f 0 1 2\n", {"line 4", "out of range"});
  bad("negative_out_of_range.obj", three + "f -1 -2 -4\n", {"line 4", "-4"});
  bad("uv_out_of_range.obj", three + "vt 0 0\nf 1/1 2/2 3/1\n", {"line 5", "texture coordinate index 2"});
  bad("normal_out_of_range.obj", three + "f 1//1 2//1 3//1\n", {"line 4", "normal index 1"});
  bad("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", {"nan.obj", "line 2", "finite"});
  bad("inf.obj", "v 0 0 0\nv 1 0 0\nv 0 1 inf\nf 1 2 3\n", {"line 3", "finite"});
  bad("huge.obj", "v 0 0 0\nv 1e999 0 0\nv 0 1 0\nf 1 2 3\n", {"line 2", "finite"});
  bad("garbage.obj", "v 0 0 0\nv 1 zero 0\nv 0 1 0\nf 1 2 3\n", {"line 2", "'zero'"});
  bad("short_vertex.obj", "v 0 0 0\nv 1 0\n", {"line 2", "3 coordinates"});
  bad("truncated_face.obj", three + "f 1 2", {"line 4", "2 corners", "at least 3"});
  bad("truncated_vertex.obj", three + "f 1 2 3\nv 1.5", {"line 5", "3 coordinates"});
  bad("not_an_index.obj", three + "f 1 2 x\n", {"line 4", "'x'"});
  bad("empty.obj", "", {"empty.obj", "no vertices"});
  bad("no_faces.obj", three, {"no faces"});
  bad("binary.obj", std::string("glTF\x02\0\0\0\xff\xff", 10), {"binary.obj", "no vertices"});
  write_bytes(dir / "missing.mtl", "newmtl a\nmap_Kd nowhere.png\n");
  bad("missing_texture.obj", "mtllib missing.mtl\nusemtl a\n" + three + "f 1 2 3\n",
      {"nowhere.png", "does not exist"});
  check_error([&] { dh::read_obj(dir / "does_not_exist.obj"); }, {"does_not_exist.obj", "cannot open"});
  check_error([&] { dh::read_mesh(dir / "mesh.stl"); }, {"mesh.stl", "unknown mesh format"});
}
