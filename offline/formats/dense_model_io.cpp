// model.glb: DenseModel <-> glTF 2.0 binary (spec: registry.khronos.org/glTF/specs/2.0).
//
// Layout written: one buffer (the BIN chunk), one bufferView per accessor, 4-byte aligned.
//   accessors: POSITION (min/max), NORMAL, [TEXCOORD_0], indices (UNSIGNED_INT), then per mode k
//   POSITION delta (min/max, as the spec requires of every POSITION accessor) and NORMAL delta.
//   meshes[0]: one TRIANGLES primitive with `targets`, `weights` all 0, `extras.targetNames`.
//   images/textures/samplers/materials: the mean mesh's texture as PNG (none when it has none).
//   extras (top level, "densehead_model" = 1): units, sigma, explained_variance, visemes [{label, alpha}],
//   sparse: the sparse model in the JSON form sparse.json has (formats/sparse_model_json.h: labels, rate_hz,
//   mean, modes, sigma, …). Matrices elsewhere are {"rows", "cols", "data" row-major}.
// Binary data round-trips bit for bit; JSON doubles too (nlohmann writes the shortest form that reads back
// exactly). Index: normals (for NORMAL targets when the model has none), writer, reader.
#include "formats/dense_model_io.h"
#include "formats/sparse_model_json.h"

#include <nlohmann/json.hpp>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <limits>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/mesh_normals.h"
#include "formats/gltf_access.h"
#include "formats/mesh_io.h"

