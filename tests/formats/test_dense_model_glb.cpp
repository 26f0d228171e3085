// model.glb: exact round trip of a random model (texture and sparse model included), NORMAL targets by
// finite difference on a known bend, clear errors on damaged files, and the independent checks: the
// Khronos glTF validator and three.js's GLTFLoader (node scripts in tests/node/).
#include <doctest/doctest.h>

#include <sys/wait.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

#include "common/atomic_file.h"
#include "common/external_tool.h"
#include "formats/dense_model_io.h"
#include "formats/mesh_io.h"
#include "synth/face_basis.h"
#include "test_mesh_util.h"

using dh::test::check_error;
using dh::test::mesh_test_dir;
using dh::test::put;
using dh::test::write_bytes;
using nlohmann::json;

namespace {

// A W × H grid in the z = 0 plane (1 mm spacing), two triangles per cell, counter-clockwise from +z.
dh::Mesh grid(int W, int H) {
  dh::Mesh mesh;
  mesh.positions.resize(W * H, 3);
  mesh.uvs.resize(W * H, 2);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      mesh.positions.row(y * W + x) << float(x), float(y), 0.0f;
      mesh.uvs.row(y * W + x) << float(x) / (W - 1), float(y) / (H - 1);
    }
  mesh.triangles.resize(2 * (W - 1) * (H - 1), 3);
  int f = 0;
  for (int y = 0; y + 1 < H; ++y)
    for (int x = 0; x + 1 < W; ++x) {
      const int a = y * W + x;
      mesh.triangles.row(f++) << a, a + 1, a + W + 1;
      mesh.triangles.row(f++) << a, a + W + 1, a + W;
    }
  return mesh;
}

dh::Image test_image(int w, int h, int channels, unsigned seed) {
  std::mt19937 rng(seed);
  dh::Image image;
  image.width = w;
  image.height = h;
  image.channels = channels;
  for (int i = 0; i < w * h * channels; ++i) image.pixels.push_back(static_cast<std::uint8_t>(rng()));
  return image;
}

dh::SparseModel random_sparse(int N, int q, std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 10.0);
  dh::SparseModel s;
  for (int i = 0; i < N; ++i)
    s.labels.push_back(std::string(i < 4 ? "HEAD" : "M") + std::to_string(i < 4 ? i + 1 : i));
  s.rate_hz = 120.0;
  s.mean = Eigen::VectorXd::NullaryExpr(3 * N, [&] { return g(rng); });
  s.modes = Eigen::MatrixXd::NullaryExpr(3 * N, q, [&] { return g(rng) / 3.0; });
  s.sigma = Eigen::VectorXd::NullaryExpr(q, [&] { return std::abs(g(rng)); });
  s.explained_variance = Eigen::VectorXd::NullaryExpr(q, [&] { return std::abs(g(rng)) / 100.0; });
  s.rigid_markers = {0, 1, 2, 3};
  s.rigid_reference = Eigen::MatrixX3d::NullaryExpr(4, 3, [&] { return g(rng); });
  s.always_observed = {0, 1, 2, 3, 5, 7};
  s.observation_rate = Eigen::VectorXd::NullaryExpr(N, [&] { return std::abs(g(rng)) / 30.0; });
  s.triangles.resize(3, 3);
  s.triangles << 4, 5, 6, 5, 6, 7, 6, 7, 8;
  return s;
}

dh::DenseModel random_model(unsigned seed, bool with_normal_modes = true) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  dh::DenseModel m;
  m.mean = grid(7, 5);
  const int V = m.mean.vertex_count();
  for (int v = 0; v < V; ++v) m.mean.positions(v, 2) = 2.0f * g(rng);
  m.mean.normals.resize(V, 3);
  for (int v = 0; v < V; ++v) {
    const Eigen::Vector3f n(0.3f * g(rng), 0.3f * g(rng), 1.0f);
    m.mean.normals.row(v) = n.normalized().transpose();
  }
  m.mean.texture = test_image(8, 4, 3, seed);
  m.mean.texture_name = "albedo.png";
  const int q = 3;
  m.position_modes = Eigen::MatrixXf::NullaryExpr(3 * V, q, [&] { return g(rng); });
  if (with_normal_modes)
    m.normal_modes = Eigen::MatrixXf::NullaryExpr(3 * V, q, [&] { return 0.1f * g(rng); });
  m.mode_names = {"jaw", "lips", "smile"};
  m.sigma = Eigen::Vector3d(3.25, 1.0 / 3.0, 0.1);
  m.explained_variance = Eigen::Vector3d(0.61, 0.2, 1e-17);
  m.visemes = {{"a", Eigen::Vector3d(1.5, -0.25, 1.0 / 7.0)}, {"u", Eigen::Vector3d(-2, 0, 3e-9)}};
  m.sparse = random_sparse(10, 4, rng);
  m.units = "mm";
  return m;
}

