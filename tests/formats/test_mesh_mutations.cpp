// Robustness: every reader, fed a few hundred random corruptions (byte changes, truncations, inserted
// bytes) of a small valid file, either reads it or throws dh::Error — never crashes, hangs or throws
// anything else. Run under ASan + UBSan this is also a memory-safety check of the readers.
#include <doctest/doctest.h>

#include <functional>
#include <random>

#include "common/atomic_file.h"
#include "formats/dense_model_io.h"
#include "formats/mesh_io.h"
#include "test_mesh_util.h"

using dh::test::mesh_test_dir;
using dh::test::write_bytes;

namespace {

dh::Mesh small_mesh() {
  dh::Mesh mesh;
  mesh.positions.resize(5, 3);
  mesh.positions << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0.5f, 0.5f, 1;
  mesh.triangles.resize(4, 3);
  mesh.triangles << 0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4;
  mesh.normals = dh::RowMatrixX3f::Zero(5, 3);
  mesh.normals.col(2).setOnes();
  mesh.uvs = mesh.positions.leftCols(2);
  mesh.texture.width = 2;
  mesh.texture.height = 2;
  mesh.texture.channels = 3;
  mesh.texture.pixels.assign(12, 100);
  mesh.texture_name = "t.png";
  return mesh;
}

// Reads `count` corrupted copies of `good` with `read`; returns how many were refused.
int mutate_and_read(const std::filesystem::path& path, const std::string& good, int count, unsigned seed,
                    const std::function<void(const std::filesystem::path&)>& read) {
  std::mt19937 rng(seed);
  int refused = 0;
  for (int i = 0; i < count; ++i) {
    std::string bytes = good;
    const int kind = static_cast<int>(rng() % 4);
    if (kind == 0) {  // truncate
      bytes.resize(rng() % bytes.size());
    } else if (kind == 1) {  // change a few bytes
      for (int k = 0, n = 1 + static_cast<int>(rng() % 4); k < n; ++k)
        bytes[rng() % bytes.size()] = char(rng());
    } else if (kind == 2) {  // set a byte to a boundary value
      const char values[] = {'\0', '\xff', '\x7f', '\x80', '9', '-', '\n', ' '};
      bytes[rng() % bytes.size()] = values[rng() % sizeof values];
    } else {  // insert or delete a byte
      const std::size_t at = rng() % bytes.size();
      if (rng() % 2)
        bytes.insert(bytes.begin() + static_cast<std::ptrdiff_t>(at), char(rng()));
      else
        bytes.erase(at, 1);
    }
    write_bytes(path, bytes);
    try {
      read(path);
    } catch (const dh::Error&) {
      ++refused;
    }
  }
  return refused;
}

}  // namespace

TEST_CASE("Mesh readers refuse corrupted files with dh::Error and never crash") {
  const auto dir = mesh_test_dir("mutations");
  const dh::Mesh mesh = small_mesh();
  dh::write_ply(dir / "good_bin.ply", mesh);
  dh::write_ply(dir / "good_text.ply", mesh, {.binary = false});
  write_bytes(dir / "good.obj",
              "mtllib none.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n"
              "f 1/1/1 2/2/1 3/3/1 4/1/1\nf 1/1 3/3 4/2\n");
  dh::DenseModel model;
  model.mean = mesh;
  model.position_modes = Eigen::MatrixXf::Ones(15, 2);
  model.sigma = Eigen::Vector2d(1, 2);
  model.explained_variance = Eigen::Vector2d(0.5, 0.25);
  model.visemes = {{"a", Eigen::Vector2d(1, 0)}};
  dh::write_dense_model_glb(dir / "good.glb", model);

  const auto mesh_reader = [](const std::filesystem::path& p) { dh::read_mesh(p); };
  const auto model_reader = [](const std::filesystem::path& p) { dh::read_dense_model_glb(p); };
  struct Case {
    std::string good;
    std::string mutated;
    std::function<void(const std::filesystem::path&)> read;
  };
  const Case cases[] = {{"good_bin.ply", "m_bin.ply", mesh_reader},
                        {"good_text.ply", "m_text.ply", mesh_reader},
                        {"good.obj", "m.obj", mesh_reader},
                        {"good.glb", "m.glb", mesh_reader},
                        {"good.glb", "m2.glb", model_reader}};
  unsigned seed = 1;
  for (const Case& c : cases) {
    CAPTURE(c.mutated);
    const std::string good = dh::read_file_bytes(dir / c.good);
    c.read(dir / c.good);  // the unmutated file reads
    const int refused = mutate_and_read(dir / c.mutated, good, 250, seed++, c.read);
    MESSAGE(c.mutated << ": " << refused << " of 250 corrupted copies refused, the rest read");
    CHECK(refused > 50);  // most corruptions are caught (the rest change values, not structure)
  }
}
