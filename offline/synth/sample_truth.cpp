#include "synth/sample_truth.h"

#include <bit>
#include <cstring>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "synth/sample_dataset.h"

namespace dh {

namespace fs = std::filesystem;
using nlohmann::json;

static_assert(std::endian::native == std::endian::little, "truth arrays are little-endian");

namespace {

template <typename T>
const char* dtype_name();
template <> const char* dtype_name<float>() { return "float32"; }
template <> const char* dtype_name<double>() { return "float64"; }
template <> const char* dtype_name<std::int32_t>() { return "int32"; }
template <> const char* dtype_name<std::uint8_t>() { return "uint8"; }

template <typename T>
json write_array(const fs::path& truth_dir, const std::string& file, const T* data, std::vector<long> shape) {
  std::size_t n = 1;
  for (long s : shape) n *= static_cast<std::size_t>(s);
  write_file_atomic(truth_dir / file, std::span<const std::byte>(reinterpret_cast<const std::byte*>(data), n * sizeof(T)));
  return json{{"file", file}, {"dtype", dtype_name<T>()}, {"shape", shape}};
}

template <typename T>
std::vector<T> read_array(const fs::path& truth_dir, const json& desc, const std::string& what,
                          const std::vector<long>& expected_shape) {
  const std::string index = (truth_dir / "truth.json").string();
  if (!desc.is_object() || !desc.contains("file") || !desc.contains("dtype") || !desc.contains("shape"))
    throw file_error(index, what, "expected {file, dtype, shape}");
  if (desc["dtype"].get<std::string>() != dtype_name<T>())
    throw file_error(index, what, std::string("expected dtype ") + dtype_name<T>() + ", found " +
                                      desc["dtype"].get<std::string>());
  const auto shape = desc["shape"].get<std::vector<long>>();
  if (shape != expected_shape) {
    std::string e, f;
    for (long s : expected_shape) e += (e.empty() ? "" : ", ") + std::to_string(s);
    for (long s : shape) f += (f.empty() ? "" : ", ") + std::to_string(s);
    throw file_error(index, what, "expected shape [" + e + "], found [" + f + "]");
  }
  std::size_t n = 1;
  for (long s : shape) n *= static_cast<std::size_t>(s);
  const fs::path path = truth_dir / desc["file"].get<std::string>();
  const std::string bytes = read_file_bytes(path);
  if (bytes.size() != n * sizeof(T))
    throw file_error(path.string(), "", "expected " + std::to_string(n * sizeof(T)) + " bytes (" + what + "), found " +
                                            std::to_string(bytes.size()));
  std::vector<T> out(n);
  if (n) std::memcpy(out.data(), bytes.data(), bytes.size());
  return out;
}

json matrix_json(const Eigen::Matrix3d& m) {
  return json::array({{m(0, 0), m(0, 1), m(0, 2)}, {m(1, 0), m(1, 1), m(1, 2)}, {m(2, 0), m(2, 1), m(2, 2)}});
}

}  // namespace

namespace {

// The per-frame arrays (marker positions, observed mask, shape weights, head poses), written beside
// truth.json.
json write_frame_arrays(const fs::path& truth, const SampleDataset& d) {
  const long T = d.markers.frame_count(), N = d.markers.marker_count(), S = d.face.shape_count();
  json arrays;
  arrays["marker_positions_head"] = write_array(truth, "marker_positions_head.bin", d.markers_head.data(), {T, N, 3});
  arrays["marker_positions_capture"] =
      write_array(truth, "marker_positions_capture.bin", d.markers_capture.data(), {T, N, 3});
  arrays["observed"] = write_array(truth, "observed.bin", d.markers.observed.data(), {T, N});
  arrays["weights"] = write_array(truth, "weights.bin", d.track.weights.data(), {T, S});
  std::vector<double> rot(9 * T), tr(3 * T);
  for (long t = 0; t < T; ++t) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) rot[9 * t + 3 * r + c] = d.head.rotation[t](r, c);
      tr[3 * t + r] = d.head.translation[t][r];
    }
  }
  arrays["head_rotation"] = write_array(truth, "head_rotation.bin", rot.data(), {T, 3, 3});
  arrays["head_translation"] = write_array(truth, "head_translation.bin", tr.data(), {T, 3});
  return arrays;
}