// Two head parts on a model (DenseModel::parts): a closed tetrahedron with vertex colours that moves with
// the modes (like the lower teeth), and a textured fan whose rim is three face vertices (like a hole patch).
void add_random_parts(dh::DenseModel& m, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  const int q = m.mode_count();
  dh::ModelPart teeth;
  teeth.name = "lower_teeth";
  teeth.mesh.positions = dh::RowMatrixX3f::NullaryExpr(4, 3, [&] { return g(rng); });
  teeth.mesh.triangles.resize(4, 3);
  teeth.mesh.triangles << 0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2;
  teeth.albedo = dh::RowMatrixX3f::NullaryExpr(4, 3, [&] { return std::abs(g(rng)) / 4; });
  teeth.position_modes = Eigen::MatrixXf::NullaryExpr(12, q, [&] { return g(rng); });
  teeth.normal_modes = Eigen::MatrixXf::NullaryExpr(12, q, [&] { return 0.1f * g(rng); });
  m.parts.push_back(teeth);
  dh::ModelPart patch;
  patch.name = "hole_patches";
  const int rim[3] = {8, 9, 16};
  patch.mesh.positions.resize(4, 3);
  patch.mesh.uvs.resize(4, 2);
  patch.position_modes.resize(12, q);
  for (int i = 0; i < 3; ++i) {
    patch.mesh.positions.row(i) = m.mean.positions.row(rim[i]);
    patch.mesh.uvs.row(i) = m.mean.uvs.row(rim[i]);
    patch.position_modes.middleRows(3 * i, 3) = m.position_modes.middleRows(3 * rim[i], 3);
    patch.face_vertex.push_back(rim[i]);
  }
  patch.mesh.positions.row(3) = patch.mesh.positions.topRows(3).colwise().mean();
  patch.mesh.uvs.row(3) = patch.mesh.uvs.topRows(3).colwise().mean();
  patch.position_modes.middleRows(9, 3) = Eigen::MatrixXf::NullaryExpr(3, q, [&] { return g(rng); });
  patch.face_vertex.push_back(-1);
  patch.mesh.triangles.resize(3, 3);
  patch.mesh.triangles << 1, 0, 3, 2, 1, 3, 0, 2, 3;
  patch.albedo = dh::RowMatrixX3f::Constant(4, 3, 0.5f);
  patch.normal_modes = Eigen::MatrixXf::Zero(12, q);
  m.parts.push_back(patch);
}

void check_same_parts(const dh::DenseModel& a, const dh::DenseModel& b) {
  REQUIRE(a.parts.size() == b.parts.size());
  for (std::size_t i = 0; i < a.parts.size(); ++i) {
    const dh::ModelPart& p = a.parts[i];
    const dh::ModelPart& r = b.parts[i];
    CAPTURE(p.name);
    CHECK(p.name == r.name);
    CHECK(p.mesh.positions == r.mesh.positions);
    CHECK(p.mesh.triangles == r.mesh.triangles);
    CHECK(p.mesh.uvs == r.mesh.uvs);
    CHECK(p.position_modes == r.position_modes);
    CHECK(p.normal_modes == r.normal_modes);
    CHECK(p.face_vertex == r.face_vertex);
    if (p.mesh.uvs.rows() == 0) CHECK(p.albedo == r.albedo);  // a textured part has no COLOR_0
    CHECK(r.mesh.texture.empty());
  }
}

