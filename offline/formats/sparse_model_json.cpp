// sparse.json writer and reader: see sparse_model_json.h for the schema.
#include "formats/sparse_model_json.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"

namespace dh {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "densehead-sparse-model";
constexpr int kVersion = 1;

json triples(const Eigen::VectorXd& v) {
  json out = json::array();
  for (Eigen::Index i = 0; i + 2 < v.size(); i += 3) out.push_back({v(i), v(i + 1), v(i + 2)});
  return out;
}

// Reader with the JSON-pointer place of every check, so a message says where the file is wrong.
struct Reader {
  std::string file;

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw file_error(file, where.empty() ? "/" : where, what);
  }
  const json& member(const json& object, const std::string& where, const char* key) const {
    if (!object.is_object()) fail(where, "expected an object");
    const auto it = object.find(key);
    if (it == object.end()) fail(where, std::string("missing member \"") + key + "\"");
    return *it;
  }
  double number(const json& v, const std::string& where) const {
    if (!v.is_number()) fail(where, "expected a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(where, "expected a finite number");
    return d;
  }
  int integer(const json& v, const std::string& where, int lo, int hi) const {
    if (!v.is_number_integer()) fail(where, "expected an integer");
    const long long i = v.get<long long>();
    if (i < lo || i > hi)
      fail(where, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                      std::to_string(i));
    return static_cast<int>(i);
  }
  std::string string(const json& v, const std::string& where) const {
    if (!v.is_string()) fail(where, "expected a string");
    return v.get<std::string>();
  }
  const json& array(const json& v, const std::string& where, long long size = -1) const {
    if (!v.is_array()) fail(where, "expected an array");
    if (size >= 0 && static_cast<long long>(v.size()) != size)
      fail(where, "expected " + std::to_string(size) + " elements, got " + std::to_string(v.size()));
    return v;
  }
  Eigen::VectorXd numbers(const json& v, const std::string& where, long long size) const {
    array(v, where, size);
    Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
    for (size_t i = 0; i < v.size(); ++i)
      out(static_cast<Eigen::Index>(i)) = number(v[i], where + "/" + std::to_string(i));
    return out;
  }
  // [[x,y,z] × n] → 3n vector.
  Eigen::VectorXd positions(const json& v, const std::string& where, long long n) const {
    array(v, where, n);
    Eigen::VectorXd out(3 * static_cast<Eigen::Index>(v.size()));
    for (size_t i = 0; i < v.size(); ++i) {
      const std::string w = where + "/" + std::to_string(i);
      out.segment<3>(3 * static_cast<Eigen::Index>(i)) = numbers(v[i], w, 3);
    }
    return out;
  }
  std::vector<int> indices(const json& v, const std::string& where, int n) const {
    array(v, where);
    std::vector<int> out;
    for (size_t i = 0; i < v.size(); ++i)
      out.push_back(integer(v[i], where + "/" + std::to_string(i), 0, n - 1));
    return out;
  }
  std::vector<std::string> strings(const json& v, const std::string& where) const {
    array(v, where);
    std::vector<std::string> out;
    for (size_t i = 0; i < v.size(); ++i) out.push_back(string(v[i], where + "/" + std::to_string(i)));
    return out;
  }
};

}  // namespace