namespace dh {

namespace {

using nlohmann::json;

constexpr int kFloat = 5126;
constexpr int kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962;
constexpr int kElementArrayBuffer = 34963;

// glTF wants a unit normal on every vertex: one no triangle uses gets +z.
RowMatrixX3f unit_vertex_normals(const RowMatrixX3f& positions, const RowMatrixX3i& triangles) {
  RowMatrixX3f normals = vertex_normals(positions, triangles);
  for (Eigen::Index v = 0; v < normals.rows(); ++v)
    if (normals.row(v).squaredNorm() == 0) normals.row(v) = Eigen::RowVector3f(0, 0, 1);
  return normals;
}

json to_json(const Eigen::VectorXd& v) {
  return json(std::vector<double>(v.data(), v.data() + v.size()));
}

void require_finite(const Eigen::Ref<const Eigen::MatrixXd>& m, const std::string& file, const char* what) {
  if (!m.allFinite()) throw Error(file + ": cannot write model: " + what + " has NaN or infinite values");
}

// The BIN chunk under construction: each view 4-byte aligned.
struct BinBuilder {
  std::string bytes;
  json views = json::array();
  int add(const void* data, std::size_t size, int target) {
    while (bytes.size() % 4) bytes += '\0';
    json view = {{"buffer", 0}, {"byteOffset", bytes.size()}, {"byteLength", size}};
    if (target) view["target"] = target;
    bytes.append(static_cast<const char*>(data), size);
    views.push_back(std::move(view));
    return static_cast<int>(views.size()) - 1;
  }
};

struct AccessorBuilder {
  BinBuilder& bin;
  json accessors = json::array();
  // A float VECn accessor of `rows` elements; POSITION ones carry min/max.
  int add_floats(const float* data, Eigen::Index rows, int components, bool min_max) {
    const int view = bin.add(data, std::size_t(rows) * components * sizeof(float), kArrayBuffer);
    json a = {{"bufferView", view},
              {"componentType", kFloat},
              {"count", rows},
              {"type", components == 3 ? "VEC3" : "VEC2"}};
    if (min_max) {
      std::vector<double> lo(components, std::numeric_limits<double>::infinity());
      std::vector<double> hi(components, -std::numeric_limits<double>::infinity());
      for (Eigen::Index r = 0; r < rows; ++r)
        for (int c = 0; c < components; ++c) {
          const double x = data[r * components + c];
          lo[c] = std::min(lo[c], x);
          hi[c] = std::max(hi[c], x);
        }
      a["min"] = lo;
      a["max"] = hi;
    }
    accessors.push_back(std::move(a));
    return static_cast<int>(accessors.size()) - 1;
  }
};

// The animation block (see dense_model_io.h); its data appended to `bin`, its accessors to `accessors`.
json weight_animation(const WeightAnimation& animation, int q, int nodes, BinBuilder& bin, json& accessors,
                      const std::string& file) {
  const std::size_t K = animation.times.size();
  if (K == 0 || animation.weights.size() != K * std::size_t(q))
    throw Error(file + ": the animation needs at least one key and " + std::to_string(q) +
                " weights per key (" + std::to_string(K) + " keys, " +
                std::to_string(animation.weights.size()) + " weights)");
  for (std::size_t k = 0; k < K; ++k)
    if (!std::isfinite(animation.times[k]) || (k > 0 && !(animation.times[k] > animation.times[k - 1])))
      throw Error(file + ": animation key " + std::to_string(k) +
                  ": times must be finite and increasing (as floats)");
  for (float w : animation.weights)
    if (!std::isfinite(w)) throw Error(file + ": the animation has a weight that is not finite");
  const int input = static_cast<int>(accessors.size());
  accessors.push_back({{"bufferView", bin.add(animation.times.data(), K * sizeof(float), 0)},
                       {"componentType", kFloat},
                       {"count", K},
                       {"type", "SCALAR"},
                       {"min", {animation.times.front()}},
                       {"max", {animation.times.back()}}});
  accessors.push_back(
      {{"bufferView", bin.add(animation.weights.data(), animation.weights.size() * sizeof(float), 0)},
       {"componentType", kFloat},
       {"count", animation.weights.size()},
       {"type", "SCALAR"}});
  json channels = json::array();  // the head's node and every part's: they share the face's α
  for (int node = 0; node < nodes; ++node) channels.push_back({{"sampler", 0}, {"target", {{"node", node}, {"path", "weights"}}}});
  return {{"name", animation.name},
          {"samplers", json::array({{{"input", input}, {"output", input + 1}, {"interpolation", "LINEAR"}}})},
          {"channels", std::move(channels)}};
}

void write_glb(const std::filesystem::path& path, const DenseModel& model, const WeightAnimation* animation);

}  // namespace

void write_dense_model_glb(const std::filesystem::path& path, const DenseModel& model) {
  write_glb(path, model, nullptr);
}

void write_dense_model_glb(const std::filesystem::path& path, const DenseModel& model,
                           const WeightAnimation& animation) {
  write_glb(path, model, &animation);
}

namespace {

// What write_dense_model_glb refuses: sizes that disagree, indices out of range, NaN or infinite values.
void check_writable(const DenseModel& model, const std::string& file) {
  const Mesh& mean = model.mean;
  const int V = mean.vertex_count();
  const int F = mean.triangle_count();
  const int q = model.mode_count();
  const auto fail = [&](const std::string& message) {
    return Error(file + ": cannot write model: " + message);
  };
  if (V == 0 || F == 0) throw fail("the mean mesh has no vertices or no triangles");
  if (q == 0) throw fail("the model has no dense modes (expected at least one morph target)");
  if (model.position_modes.rows() != 3 * V)
    throw fail("position_modes has " + std::to_string(model.position_modes.rows()) +
               " rows, expected 3V = " + std::to_string(3 * V));
  if (model.normal_modes.cols() != 0 &&
      (model.normal_modes.cols() != q || model.normal_modes.rows() != 3 * V))
    throw fail("normal_modes is " + std::to_string(model.normal_modes.rows()) + " × " +
               std::to_string(model.normal_modes.cols()) + ", expected 3V × q or empty");
  if (model.sigma.size() != q || model.explained_variance.size() != q)
    throw fail("sigma and explained_variance need " + std::to_string(q) + " values each");
  if (!model.mode_names.empty() && static_cast<int>(model.mode_names.size()) != q)
    throw fail(std::to_string(model.mode_names.size()) + " mode names for " + std::to_string(q) + " modes");
  if (mean.triangles.minCoeff() < 0 || mean.triangles.maxCoeff() >= V)
    throw fail("a triangle index is out of range");
  if (mean.normals.rows() != 0 && mean.normals.rows() != V)
    throw fail("normals do not match the vertex count");
  if (mean.uvs.rows() != 0 && mean.uvs.rows() != V) throw fail("UVs do not match the vertex count");
  if (!mean.texture.empty() && mean.uvs.rows() == 0) throw fail("the mean mesh has a texture but no UVs");
  require_finite(mean.positions.cast<double>(), file, "the mean mesh's positions");
  require_finite(model.position_modes.cast<double>(), file, "position_modes");
  require_finite(model.normal_modes.cast<double>(), file, "normal_modes");
  require_finite(model.sigma, file, "sigma");
  require_finite(model.explained_variance, file, "explained_variance");
  for (const ModelPart& part : model.parts) {
    const int n = part.vertex_count();
    const std::string what = "part '" + part.name + "'";
    if (n == 0 || part.mesh.triangle_count() == 0) throw fail(what + " has no vertices or no triangles");
    if (part.mesh.triangles.minCoeff() < 0 || part.mesh.triangles.maxCoeff() >= n) throw fail(what + ": a triangle index is out of range");
    if (part.position_modes.rows() != 3 * n || part.position_modes.cols() != q)
      throw fail(what + ": position_modes is not 3V × q (" + std::to_string(3 * n) + " × " + std::to_string(q) + ")");
    if (part.normal_modes.cols() != 0 && (part.normal_modes.rows() != 3 * n || part.normal_modes.cols() != q))
      throw fail(what + ": normal_modes is not 3V × q or empty");
    if (part.mesh.uvs.rows() != n && part.albedo.rows() != n) throw fail(what + " has neither UVs nor a colour per vertex");
    if (!part.face_vertex.empty() && static_cast<int>(part.face_vertex.size()) != n)
      throw fail(what + ": face_vertex has " + std::to_string(part.face_vertex.size()) + " entries, expected " + std::to_string(n));
    for (int f : part.face_vertex)
      if (f < -1 || f >= V) throw fail(what + ": face_vertex " + std::to_string(f) + " is not a face vertex");
    require_finite(part.mesh.positions.cast<double>(), file, (what + "'s positions").c_str());
    require_finite(part.position_modes.cast<double>(), file, (what + "'s modes").c_str());
  }
  for (const auto& [label, alpha] : model.visemes) {
    if (alpha.size() != q)
      throw fail("viseme '" + label + "' has " + std::to_string(alpha.size()) + " coefficients, expected " +
                 std::to_string(q));
    require_finite(alpha, file, "a viseme's coefficients");
  }
}

// The NORMAL attribute and targets: the mesh's own normals when they are unit (a zero normal, an unused
// vertex, would fail validation), and the model's normal deltas or, when it has none, by finite
// difference N(mean + Δ_k) − N(mean).
void export_normals(const DenseModel& model, RowMatrixX3f& normals, Eigen::MatrixXf& normal_modes) {
  const Mesh& mean = model.mean;
  const int V = mean.vertex_count();
  const int q = model.mode_count();
  normals = mean.normals.rows() == V ? mean.normals : unit_vertex_normals(mean.positions, mean.triangles);
  for (int v = 0; v < V; ++v)
    if (!(std::abs(normals.row(v).norm() - 1.0f) < 1e-3f)) normals.row(v) << 0, 0, 1;
  normal_modes = model.normal_modes;
  if (normal_modes.cols() == 0) {
    normal_modes.resize(3 * V, q);
    const RowMatrixX3f base = unit_vertex_normals(mean.positions, mean.triangles);
    for (int k = 0; k < q; ++k) {
      const RowMatrixX3f moved =
          mean.positions + Eigen::Map<const RowMatrixX3f>(model.position_modes.col(k).data(), V, 3);
      const RowMatrixX3f delta = unit_vertex_normals(moved, mean.triangles) - base;
      normal_modes.col(k) = Eigen::Map<const Eigen::VectorXf>(delta.data(), 3 * V);
    }
  }
}

// The top-level extras: units, σ, explained variances, the viseme table, the sparse model.
json model_extras(const DenseModel& model, const std::string& file) {
  json extras = {{"densehead_model", 1},
                 {"units", model.units},
                 {"sigma", to_json(model.sigma)},
                 {"explained_variance", to_json(model.explained_variance)}};
  json visemes = json::array();
  for (const auto& [label, alpha] : model.visemes)
    visemes.push_back({{"label", label}, {"alpha", to_json(alpha)}});
  extras["visemes"] = std::move(visemes);
  if (model.sparse) {
    const SparseModel& s = *model.sparse;
    require_finite(s.mean, file, "the sparse mean");
    require_finite(s.modes, file, "the sparse modes");
    require_finite(s.rigid_reference, file, "the rigid reference");
    json sparse = json::object();
    sparse_model_to_json(s, sparse);  // the same form as in sparse.json
    extras["sparse"] = std::move(sparse);
  }
  return extras;
}

// The GLB container: the JSON chunk (padded with spaces) and the BIN chunk (spec §4.4.3).
void write_glb_file(const std::filesystem::path& path, const json& doc, const std::string& bin_bytes) {
  const auto fail = [&](const std::string& message) {
    return Error(path.string() + ": cannot write model: " + message);
  };
  std::string text = doc.dump();
  while (text.size() % 4) text += ' ';  // JSON chunk padded with spaces, BIN with zeros (spec §4.4.3)
  const std::size_t total = 12 + 8 + text.size() + 8 + bin_bytes.size();
  if (total > std::numeric_limits<std::uint32_t>::max()) throw fail("model larger than 4 GiB");
  std::string out;
  out.reserve(total);
  const auto u32 = [&](std::uint32_t v) {
    char b[4];
    std::memcpy(b, &v, 4);
    out.append(b, 4);
  };
  out += "glTF";
  u32(2);
  u32(static_cast<std::uint32_t>(total));
  u32(static_cast<std::uint32_t>(text.size()));
  out += "JSON";
  out += text;
  u32(static_cast<std::uint32_t>(bin_bytes.size()));
  out.append("BIN\0", 4);
  out += bin_bytes;
  write_file_atomic(path, out);
}

// The head parts (DenseModel::parts): one mesh and node each after the head's, their morph targets the
// head's modes (same weights); a textured part (a hole patch) uses the skin material, the others their
// vertex colours (COLOR_0) on a double-sided material (the cavity is seen from inside).
void add_parts(const DenseModel& model, AccessorBuilder& acc, json& doc) {
  if (model.parts.empty()) return;
  const int q = model.mode_count();
  const int colour_material = static_cast<int>(doc["materials"].size());
  doc["materials"].push_back({{"name", "head_parts"},
                              {"doubleSided", true},
                              {"pbrMetallicRoughness", {{"metallicFactor", 0.0}, {"roughnessFactor", 0.45}}}});
  for (const ModelPart& part : model.parts) {
    const int V = part.vertex_count(), F = part.mesh.triangle_count();
    const RowMatrixX3f normals = unit_vertex_normals(part.mesh.positions, part.mesh.triangles);
    json attributes = {{"POSITION", acc.add_floats(part.mesh.positions.data(), V, 3, true)},
                       {"NORMAL", acc.add_floats(normals.data(), V, 3, false)}};
    const bool textured = part.mesh.uvs.rows() == V;
    if (textured) attributes["TEXCOORD_0"] = acc.add_floats(part.mesh.uvs.data(), V, 2, false);
    else attributes["COLOR_0"] = acc.add_floats(part.albedo.data(), V, 3, false);
    const int view = acc.bin.add(part.mesh.triangles.data(), std::size_t(F) * 3 * sizeof(std::int32_t), kElementArrayBuffer);
    acc.accessors.push_back({{"bufferView", view}, {"componentType", kUnsignedInt}, {"count", 3 * F}, {"type", "SCALAR"}});
    const int indices = static_cast<int>(acc.accessors.size()) - 1;
    json targets = json::array();
    for (int k = 0; k < q; ++k) {
      const Eigen::VectorXf dp = part.position_modes.col(k);
      const Eigen::VectorXf dn = part.normal_modes.cols() == q ? Eigen::VectorXf(part.normal_modes.col(k))
                                                               : Eigen::VectorXf::Zero(3 * V);
      targets.push_back({{"POSITION", acc.add_floats(dp.data(), V, 3, true)},
                         {"NORMAL", acc.add_floats(dn.data(), V, 3, false)}});
    }
    json extras = {{"densehead_part", part.name}, {"targetNames", doc["meshes"][0]["extras"]["targetNames"]}};
    if (!part.face_vertex.empty()) extras["face_vertex"] = part.face_vertex;
    json primitive = {{"attributes", attributes}, {"indices", indices}, {"mode", 4}, {"targets", targets},
                      {"material", textured ? 0 : colour_material}};
    doc["meshes"].push_back({{"name", part.name},
                             {"primitives", json::array({primitive})},
                             {"weights", std::vector<double>(q, 0.0)},
                             {"extras", extras}});
    const int mesh = static_cast<int>(doc["meshes"].size()) - 1;
    doc["nodes"].push_back({{"mesh", mesh}, {"name", part.name}});
    doc["scenes"][0]["nodes"].push_back(static_cast<int>(doc["nodes"].size()) - 1);
  }
}

void write_glb(const std::filesystem::path& path, const DenseModel& model, const WeightAnimation* animation) {
  const std::string file = path.string();
  check_writable(model, file);
  const Mesh& mean = model.mean;
  const int V = mean.vertex_count();
  const int F = mean.triangle_count();
  const int q = model.mode_count();
  RowMatrixX3f normals;
  Eigen::MatrixXf normal_modes;
  export_normals(model, normals, normal_modes);

  BinBuilder bin;
  AccessorBuilder acc{bin};
  json attributes = {{"POSITION", acc.add_floats(mean.positions.data(), V, 3, true)},
                     {"NORMAL", acc.add_floats(normals.data(), V, 3, false)}};
  if (mean.uvs.rows() == V) attributes["TEXCOORD_0"] = acc.add_floats(mean.uvs.data(), V, 2, false);
  {
    const int view =
        bin.add(mean.triangles.data(), std::size_t(F) * 3 * sizeof(std::int32_t), kElementArrayBuffer);
    acc.accessors.push_back(
        {{"bufferView", view}, {"componentType", kUnsignedInt}, {"count", 3 * F}, {"type", "SCALAR"}});
  }
  const int indices = static_cast<int>(acc.accessors.size()) - 1;
  json targets = json::array();
  json names = json::array();
  for (int k = 0; k < q; ++k) {
    const Eigen::VectorXf dp = model.position_modes.col(k);  // 3V contiguous: x0 y0 z0 x1 …
    const Eigen::VectorXf dn = normal_modes.col(k);
    targets.push_back({{"POSITION", acc.add_floats(dp.data(), V, 3, true)},
                       {"NORMAL", acc.add_floats(dn.data(), V, 3, false)}});
    names.push_back(model.mode_names.empty() ? "mode" + std::to_string(k + 1) : model.mode_names[k]);
  }

  json primitive = {{"attributes", attributes}, {"indices", indices}, {"mode", 4}, {"targets", targets}};
  json doc = {{"asset", {{"version", "2.0"}, {"generator", "densehead"}}},
              {"scene", 0},
              {"scenes", json::array({{{"nodes", {0}}}})},
              {"nodes", json::array({{{"mesh", 0}, {"name", "head"}}})}};
  json material = {{"name", "skin"},
                   {"pbrMetallicRoughness", {{"metallicFactor", 0.0}, {"roughnessFactor", 0.6}}}};
  if (!mean.texture.empty()) {
    const std::vector<std::uint8_t> png = encode_png(mean.texture);
    const int view = bin.add(png.data(), png.size(), 0);
    json image = {{"bufferView", view}, {"mimeType", "image/png"}};
    if (!mean.texture_name.empty()) image["name"] = mean.texture_name;
    doc["images"] = json::array({image});
    doc["samplers"] =
        json::array({{{"magFilter", 9729}, {"minFilter", 9987}, {"wrapS", 33071}, {"wrapT", 33071}}});
    doc["textures"] = json::array({{{"source", 0}, {"sampler", 0}}});
    material["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", 0}};
  }
  doc["materials"] = json::array({material});
  primitive["material"] = 0;
  doc["meshes"] = json::array({{{"name", "dense_head"},
                                {"primitives", json::array({primitive})},
                                {"weights", std::vector<double>(q, 0.0)},
                                {"extras", {{"targetNames", names}}}}});
  add_parts(model, acc, doc);
  const int nodes = static_cast<int>(doc["nodes"].size());
  if (animation) doc["animations"] = json::array({weight_animation(*animation, q, nodes, bin, acc.accessors, file)});
  doc["accessors"] = std::move(acc.accessors);
  while (bin.bytes.size() % 4) bin.bytes += '\0';
  doc["bufferViews"] = std::move(bin.views);
  doc["buffers"] = json::array({{{"byteLength", bin.bytes.size()}}});