void check_same(const dh::DenseModel& a, const dh::DenseModel& b) {
  check_same_parts(a, b);
  CHECK(a.mean.positions == b.mean.positions);
  CHECK(a.mean.normals == b.mean.normals);
  CHECK(a.mean.uvs == b.mean.uvs);
  CHECK(a.mean.triangles == b.mean.triangles);
  CHECK(a.mean.texture.width == b.mean.texture.width);
  CHECK(a.mean.texture.height == b.mean.texture.height);
  CHECK(a.mean.texture.channels == b.mean.texture.channels);
  CHECK(a.mean.texture.pixels == b.mean.texture.pixels);
  CHECK(a.mean.texture_name == b.mean.texture_name);
  CHECK(a.position_modes == b.position_modes);
  CHECK(a.normal_modes == b.normal_modes);
  CHECK(a.mode_names == b.mode_names);
  CHECK(a.sigma == b.sigma);
  CHECK(a.explained_variance == b.explained_variance);
  CHECK(a.units == b.units);
  REQUIRE(a.visemes.size() == b.visemes.size());
  for (std::size_t i = 0; i < a.visemes.size(); ++i) {
    CHECK(a.visemes[i].first == b.visemes[i].first);
    CHECK(a.visemes[i].second == b.visemes[i].second);
  }
  REQUIRE(a.sparse.has_value() == b.sparse.has_value());
  if (!a.sparse) return;
  const dh::SparseModel& s = *a.sparse;
  const dh::SparseModel& t = *b.sparse;
  CHECK(s.labels == t.labels);
  CHECK(s.rate_hz == t.rate_hz);
  CHECK(s.mean == t.mean);
  CHECK(s.modes == t.modes);
  CHECK(s.sigma == t.sigma);
  CHECK(s.explained_variance == t.explained_variance);
  CHECK(s.rigid_markers == t.rigid_markers);
  CHECK(s.rigid_reference == t.rigid_reference);
  CHECK(s.always_observed == t.always_observed);
  CHECK(s.observation_rate == t.observation_rate);
  CHECK(s.triangles == t.triangles);
}

// The JSON chunk of a .glb, and the file rebuilt around an edited JSON with the same BIN chunk.
json glb_json(const std::string& glb) {
  std::uint32_t length;
  std::memcpy(&length, glb.data() + 12, 4);
  return json::parse(glb.substr(20, length));
}
std::string with_json(const std::string& glb, const json& doc) {
  std::uint32_t length;
  std::memcpy(&length, glb.data() + 12, 4);
  const std::string bin = glb.substr(20 + length);
  std::string text = doc.dump();
  while (text.size() % 4) text += ' ';
  std::string out = "glTF";
  put<std::uint32_t>(out, 2);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(20 + text.size() + bin.size()));
  put<std::uint32_t>(out, static_cast<std::uint32_t>(text.size()));
  out += "JSON" + text + bin;
  return out;
}

}  // namespace

TEST_CASE("model.glb: a random model with texture and sparse model round-trips exactly") {
  const auto dir = mesh_test_dir("glb_roundtrip");
  const dh::DenseModel model = random_model(11);
  dh::write_dense_model_glb(dir / "model.glb", model);
  const dh::DenseModel back = dh::read_dense_model_glb(dir / "model.glb");
  check_same(model, back);

  // The file has what glTF readers look for: min/max on every POSITION accessor, targetNames, zero weights.
  const json doc = glb_json(dh::read_file_bytes(dir / "model.glb"));
  const json& primitive = doc["meshes"][0]["primitives"][0];
  REQUIRE(primitive["targets"].size() == 3);
  std::vector<int> positions = {primitive["attributes"]["POSITION"].get<int>()};
  for (const json& t : primitive["targets"]) positions.push_back(t["POSITION"].get<int>());
  for (const int a : positions) {
    CAPTURE(a);
    CHECK(doc["accessors"][a].contains("min"));
    CHECK(doc["accessors"][a].contains("max"));
  }
  // min/max are the data's exact extremes.
  CHECK(doc["accessors"][positions[0]]["max"][2].get<double>() ==
        double(model.mean.positions.col(2).maxCoeff()));
  CHECK(doc["meshes"][0]["extras"]["targetNames"] == json({"jaw", "lips", "smile"}));
  CHECK(doc["meshes"][0]["weights"] == json({0.0, 0.0, 0.0}));
  CHECK(doc["images"][0]["mimeType"] == "image/png");
  CHECK(doc["extras"]["visemes"][0]["label"] == "a");

  // Without a texture or sparse model: no image in the file, and they read back absent.
  dh::DenseModel plain = model;
  plain.mean.texture = {};
  plain.mean.texture_name.clear();
  plain.sparse.reset();
  dh::write_dense_model_glb(dir / "plain.glb", plain);
  check_same(plain, dh::read_dense_model_glb(dir / "plain.glb"));
  CHECK_FALSE(glb_json(dh::read_file_bytes(dir / "plain.glb")).contains("images"));
}