void sparse_model_to_json(const SparseModel& m, json& j) {
  j["labels"] = m.labels;
  j["rate_hz"] = m.rate_hz;
  j["rigid_markers"] = m.rigid_markers;
  json reference = json::array();
  for (Eigen::Index r = 0; r < m.rigid_reference.rows(); ++r)
    reference.push_back({m.rigid_reference(r, 0), m.rigid_reference(r, 1), m.rigid_reference(r, 2)});
  j["rigid_reference"] = reference;
  j["always_observed"] = m.always_observed;
  j["mean"] = triples(m.mean);
  json modes = json::array();
  for (int k = 0; k < m.mode_count(); ++k) modes.push_back(triples(m.modes.col(k)));
  j["modes"] = modes;
  j["sigma"] = std::vector<double>(m.sigma.data(), m.sigma.data() + m.sigma.size());
  j["explained_variance"] = std::vector<double>(m.explained_variance.data(),
                                                m.explained_variance.data() + m.explained_variance.size());
  j["observation_rate"] =
      std::vector<double>(m.observation_rate.data(), m.observation_rate.data() + m.observation_rate.size());
  if (m.triangles.rows() > 0) {
    json tris = json::array();
    for (Eigen::Index t = 0; t < m.triangles.rows(); ++t)
      tris.push_back({m.triangles(t, 0), m.triangles(t, 1), m.triangles(t, 2)});
    j["triangles"] = tris;
  }
}

SparseModel sparse_model_from_json(const json& j, const std::string& file, const std::string& where) {
  const Reader in{file};
  auto at = [&](const char* key) { return where + "/" + key; };
  auto member = [&](const char* key) -> const json& { return in.member(j, where, key); };
  SparseModel m;
  m.labels = in.strings(member("labels"), at("labels"));
  const int n = static_cast<int>(m.labels.size());
  if (n == 0) in.fail(at("labels"), "expected at least one marker");
  m.rate_hz = in.number(member("rate_hz"), at("rate_hz"));
  if (!(m.rate_hz > 0)) in.fail(at("rate_hz"), "expected a rate > 0");
  m.rigid_markers = in.indices(member("rigid_markers"), at("rigid_markers"), n);
  const json& ref = in.array(member("rigid_reference"), at("rigid_reference"),
                             static_cast<long long>(m.rigid_markers.size()));
  m.rigid_reference.resize(static_cast<Eigen::Index>(ref.size()), 3);
  for (size_t r = 0; r < ref.size(); ++r)
    m.rigid_reference.row(static_cast<Eigen::Index>(r)) =
        in.numbers(ref[r], at("rigid_reference") + "/" + std::to_string(r), 3).transpose();
  m.always_observed = in.indices(member("always_observed"), at("always_observed"), n);
  m.mean = in.positions(member("mean"), at("mean"), n);
  const json& modes = in.array(member("modes"), at("modes"));
  const int q = static_cast<int>(modes.size());
  m.modes.resize(3 * n, q);
  for (int k = 0; k < q; ++k)
    m.modes.col(k) = in.positions(modes[k], at("modes") + "/" + std::to_string(k), n);
  m.sigma = in.numbers(member("sigma"), at("sigma"), q);
  m.explained_variance = in.numbers(member("explained_variance"), at("explained_variance"), q);
  m.observation_rate = in.numbers(member("observation_rate"), at("observation_rate"), n);
  if (j.contains("triangles")) {
    const json& tris = in.array(j["triangles"], at("triangles"));
    m.triangles.resize(static_cast<Eigen::Index>(tris.size()), 3);
    for (size_t t = 0; t < tris.size(); ++t) {
      const std::string w = at("triangles") + "/" + std::to_string(t);
      in.array(tris[t], w, 3);
      for (int c = 0; c < 3; ++c)
        m.triangles(static_cast<Eigen::Index>(t), c) =
            in.integer(tris[t][c], w + "/" + std::to_string(c), 0, n - 1);
    }
  }
  return m;
}