  doc["extras"] = model_extras(model, file);
  write_glb_file(path, doc, bin.bytes);
}

}  // namespace

namespace {

// Checked access to the extras JSON: every failure names the key path and what was expected.
struct JsonReader {
  const std::string& file;

  [[noreturn]] void fail(const std::string& key, const std::string& expected) const {
    throw file_error(file, key, "expected " + expected);
  }
  const json& member(const json& parent, const std::string& parent_key, const char* name) const {
    const std::string key = parent_key + "." + name;
    if (!parent.is_object() || !parent.contains(name)) fail(key, "this key (missing)");
    return parent[name];
  }
  double number(const json& j, const std::string& key) const {
    if (!j.is_number()) fail(key, "a number");
    return j.get<double>();
  }
  Eigen::VectorXd vector(const json& j, const std::string& key, Eigen::Index size = -1) const {
    if (!j.is_array()) fail(key, "an array of numbers");
    if (size >= 0 && static_cast<Eigen::Index>(j.size()) != size)
      fail(key, std::to_string(size) + " numbers, found " + std::to_string(j.size()));
    Eigen::VectorXd v(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) v[i] = number(j[i], key + "[" + std::to_string(i) + "]");
    return v;
  }
  std::vector<std::string> strings(const json& j, const std::string& key) const {
    if (!j.is_array()) fail(key, "an array of strings");
    std::vector<std::string> out;
    for (std::size_t i = 0; i < j.size(); ++i) {
      if (!j[i].is_string()) fail(key + "[" + std::to_string(i) + "]", "a string");
      out.push_back(j[i].get<std::string>());
    }
    return out;
  }
};

}  // namespace