TEST_CASE("model.glb: head parts round-trip exactly, one node each with the head's morph targets") {
  const auto dir = mesh_test_dir("glb_parts");
  dh::DenseModel model = random_model(12);
  add_random_parts(model, 5);
  dh::write_dense_model_glb(dir / "parts.glb", model);
  const dh::DenseModel back = dh::read_dense_model_glb(dir / "parts.glb");
  check_same(model, back);
  const json doc = glb_json(dh::read_file_bytes(dir / "parts.glb"));
  REQUIRE(doc["meshes"].size() == 3);
  CHECK(doc["nodes"][1]["name"] == "lower_teeth");
  CHECK(doc["scenes"][0]["nodes"] == json({0, 1, 2}));
  CHECK(doc["meshes"][1]["primitives"][0]["targets"].size() == 3);
  CHECK(doc["meshes"][1]["primitives"][0]["attributes"].contains("COLOR_0"));
  CHECK(doc["meshes"][2]["primitives"][0]["material"] == 0);  // the textured patch: the skin's material
  CHECK(doc["meshes"][2]["extras"]["face_vertex"] == json({8, 9, 16, -1}));
  // An animation drives every node's weights.
  dh::WeightAnimation animation;
  animation.times = {0.0f, 1.0f};
  animation.weights = {0, 0, 0, 1, 2, 3};
  dh::write_dense_model_glb(dir / "animated.glb", model, animation);
  const json animated = glb_json(dh::read_file_bytes(dir / "animated.glb"));
  REQUIRE(animated["animations"][0]["channels"].size() == 3);
  CHECK(animated["animations"][0]["channels"][2]["target"]["node"] == 2);
  check_same(model, dh::read_dense_model_glb(dir / "animated.glb"));
}

TEST_CASE("model.glb: a part that does not fit its model is refused, naming the part") {
  const auto dir = mesh_test_dir("glb_parts_bad");
  dh::DenseModel model = random_model(13);
  add_random_parts(model, 6);
  dh::DenseModel bad = model;
  bad.parts[1].face_vertex[0] = model.vertex_count();
  CHECK_THROWS_WITH_AS(dh::write_dense_model_glb(dir / "bad.glb", bad),
                       doctest::Contains("part 'hole_patches': face_vertex 35 is not a face vertex"), dh::Error);
  bad = model;
  bad.parts[0].position_modes.conservativeResize(Eigen::NoChange, 2);
  CHECK_THROWS_WITH_AS(dh::write_dense_model_glb(dir / "bad.glb", bad),
                       doctest::Contains("part 'lower_teeth': position_modes is not 3V × q"), dh::Error);
  CHECK_FALSE(std::filesystem::exists(dir / "bad.glb"));
  // A file whose part has the wrong number of targets: the reader names the mesh.
  dh::write_dense_model_glb(dir / "parts.glb", model);
  const std::string glb = dh::read_file_bytes(dir / "parts.glb");
  json doc = glb_json(glb);
  doc["meshes"][1]["primitives"][0]["targets"].erase(2);
  write_bytes(dir / "few_targets.glb", with_json(glb, doc));
  CHECK_THROWS_WITH_AS(dh::read_dense_model_glb(dir / "few_targets.glb"),
                       doctest::Contains("meshes[1].primitives[0].targets: expected 3 morph targets (the head's), found 2"),
                       dh::Error);
}