// Per scan: its ground truth (rigid transform, weights) and the arrays of its vertices' true locations.
json write_scan_truths(const fs::path& truth, const SampleDataset& d) {
  json scans = json::array();
  for (std::size_t i = 0; i < d.scans.size(); ++i) {
    const SynthScan& s = d.scans[i];
    const long V = s.mesh.vertex_count();
    json a;
    a["triangles"] = write_array(truth, "scans/" + s.label + "_triangles.bin", s.location_triangles.data(), {V});
    a["barycentrics"] =
        write_array(truth, "scans/" + s.label + "_barycentrics.bin", s.location_barycentrics.data(), {V, 3});
    a["true_positions"] =
        write_array(truth, "scans/" + s.label + "_true_positions.bin", s.true_positions.data(), {V, 3});
    scans.push_back({{"label", s.label},
                     {"description", d.scan_descriptions[i]},
                     {"file", "scans/" + s.label + ".ply"},
                     {"weights", s.weights},
                     {"rotation", matrix_json(s.rotation)},
                     {"translation", {s.translation.x(), s.translation.y(), s.translation.z()}},
                     {"units_per_mm", s.units_per_mm},
                     {"vertex_count", V},
                     {"triangle_count", s.mesh.triangle_count()},
                     {"splits", s.splits},
                     {"holes", s.holes},
                     {"arrays", a}});
  }
  return scans;
}

json statistics_json(const SampleStatistics& st) {
  return {{"always_fraction", st.always_fraction},
          {"partly_fraction", st.partly_fraction},
          {"rarely_fraction", st.rarely_fraction},
          {"other_fraction", st.other_fraction},
          {"missing_fraction", st.missing_fraction},
          {"lip_share_of_missing", st.lip_share_of_missing},
          {"mouth_correlation", st.mouth_correlation},
          {"marker_noise_rms_mm", st.marker_noise_rms_mm},
          {"scan_noise_rms_mm", st.scan_noise_rms_mm},
          {"head_marker_max_motion_mm", st.head_marker_max_motion_mm},
          {"head_rotation_noise_deg", st.head_rotation_noise_deg},
          {"scan_vertex_counts", st.scan_vertex_counts}};
}

}  // namespace

void write_sample_truth(const fs::path& dir, const SampleDataset& d) {
  const fs::path truth = dir / "truth";
  std::error_code ec;
  fs::create_directories(truth / "scans", ec);
  const long T = d.markers.frame_count(), N = d.markers.marker_count();
  write_face_basis(truth / "face_basis.bin", d.face);

  json j;
  j["format"] = "densehead-sample-truth";
  j["version"] = 1;
  j["units"] = "mm";
  j["seed"] = d.options.seed;
  j["capture"] = d.capture_name;
  j["rate_hz"] = d.options.rate_hz;
  j["frames"] = T;
  j["face"] = {{"file", "face_basis.bin"},
               {"vertex_count", d.face.vertex_count()},
               {"triangle_count", d.face.triangle_count()},
               {"shape_names", d.face.shape_names}};
  std::vector<std::string> regions, buckets;
  json bary = json::array();
  for (int i = 0; i < N; ++i) {
    regions.push_back(region_name(d.layout.regions[i]));
    const VisibilityBucket b = d.occlusion.buckets[i];
    buckets.push_back(b == VisibilityBucket::Always   ? "always"
                      : b == VisibilityBucket::Partly ? "partly"
                                                      : "rarely");
    bary.push_back({d.layout.barycentrics(i, 0), d.layout.barycentrics(i, 1), d.layout.barycentrics(i, 2)});
  }
  j["markers"] = {
      {"labels", d.layout.labels},
      {"regions", regions},
      {"triangles", d.layout.triangles},
      {"barycentrics", bary},
      {"buckets", buckets},
      {"target_rates", std::vector<double>(d.occlusion.target_rate.data(),
                                           d.occlusion.target_rate.data() + d.occlusion.target_rate.size())}};
  j["noise"] = {{"marker_sigma_mm", d.options.marker_noise_mm}, {"scan_sigma_mm", d.options.scan_noise_mm}};
  j["head_motion"] = {{"from_capture", d.head.from_capture},
                      {"max_angle_deg", d.head.max_angle_deg},
                      {"max_translation_mm", d.head.max_translation_mm},
                      {"convention", "capture = R_t * head + t_t"}};

  j["arrays"] = write_frame_arrays(truth, d);
  j["scans"] = write_scan_truths(truth, d);
  j["statistics"] = statistics_json(d.stats);
  write_file_atomic(truth / "truth.json", j.dump(1) + "\n");
}