std::string sparse_model_json_text(const SparseModelFile& f) {
  const SparseModel& m = f.model;
  const int q = m.mode_count();
  auto finite_or_fail = [](bool ok, const char* what) {
    if (!ok) throw Error(std::string("sparse model has non-finite values in ") + what + "; not written");
  };
  finite_or_fail(m.mean.allFinite(), "the mean");
  finite_or_fail(m.modes.allFinite(), "the modes");
  finite_or_fail(m.sigma.allFinite() && m.explained_variance.allFinite(), "sigma / explained variance");
  finite_or_fail(m.rigid_reference.allFinite(), "the rigid reference");

  json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["units"] = "mm";
  sparse_model_to_json(m, j);
  j["rigid_pattern"] = f.rigid_pattern;
  j["total_variance"] = f.total_variance;
  j["head_motion"] = {{"input_frames", f.input_frames},
                      {"aligned_frames", f.aligned_frames},
                      {"used_frames", f.used_frames},
                      {"excluded_frames", f.excluded_frames},
                      {"frames_without_markers", f.frames_without_markers},
                      {"frames_only_rigid", f.frames_only_rigid},
                      {"residual_median_mm", f.residual_median_mm},
                      {"residual_max_mm", f.residual_max_mm},
                      {"pose_smoothing_frames", f.pose_smoothing_frames},
                      {"smoothing_change_median_deg", f.smoothing_change_median_deg},
                      {"smoothing_change_max_deg", f.smoothing_change_max_deg}};
  j["dropped_markers"] = f.dropped_markers;
  json log = json::array();
  for (const SparseModelFileIteration& it : f.log)
    log.push_back({{"iteration", it.iteration},
                   {"objective", it.objective},
                   {"rms_mm", it.rms_mm},
                   {"relative_decrease", it.relative_decrease}});
  j["pca"] = {{"modes", q},
              {"variance_target", f.variance_target > 0 ? json(f.variance_target) : json(nullptr)},
              {"initialisation", f.initialisation},
              {"initialisation_note", f.initialisation_note},
              {"patterns", f.patterns},
              {"tolerance", f.tolerance},
              {"max_iterations", f.max_iterations},
              {"iterations", f.iterations},
              {"stop_reason", f.stop_reason},
              {"stop_message", f.stop_message},
              {"log", log}};
  j["warnings"] = f.warnings;
  return j.dump(1) + "\n";
}

void write_sparse_model_json(const std::filesystem::path& path, const SparseModelFile& file) {
  write_file_atomic(path, sparse_model_json_text(file));
}