TEST_CASE("model.glb: NORMAL targets by finite difference when the model has none") {
  const auto dir = mesh_test_dir("glb_normals");
  dh::DenseModel model = random_model(5, false);
  const int V = model.vertex_count();
  // Flat grid; mode 0 tilts it (z += x), so the normal turns from (0,0,1) to (−1,0,1)/√2 everywhere;
  // mode 1 moves it rigidly (normals unchanged).
  model.mean.positions.col(2).setZero();
  model.mean.normals.resize(0, 3);
  model.position_modes.setZero();
  for (int v = 0; v < V; ++v) {
    model.position_modes(3 * v + 2, 0) = model.mean.positions(v, 0);
    model.position_modes(3 * v + 0, 1) = 5.0f;
  }
  dh::write_dense_model_glb(dir / "model.glb", model);
  const dh::DenseModel back = dh::read_dense_model_glb(dir / "model.glb");
  REQUIRE(back.normal_modes.cols() == 3);
  REQUIRE(back.mean.normals.rows() == V);
  const float s = 1.0f / std::sqrt(2.0f);
  for (int v = 0; v < V; ++v) {
    CHECK(back.mean.normals(v, 2) == doctest::Approx(1.0).epsilon(1e-6));
    CHECK(back.normal_modes(3 * v + 0, 0) == doctest::Approx(-s).epsilon(1e-5));
    CHECK(back.normal_modes(3 * v + 1, 0) == doctest::Approx(0.0).epsilon(1e-5));
    CHECK(back.normal_modes(3 * v + 2, 0) == doctest::Approx(s - 1.0f).epsilon(1e-5));
    CHECK(back.normal_modes.col(1).cwiseAbs().maxCoeff() < 1e-6f);
  }
}

TEST_CASE("model.glb: damaged or foreign files are refused with what was expected") {
  const auto dir = mesh_test_dir("glb_bad");
  dh::write_dense_model_glb(dir / "model.glb", random_model(3));
  const std::string good = dh::read_file_bytes(dir / "model.glb");
  const json doc = glb_json(good);
  const auto bad = [&](const std::string& name, const std::string& bytes,
                       std::initializer_list<std::string_view> parts) {
    CAPTURE(name);
    write_bytes(dir / name, bytes);
    check_error([&] { dh::read_dense_model_glb(dir / name); }, parts);
  };
  const auto edit = [&](auto&& change) {
    json d = doc;
    change(d);
    return with_json(good, d);
  };
  bad("truncated.glb", good.substr(0, good.size() / 2), {"truncated.glb", "byte 8", "truncated"});
  bad("magic.glb", std::string("PK\3\4") + good.substr(4), {"magic.glb", "byte 0", "magic"});
  bad("no_targets.glb", edit([](json& d) {
        d["meshes"][0]["primitives"][0].erase("targets");
        d["meshes"][0].erase("weights");
      }),
      {"no_targets.glb", "no morph targets"});
  bad("target_count.glb", edit([](json& d) {
        const int a = d["meshes"][0]["primitives"][0]["targets"][1]["POSITION"];
        d["accessors"][a]["count"] = d["accessors"][a]["count"].get<int>() - 1;
      }),
      {"morph target 1 POSITION", "expected 35"});
  bad("target_normal_count.glb", edit([](json& d) {
        const int a = d["meshes"][0]["primitives"][0]["targets"][2]["NORMAL"];
        d["accessors"][a]["count"] = 2;
      }),
      {"morph target 2 NORMAL", "2 elements, expected 35"});
  bad("names.glb", edit([](json& d) { d["meshes"][0]["extras"]["targetNames"].erase(0); }),
      {"targetNames", "3 names", "found 2"});
  bad("weights.glb", edit([](json& d) { d["meshes"][0]["weights"].push_back(0.0); }),
      {"meshes[0].weights", "3 numbers, found 4"});
  bad("foreign.glb", edit([](json& d) { d.erase("extras"); }), {"foreign.glb", "densehead model"});
  bad("sigma.glb", edit([](json& d) {
        d["extras"]["sigma"] = {1.0, 2.0};
      }),
      {"extras.sigma", "3 numbers, found 2"});
  bad("sigma_type.glb", edit([](json& d) { d["extras"]["sigma"][1] = "wide"; }),
      {"extras.sigma[1]", "a number"});
  bad("viseme.glb", edit([](json& d) { d["extras"]["visemes"][1].erase("alpha"); }),
      {"extras.visemes[1].alpha", "missing"});
  // The sparse model is in sparse.json's form (formats/sparse_model_json.h), its places JSON pointers.
  bad("sparse_mean.glb", edit([](json& d) { d["extras"]["sparse"]["mean"].erase(0); }),
      {"at /extras/sparse/mean:", "expected 10 elements, got 9"});
  bad("sparse_modes.glb", edit([](json& d) { d["extras"]["sparse"]["modes"][1].erase(0); }),
      {"at /extras/sparse/modes/1:", "expected 10 elements, got 9"});
  bad("sparse_rigid.glb", edit([](json& d) { d["extras"]["sparse"]["rigid_reference"][0].push_back(1.0); }),
      {"at /extras/sparse/rigid_reference/0:", "expected 3 elements, got 4"});
  bad("sparse_index.glb", edit([](json& d) { d["extras"]["sparse"]["always_observed"].push_back(10); }),
      {"at /extras/sparse/always_observed/6:", "[0, 9], got 10"});
  // A number beyond a double (nlohmann's out_of_range 406; found in sparse.json by tests/fuzz): same length
  // as the number it replaces, so the chunk lengths stay right.
  std::string huge = edit([](json& d) { d["extras"]["probe"] = 12345.678; });
  huge.replace(huge.find("12345.678"), 9, "4e8710000");
  bad("number.glb", huge, {"number.glb", "at JSON chunk, a number", "number overflow parsing '4e8710000'"});
  check_error([&] { dh::read_dense_model_glb(dir / "missing.glb"); }, {"missing.glb", "cannot open"});
}