namespace {

// The morph targets of a primitive of V vertices: POSITION deltas into `positions` (3V × targets), NORMAL
// deltas (when every target has them) into `normals`. `where` names the mesh in messages.
void read_targets(const tinygltf::Model& model, const tinygltf::Primitive& primitive, const std::string& file,
                  const std::string& where, int V, Eigen::MatrixXf& positions, Eigen::MatrixXf& normals) {
  const int q = static_cast<int>(primitive.targets.size());
  positions.resize(3 * V, q);
  bool all_normals = true;
  for (int k = 0; k < q; ++k) all_normals = all_normals && primitive.targets[k].count("NORMAL");
  if (all_normals) normals.resize(3 * V, q);
  for (int k = 0; k < q; ++k) {
    const auto& target = primitive.targets[k];
    const std::string what = where + "morph target " + std::to_string(k);
    const auto it = target.find("POSITION");
    if (it == target.end()) throw file_error(file, what, "no POSITION delta");
    const gltf::RowMatrixXf dp = gltf::read_floats(model, it->second, 3, file, what + " POSITION");
    if (dp.rows() != V)
      throw file_error(
          file, what + " POSITION",
          std::to_string(dp.rows()) + " elements, expected " + std::to_string(V) + " (the POSITION count)");
    positions.col(k) = Eigen::Map<const Eigen::VectorXf>(dp.data(), 3 * V);
    if (all_normals) {
      const gltf::RowMatrixXf dn = gltf::read_floats(model, target.at("NORMAL"), 3, file, what + " NORMAL");
      if (dn.rows() != V)
        throw file_error(
            file, what + " NORMAL",
            std::to_string(dn.rows()) + " elements, expected " + std::to_string(V) + " (the POSITION count)");
      normals.col(k) = Eigen::Map<const Eigen::VectorXf>(dn.data(), 3 * V);
    }
  }
}

// The head parts: every mesh after the head's whose extras name a densehead_part (see add_parts).
void read_parts(const tinygltf::Model& model, const json& doc, const JsonReader& r, const std::string& file, DenseModel& out) {
  const int q = out.mode_count(), V = out.vertex_count();
  for (std::size_t m = 1; m < model.meshes.size(); ++m) {
    const std::string key = "meshes[" + std::to_string(m) + "]";
    const json& mesh_json = doc["meshes"][m];
    if (!mesh_json.contains("extras") || !mesh_json["extras"].contains("densehead_part")) continue;
    const json& extras = mesh_json["extras"];
    if (!extras["densehead_part"].is_string()) r.fail(key + ".extras.densehead_part", "a string");
    if (model.meshes[m].primitives.size() != 1) r.fail(key + ".primitives", "one primitive");
    const tinygltf::Primitive& primitive = model.meshes[m].primitives[0];
    ModelPart part;
    part.name = extras["densehead_part"].get<std::string>();
    part.mesh = gltf::read_primitive(model, primitive, file);
    part.mesh.texture = {};  // a textured part uses the head's texture, not a copy
    part.mesh.texture_name.clear();
    const int n = part.vertex_count();
    if (static_cast<int>(primitive.targets.size()) != q)
      r.fail(key + ".primitives[0].targets", std::to_string(q) + " morph targets (the head's), found " +
                                                 std::to_string(primitive.targets.size()));
    read_targets(model, primitive, file, key + " ", n, part.position_modes, part.normal_modes);
    const auto colour = primitive.attributes.find("COLOR_0");
    if (colour != primitive.attributes.end()) {
      const gltf::RowMatrixXf c = gltf::read_floats(model, colour->second, 3, file, key + " COLOR_0");
      if (c.rows() != n) r.fail(key + " COLOR_0", std::to_string(n) + " colours (the POSITION count)");
      part.albedo = c;
    } else if (part.mesh.uvs.rows() != n) {
      r.fail(key + ".primitives[0].attributes", "COLOR_0 or TEXCOORD_0");
    }
    if (extras.contains("face_vertex")) {
      const Eigen::VectorXd f = r.vector(extras["face_vertex"], key + ".extras.face_vertex", n);
      for (Eigen::Index i = 0; i < n; ++i) {
        if (f[i] != std::floor(f[i]) || f[i] < -1 || f[i] >= V)
          r.fail(key + ".extras.face_vertex[" + std::to_string(i) + "]", "-1 or a head vertex index below " + std::to_string(V));
        part.face_vertex.push_back(static_cast<int>(f[i]));
      }
    }
    out.parts.push_back(std::move(part));
  }
}

// The top-level extras: units, σ, explained variances, the viseme table, the sparse model.
void read_extras(const json& doc, const JsonReader& r, const std::string& file, DenseModel& out) {
  const int q = out.mode_count();
  if (!doc.contains("extras") || !doc["extras"].is_object() || !doc["extras"].contains("densehead_model"))
    throw file_error(file, "extras",
                     "no densehead model data (extras.densehead_model), expected a densehead model.glb");
  const json& extras = doc["extras"];
  const json& units = r.member(extras, "extras", "units");
  if (!units.is_string()) r.fail("extras.units", "a string");
  out.units = units.get<std::string>();
  out.sigma = r.vector(r.member(extras, "extras", "sigma"), "extras.sigma", q);
  out.explained_variance =
      r.vector(r.member(extras, "extras", "explained_variance"), "extras.explained_variance", q);
  const json& visemes = r.member(extras, "extras", "visemes");
  if (!visemes.is_array()) r.fail("extras.visemes", "an array of {label, alpha}");
  for (std::size_t i = 0; i < visemes.size(); ++i) {
    const std::string key = "extras.visemes[" + std::to_string(i) + "]";
    const json& label = r.member(visemes[i], key, "label");
    if (!label.is_string()) r.fail(key + ".label", "a string");
    out.visemes.emplace_back(label.get<std::string>(),
                             r.vector(r.member(visemes[i], key, "alpha"), key + ".alpha", q));
  }
  if (extras.contains("sparse"))
    out.sparse = sparse_model_from_json(extras["sparse"], file, "/extras/sparse");
}

}  // namespace