namespace {

// "head_motion" of sparse.json (the smoothing members are optional: files written before pose smoothing
// lack them).
void read_head_motion(const json& h, const Reader& in, SparseModelFile& f) {
  const int big = 1 << 30;
  f.input_frames =
      in.integer(in.member(h, "/head_motion", "input_frames"), "/head_motion/input_frames", 0, big);
  f.aligned_frames =
      in.integer(in.member(h, "/head_motion", "aligned_frames"), "/head_motion/aligned_frames", 0, big);
  f.used_frames =
      in.integer(in.member(h, "/head_motion", "used_frames"), "/head_motion/used_frames", 0, big);
  f.excluded_frames = in.indices(in.member(h, "/head_motion", "excluded_frames"),
                                 "/head_motion/excluded_frames", std::max(f.input_frames, 1));
  f.frames_without_markers = in.integer(in.member(h, "/head_motion", "frames_without_markers"),
                                        "/head_motion/frames_without_markers", 0, big);
  f.frames_only_rigid = in.integer(in.member(h, "/head_motion", "frames_only_rigid"),
                                   "/head_motion/frames_only_rigid", 0, big);
  f.residual_median_mm =
      in.number(in.member(h, "/head_motion", "residual_median_mm"), "/head_motion/residual_median_mm");
  f.residual_max_mm =
      in.number(in.member(h, "/head_motion", "residual_max_mm"), "/head_motion/residual_max_mm");
  if (h.contains("pose_smoothing_frames")) {  // optional: files written before pose smoothing lack them
    f.pose_smoothing_frames =
        in.integer(h["pose_smoothing_frames"], "/head_motion/pose_smoothing_frames", 0, big);
    f.smoothing_change_median_deg = in.number(in.member(h, "/head_motion", "smoothing_change_median_deg"),
                                              "/head_motion/smoothing_change_median_deg");
    f.smoothing_change_max_deg = in.number(in.member(h, "/head_motion", "smoothing_change_max_deg"),
                                           "/head_motion/smoothing_change_max_deg");
  }
}

// "pca" of sparse.json, for a model of q modes.
void read_pca_summary(const json& p, const Reader& in, int q, SparseModelFile& f) {
  const int big = 1 << 30;
  if (in.integer(in.member(p, "/pca", "modes"), "/pca/modes", 0, big) != q)
    in.fail("/pca/modes", "expected " + std::to_string(q) + " (the number of /modes)");
  const json& v = in.member(p, "/pca", "variance_target");
  f.variance_target = v.is_null() ? 0.0 : in.number(v, "/pca/variance_target");
  f.initialisation = in.string(in.member(p, "/pca", "initialisation"), "/pca/initialisation");
  f.initialisation_note =
      in.string(in.member(p, "/pca", "initialisation_note"), "/pca/initialisation_note");
  f.patterns = in.integer(in.member(p, "/pca", "patterns"), "/pca/patterns", 0, big);
  f.tolerance = in.number(in.member(p, "/pca", "tolerance"), "/pca/tolerance");
  f.max_iterations = in.integer(in.member(p, "/pca", "max_iterations"), "/pca/max_iterations", 0, big);
  f.iterations = in.integer(in.member(p, "/pca", "iterations"), "/pca/iterations", 0, big);
  f.stop_reason = in.string(in.member(p, "/pca", "stop_reason"), "/pca/stop_reason");
  f.stop_message = in.string(in.member(p, "/pca", "stop_message"), "/pca/stop_message");
  const json& log = in.array(in.member(p, "/pca", "log"), "/pca/log");
  for (size_t k = 0; k < log.size(); ++k) {
    const std::string w = "/pca/log/" + std::to_string(k);
    SparseModelFileIteration it;
    it.iteration = in.integer(in.member(log[k], w, "iteration"), w + "/iteration", 0, big);
    it.objective = in.number(in.member(log[k], w, "objective"), w + "/objective");
    it.rms_mm = in.number(in.member(log[k], w, "rms_mm"), w + "/rms_mm");
    it.relative_decrease = in.number(in.member(log[k], w, "relative_decrease"), w + "/relative_decrease");
    f.log.push_back(it);
  }
}

}  // namespace

SparseModelFile read_sparse_model_json(const std::filesystem::path& path) {
  const std::string text = read_file_bytes(path);
  const Reader in{path.string()};
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw file_error(path.string(), "byte " + std::to_string(e.byte), std::string("invalid JSON: ") + e.what());
  } catch (const json::exception& e) {  // out_of_range 406: a number beyond a double (found by tests/fuzz)
    throw file_error(path.string(), "a number", std::string("invalid JSON: ") + e.what());
  }
  if (!j.is_object()) in.fail("", "expected a JSON object");
  if (in.string(in.member(j, "", "format"), "/format") != kFormat)
    in.fail("/format", std::string("expected \"") + kFormat + "\"");
  const int version = in.integer(in.member(j, "", "version"), "/version", 0, 1 << 30);
  if (version != kVersion)
    in.fail("/version", "unsupported version " + std::to_string(version) + " (this program reads " +
                            std::to_string(kVersion) + ")");
  if (j.contains("units") && in.string(j["units"], "/units") != "mm") in.fail("/units", "expected \"mm\"");

  SparseModelFile f;
  f.model = sparse_model_from_json(j, in.file, "");
  const int q = f.model.mode_count();
  f.rigid_pattern = in.string(in.member(j, "", "rigid_pattern"), "/rigid_pattern");
  f.total_variance = in.number(in.member(j, "", "total_variance"), "/total_variance");
  read_head_motion(in.member(j, "", "head_motion"), in, f);
  f.dropped_markers = in.strings(in.member(j, "", "dropped_markers"), "/dropped_markers");
  read_pca_summary(in.member(j, "", "pca"), in, q, f);
  f.warnings = in.strings(in.member(j, "", "warnings"), "/warnings");
  return f;
}

}  // namespace dh