TEST_CASE("model.glb write: bad models are refused and leave no file") {
  const auto dir = mesh_test_dir("glb_write_bad");
  dh::DenseModel model = random_model(2);
  model.sigma.resize(2);
  check_error([&] { dh::write_dense_model_glb(dir / "m.glb", model); }, {"m.glb", "sigma"});
  model = random_model(2);
  model.position_modes.conservativeResize(Eigen::NoChange, 0);
  model.normal_modes.resize(0, 0);
  check_error([&] { dh::write_dense_model_glb(dir / "m.glb", model); }, {"no dense modes"});
  model = random_model(2);
  model.position_modes(4, 1) = std::nanf("");
  check_error([&] { dh::write_dense_model_glb(dir / "m.glb", model); }, {"position_modes", "NaN"});
  model = random_model(2);
  model.visemes[0].second.resize(5);
  check_error([&] { dh::write_dense_model_glb(dir / "m.glb", model); }, {"viseme 'a'", "5 coefficients"});
  CHECK(std::filesystem::is_empty(dir));
}

namespace {

// Runs a command, returns its exit status and puts its output (stdout + stderr) in `output`.
int run(const std::string& command, const std::filesystem::path& log, std::string& output) {
  const int status = std::system((command + " > '" + log.string() + "' 2>&1").c_str());
  output = dh::read_file_bytes(log);
  return status == -1 ? -1 : WEXITSTATUS(status);
}

// A realistic model: the ICT face (9,409 vertices, quads split; the real OBJ) in mm with three of its real
// mouth shapes as modes (their deltas from the bundled face basis, same vertex order), a painted texture,
// and a sparse model.
dh::DenseModel ict_model() {
  const dh::FaceBasis basis =
      dh::load_face_basis(std::filesystem::path(DENSEHEAD_SOURCE_DIR) / "assets/ict-face/ict_face_basis.bin");
  dh::DenseModel m;
  m.mean = dh::read_obj(std::filesystem::path(DENSEHEAD_TEST_DATA_DIR) / "ict-face/generic_neutral_mesh.obj");
  m.mean.positions *= 10.0f;  // cm -> mm
  m.mean.texture = test_image(64, 64, 3, 1);
  m.mean.texture_name = "skin.png";
  const int V = m.mean.vertex_count();
  const std::vector<std::string> shapes = {"jawOpen", "mouthFunnel", "mouthSmile_L"};
  m.position_modes.resize(3 * V, static_cast<Eigen::Index>(shapes.size()));
  for (std::size_t k = 0; k < shapes.size(); ++k) {
    const int s = basis.shape_index(shapes[k]);
    REQUIRE(s >= 0);
    REQUIRE(basis.vertex_count() == V);
    const dh::RowMatrixX3f& delta = basis.deltas[static_cast<std::size_t>(s)];
    m.position_modes.col(static_cast<Eigen::Index>(k)) =
        Eigen::Map<const Eigen::VectorXf>(delta.data(), 3 * V);
    m.mode_names.push_back(shapes[k]);
  }
  m.sigma = Eigen::Vector3d(1.0, 0.5, 0.25);
  m.explained_variance = Eigen::Vector3d(0.5, 0.2, 0.1);
  m.visemes = {
      {"a", Eigen::Vector3d(1, 0, 0)}, {"u", Eigen::Vector3d(0, 1, 0)}, {"i", Eigen::Vector3d(0, 0, 1)}};
  std::mt19937 rng(4);
  m.sparse = random_sparse(12, 3, rng);
  return m;
}

}  // namespace