const ScanTruth* SampleTruth::scan(const std::string& label) const {
  for (const auto& s : scans)
    if (s.label == label) return &s;
  return nullptr;
}

std::vector<int> SampleTruth::lip_markers() const {
  std::vector<int> lips;
  for (int i = 0; i < marker_count(); ++i)
    if (regions[i].starts_with("lip")) lips.push_back(i);
  return lips;
}

RowMatrixX3f SampleTruth::dense_frame(int t) const {
  return face.deformed(std::span<const float>(weights.row(t).data(), static_cast<std::size_t>(weights.cols())));
}

RowMatrixX3f SampleTruth::dense_shape(const std::vector<float>& w) const { return face.deformed(w); }

namespace {

// One entry of truth.json's "scans", its arrays read and checked against the face (S shapes).
ScanTruth read_scan_truth(const json& js, const fs::path& dir, const fs::path& truth_dir,
                          const std::string& index, const FaceBasis& face) {
  const long S = face.shape_count();
  ScanTruth scan;
  scan.label = js.at("label").get<std::string>();
  scan.file = dir / js.at("file").get<std::string>();
  scan.weights = js.at("weights").get<std::vector<float>>();
  if (static_cast<long>(scan.weights.size()) != S)
    throw file_error(index, "scans." + scan.label + ".weights", "expected " + std::to_string(S) + " weights");
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) scan.rotation(r, c) = js.at("rotation").at(r).at(c).get<double>();
    scan.translation[r] = js.at("translation").at(r).get<double>();
  }
  scan.units_per_mm = js.value("units_per_mm", 1.0);
  const long V = js.at("vertex_count").get<long>();
  const auto& sa = js.at("arrays");
  scan.location_triangles =
      read_array<std::int32_t>(truth_dir, sa.at("triangles"), scan.label + " triangles", {V});
  for (int f : scan.location_triangles)
    if (f < 0 || f >= face.triangle_count())
      throw file_error(index, "scans." + scan.label, "location triangle out of range");
  auto b = read_array<float>(truth_dir, sa.at("barycentrics"), scan.label + " barycentrics", {V, 3});
  scan.location_barycentrics.resize(V, 3);
  if (V) std::memcpy(scan.location_barycentrics.data(), b.data(), b.size() * sizeof(float));
  auto p = read_array<float>(truth_dir, sa.at("true_positions"), scan.label + " true_positions", {V, 3});
  scan.true_positions.resize(V, 3);
  if (V) std::memcpy(scan.true_positions.data(), p.data(), p.size() * sizeof(float));
  return scan;
}