DenseModel read_dense_model_glb(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string raw = read_file_bytes(path);
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(raw.data()), raw.size());
  const gltf::GlbChunks chunks = gltf::split_glb(bytes, file);
  json doc;
  try {
    doc = json::parse(chunks.json);
  } catch (const json::parse_error& e) {
    throw file_error(file, "JSON chunk byte " + std::to_string(e.byte),
                     "invalid JSON (" + std::string(e.what()) + ")");
  } catch (const json::exception& e) {  // out_of_range 406: a number beyond a double (as in sparse.json)
    throw file_error(file, "JSON chunk, a number", "invalid JSON (" + std::string(e.what()) + ")");
  }
  const std::string base_dir = path.has_parent_path() ? path.parent_path().string() : ".";
  const tinygltf::Model model = gltf::load_model(bytes, true, base_dir, file);
  if (model.meshes.empty() || model.meshes[0].primitives.empty())
    throw file_error(file, "meshes", "no mesh with a primitive, expected the dense head");
  const tinygltf::Primitive& primitive = model.meshes[0].primitives[0];

  DenseModel out;
  out.mean = gltf::read_primitive(model, primitive, file);
  const int q = static_cast<int>(primitive.targets.size());
  if (q == 0)
    throw file_error(file, "meshes[0].primitives[0]",
                     "no morph targets, expected one per dense mode (is this a densehead model.glb?)");
  read_targets(model, primitive, file, "", out.vertex_count(), out.position_modes, out.normal_modes);

  const JsonReader r{file};
  const json& mesh_json = doc["meshes"][0];
  if (mesh_json.contains("extras") && mesh_json["extras"].contains("targetNames")) {
    out.mode_names = r.strings(mesh_json["extras"]["targetNames"], "meshes[0].extras.targetNames");
    if (static_cast<int>(out.mode_names.size()) != q)
      r.fail("meshes[0].extras.targetNames", std::to_string(q) + " names (one per morph target), found " +
                                                 std::to_string(out.mode_names.size()));
  } else {
    for (int k = 0; k < q; ++k) out.mode_names.push_back("mode" + std::to_string(k + 1));
  }
  if (mesh_json.contains("weights")) r.vector(mesh_json["weights"], "meshes[0].weights", q);

  read_extras(doc, r, file, out);
  read_parts(model, doc, r, file, out);
  return out;
}

}  // namespace dh