TEST_CASE("model.glb: the Khronos validator finds no errors and three.js loads one morph target per mode") {
  const std::filesystem::path node_dir = dh::test::require_node_modules();
  const auto dir = mesh_test_dir("glb_node");
  struct Case {
    std::string name;
    dh::DenseModel model;
  };
  std::vector<Case> cases;
  cases.push_back({"random.glb", random_model(21)});
  dh::DenseModel no_texture = random_model(22, false);
  no_texture.mean.texture = {};
  no_texture.sparse.reset();
  cases.push_back({"no_texture.glb", no_texture});
  cases.push_back({"ict.glb", ict_model()});
  dh::DenseModel with_parts = random_model(23);
  add_random_parts(with_parts, 7);
  cases.push_back({"parts.glb", with_parts});
  std::string files;
  for (const Case& c : cases) {
    dh::write_dense_model_glb(dir / c.name, c.model);
    files += " '" + (dir / c.name).string() + "'";
  }
  // One validator run for all files (node start-up dominates the time).
  std::string output;
  const int validator =
      run("node '" + (node_dir / "validate_glb.mjs").string() + "'" + files, dir / "validator.txt", output);
  MESSAGE(output);
  CHECK(validator == 0);
  for (const Case& c : cases) {
    CAPTURE(c.name);
    CHECK(output.find(c.name + ": validator 2.0.0-dev.3.10: 0 errors, 0 warnings,") != std::string::npos);
  }
  for (const Case& c : cases) {
    CAPTURE(c.name);
    const std::filesystem::path glb = dir / c.name;
    const int q = c.model.mode_count();
    const int three = run("node '" + (node_dir / "load_glb_three.mjs").string() + "' '" + glb.string() +
                              "' " + std::to_string(q),
                          dir / (c.name + ".three.txt"), output);
    MESSAGE(output);
    CHECK(three == 0);
    CHECK(output.find(std::to_string(q) + " morph targets (" + std::to_string(q) + " with normals)") !=
          std::string::npos);
    for (const std::string& name : c.model.mode_names) CHECK(output.find(name) != std::string::npos);
  }
  // The validator can fail: a POSITION max that is not the data's maximum is an error.
  {
    const std::string glb = dh::read_file_bytes(dir / cases[0].name);
    json doc = glb_json(glb);
    const int a = doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"];
    doc["accessors"][a]["max"][0] = 1e6;
    write_bytes(dir / "wrong_max.glb", with_json(glb, doc));
    CHECK(run("node '" + (node_dir / "validate_glb.mjs").string() + "' '" + (dir / "wrong_max.glb").string() +
                  "'",
              dir / "validator_wrong.txt", output) == 1);
    CHECK(output.find("ACCESSOR_MAX_MISMATCH") != std::string::npos);
  }
  // The count check itself can fail: a wrong expectation is refused.
  CHECK(run("node '" + (node_dir / "load_glb_three.mjs").string() + "' '" + (dir / cases[0].name).string() +
                "' 4",
            dir / "three_wrong.txt", output) == 1);
  CHECK(output.find("expected 4") != std::string::npos);
}