// The per-frame arrays of truth.json's "arrays": T frames, N markers, S shapes.
void read_frame_arrays(const json& a, const fs::path& truth_dir, long T, long N, long S, SampleTruth& s) {
  auto to_matrix = [](std::vector<float> v, long rows, long cols) {
    RowMatrixXf x(rows, cols);
    if (!v.empty()) std::memcpy(x.data(), v.data(), v.size() * sizeof(float));
    return x;
  };
  s.positions_head = to_matrix(
      read_array<float>(truth_dir, a.at("marker_positions_head"), "marker_positions_head", {T, N, 3}), T,
      3 * N);
  s.positions_capture = to_matrix(
      read_array<float>(truth_dir, a.at("marker_positions_capture"), "marker_positions_capture", {T, N, 3}),
      T, 3 * N);
  s.weights = to_matrix(read_array<float>(truth_dir, a.at("weights"), "weights", {T, S}), T, S);
  const auto obs = read_array<std::uint8_t>(truth_dir, a.at("observed"), "observed", {T, N});
  s.observed.resize(T, N);
  if (!obs.empty()) std::memcpy(s.observed.data(), obs.data(), obs.size());
  const auto rot = read_array<double>(truth_dir, a.at("head_rotation"), "head_rotation", {T, 3, 3});
  const auto tr = read_array<double>(truth_dir, a.at("head_translation"), "head_translation", {T, 3});
  s.head_rotation.resize(T);
  s.head_translation.resize(T);
  for (long t = 0; t < T; ++t) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) s.head_rotation[t](r, c) = rot[9 * t + 3 * r + c];
    s.head_translation[t] = Eigen::Vector3d(tr[3 * t], tr[3 * t + 1], tr[3 * t + 2]);
  }
}

}  // namespace

SampleTruth load_sample_truth(const fs::path& dir) {
  const fs::path truth_dir = dir / "truth";
  const std::string index = (truth_dir / "truth.json").string();
  json j;
  try {
    j = json::parse(read_file_bytes(truth_dir / "truth.json"));
  } catch (const json::parse_error& e) {
    throw file_error(index, "byte " + std::to_string(e.byte), std::string("not valid JSON: ") + e.what());
  }
  try {
    if (j.value("format", "") != "densehead-sample-truth")
      throw file_error(index, "format", "expected \"densehead-sample-truth\"");
    SampleTruth s;
    s.dir = dir;
    s.seed = j.at("seed").get<std::uint64_t>();
    s.capture = j.at("capture").get<std::string>();
    s.rate_hz = j.at("rate_hz").get<double>();
    s.marker_noise_mm = j.at("noise").at("marker_sigma_mm").get<double>();
    s.scan_noise_mm = j.at("noise").at("scan_sigma_mm").get<double>();
    s.face = load_face_basis(truth_dir / j.at("face").at("file").get<std::string>());
    const long T = j.at("frames").get<long>();
    const auto& m = j.at("markers");
    s.labels = m.at("labels").get<std::vector<std::string>>();
    s.regions = m.at("regions").get<std::vector<std::string>>();
    s.marker_triangles = m.at("triangles").get<std::vector<int>>();
    const long N = static_cast<long>(s.labels.size()), S = s.face.shape_count();
    if (static_cast<long>(s.regions.size()) != N || static_cast<long>(s.marker_triangles.size()) != N ||
        static_cast<long>(m.at("barycentrics").size()) != N)
      throw file_error(index, "markers", "labels, regions, triangles and barycentrics differ in length");
    s.marker_barycentrics.resize(N, 3);
    for (long i = 0; i < N; ++i)
      for (int k = 0; k < 3; ++k) s.marker_barycentrics(i, k) = m.at("barycentrics")[i].at(k).get<float>();
    for (int f : s.marker_triangles)
      if (f < 0 || f >= s.face.triangle_count()) throw file_error(index, "markers.triangles", "index out of range");
    read_frame_arrays(j.at("arrays"), truth_dir, T, N, S, s);
    for (const auto& js : j.at("scans"))
      s.scans.push_back(read_scan_truth(js, dir, truth_dir, index, s.face));
    return s;
  } catch (const json::exception& e) {
    throw file_error(index, "", std::string("unexpected content: ") + e.what());
  }
}

}  // namespace dh
