#include "synth/capture_track.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "synth/random.h"

namespace dh {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

std::vector<std::string_view> split_commas(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '"')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '"'))
    s.remove_suffix(1);
  return s;
}

// Empty field -> NaN; anything else must be a finite number.
float parse_value(std::string_view field, const std::string& file, int line, const std::string& column) {
  field = trim(field);
  if (field.empty()) return kNaN;
  double v = 0;
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
  if (ec != std::errc() || end != field.data() + field.size() || !std::isfinite(v))
    throw file_error(file, "line " + std::to_string(line),
                     "column " + column + ": expected a number, found '" + std::string(field) + "'");
  return static_cast<float>(v);
}

// "HH:MM:SS:FF" or "HH:MM:SS:FF.fff" -> seconds of the day (without the frames) and frames.
bool parse_timecode(std::string_view s, double& seconds, double& frames) {
  s = trim(s);
  int parts[3];
  for (int& p : parts) {
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), p);
    if (ec != std::errc() || end == s.data() + s.size() || *end != ':') return false;
    s.remove_prefix(static_cast<std::size_t>(end - s.data()) + 1);
  }
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), frames);
  if (ec != std::errc() || end != s.data() + s.size()) return false;
  seconds = parts[0] * 3600.0 + parts[1] * 60.0 + parts[2];
  return true;
}

// Cubic Hermite with Catmull-Rom tangents through (t_i, y_i), i = 0..n-1 (t strictly increasing).
class HermiteSpline {
 public:
  HermiteSpline(std::vector<double> t, std::vector<double> y) : t_(std::move(t)), y_(std::move(y)) {
    const std::size_t n = t_.size();
    m_.assign(n, 0.0);
    for (std::size_t i = 0; i < n && n > 1; ++i) {
      const std::size_t a = i == 0 ? 0 : i - 1, b = i + 1 == n ? n - 1 : i + 1;
      m_[i] = (y_[b] - y_[a]) / (t_[b] - t_[a]);
    }
  }
  bool empty() const { return t_.empty(); }
  double operator()(double x) const {
    if (t_.size() == 1 || x <= t_.front()) return y_.front();
    if (x >= t_.back()) return y_.back();
    const std::size_t k = static_cast<std::size_t>(std::upper_bound(t_.begin(), t_.end(), x) - t_.begin()) - 1;
    const double h = t_[k + 1] - t_[k], s = (x - t_[k]) / h, s2 = s * s, s3 = s2 * s;
    return (2 * s3 - 3 * s2 + 1) * y_[k] + (s3 - 2 * s2 + s) * h * m_[k] + (-2 * s3 + 3 * s2) * y_[k + 1] +
           (s3 - s2) * h * m_[k + 1];
  }

 private:
  std::vector<double> t_, y_, m_;
};

HermiteSpline channel_spline(const std::vector<double>& times, const Eigen::MatrixXf& values, int column) {
  std::vector<double> t, y;
  for (int r = 0; r < values.rows(); ++r)
    if (std::isfinite(values(r, column))) {
      t.push_back(times[r]);
      y.push_back(values(r, column));
    }
  return HermiteSpline(std::move(t), std::move(y));
}

}  // namespace

std::string arkit_name(const std::string& ict_shape) {
  std::string n = ict_shape;
  if (!n.empty()) n[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(n[0])));
  if (n.size() > 2 && n.ends_with("_L")) n = n.substr(0, n.size() - 2) + "Left";
  if (n.size() > 2 && n.ends_with("_R")) n = n.substr(0, n.size() - 2) + "Right";
  return n;
}

namespace {

std::vector<std::string_view> split_lines(std::string_view rest) {
  std::vector<std::string_view> lines;
  while (!rest.empty()) {
    const std::size_t nl = rest.find('\n');
    lines.push_back(rest.substr(0, nl));
    if (nl == std::string_view::npos) break;
    rest.remove_prefix(nl + 1);
  }
  return lines;
}

// The columns a Live Link Face CSV is read by: the header's names, Timecode, BlendShapeCount, one per ICT
// shape (its ARKit name; -1 when the capture lacks it) and the head's yaw, pitch, roll.
struct LiveLinkColumns {
  std::vector<std::string> header;
  int timecode = -1, count = -1;
  std::vector<int> shapes;
  int head[3] = {-1, -1, -1};
};

struct LiveLinkRow {
  double seconds, frames;
  int line;
};

// Row `i` of the file (0-based line index): its timecode, and the shape weights (clamped to [0, 1]; NaN
// where the row has none) followed by the head angles. Counts an empty row into cap.empty_rows.
LiveLinkRow read_live_link_row(std::string_view text, std::size_t i, const LiveLinkColumns& cols,
                               std::size_t shape_count, const std::string& file, std::vector<float>& v,
                               LiveLinkCapture& cap) {
  const int timecode = cols.timecode, count_column = cols.count;
  const std::vector<std::string>& header = cols.header;
  const int line = static_cast<int>(i) + 1;
  const auto fields = split_commas(text);
  LiveLinkRow row{0, 0, line};
  if (static_cast<int>(fields.size()) <= timecode ||
      !parse_timecode(fields[timecode], row.seconds, row.frames))
    throw file_error(file, "line " + std::to_string(line),
                     "expected a timecode HH:MM:SS:FF[.fff] in column Timecode");
  bool empty_row = count_column >= 0 && static_cast<int>(fields.size()) > count_column &&
                   trim(fields[count_column]) == "0";
  // A row that stops short (a file cut off while written) would pass for one whose shapes rest.
  if (!empty_row && fields.size() < header.size())
    throw file_error(file, "line " + std::to_string(line),
                     "expected " + std::to_string(header.size()) + " fields as the header has, got " +
                         std::to_string(fields.size()) + " (a row cut short?)");
  v.assign(shape_count + 3, kNaN);
  bool any = false;
  for (std::size_t k = 0; k < shape_count + 3; ++k) {
    const int c = k < shape_count ? cols.shapes[k] : cols.head[k - shape_count];
    if (c < 0) {
      if (k < shape_count) v[k] = 0.0f;  // a shape the capture does not have: weight 0
      continue;
    }
    if (empty_row || static_cast<int>(fields.size()) <= c) continue;
    v[k] = parse_value(fields[c], file, line, header[c]);
    if (k < shape_count && std::isfinite(v[k])) {
      any = true;
      v[k] = std::clamp(v[k], 0.0f, 1.0f);
    }
  }
  if (!any) {
    ++cap.empty_rows;
    for (std::size_t k = 0; k < shape_count; ++k) v[k] = kNaN;
  }
  return row;
}

// Capture times in seconds from the first row: the timecode's frame field at 60 Hz (Live Link counts it to
// 59) or, when it never passes 29, at 30 Hz; past midnight the day rolls over. Must increase.
std::vector<double> row_times(const std::vector<LiveLinkRow>& rows, double max_frames,
                              const std::string& file) {
  std::vector<double> times;
  const double frame_rate = max_frames >= 30.0 ? 60.0 : 30.0;
  double day = 0, previous = -1;
  for (const LiveLinkRow& r : rows) {
    double t = r.seconds + r.frames / frame_rate + day;
    if (previous >= 0 && t < previous - 43200.0) {  // past midnight
      day += 86400.0;
      t += 86400.0;
    }
    if (previous >= 0 && t <= previous)
      throw file_error(file, "line " + std::to_string(r.line), "Timecode does not increase");
    times.push_back(t);
    previous = t;
  }
  const double t0 = times.front();
  for (double& t : times) t -= t0;
  return times;
}

}  // namespace

LiveLinkCapture read_live_link_csv(const std::filesystem::path& path,
                                   const std::vector<std::string>& ict_shapes) {
  const std::string file = path.string();
  const std::string bytes = read_file_bytes(path);
  const std::vector<std::string_view> lines = split_lines(bytes);
  if (lines.empty() || trim(lines[0]).empty())
    throw file_error(file, "line 1", "expected a Live Link Face header (Timecode,BlendShapeCount,…)");
  LiveLinkColumns cols;
  std::vector<std::string>& header = cols.header;
  for (auto f : split_commas(lines[0])) header.emplace_back(trim(f));
  auto column_of = [&](const std::string& name) {
    for (std::size_t c = 0; c < header.size(); ++c)
      if (header[c] == name) return static_cast<int>(c);
    return -1;
  };
  cols.timecode = column_of("Timecode");
  if (cols.timecode < 0) throw file_error(file, "line 1", "expected a 'Timecode' column in the header");
  cols.count = column_of("BlendShapeCount");

  LiveLinkCapture cap;
  cap.name = path.stem().string();
  cap.shapes = ict_shapes;
  int matched = 0;
  for (const auto& s : ict_shapes) {
    cols.shapes.push_back(column_of(arkit_name(s)));
    if (cols.shapes.back() < 0)
      cap.unmatched_shapes.push_back(s);
    else
      ++matched;
  }
  if (matched == 0)
    throw file_error(file, "line 1",
                     "no ARKit mouth column (JawOpen, MouthFunnel, …) in the header: not a Live Link Face CSV?");
  cols.head[0] = column_of("HeadYaw");
  cols.head[1] = column_of("HeadPitch");
  cols.head[2] = column_of("HeadRoll");

  std::vector<LiveLinkRow> rows;
  std::vector<std::vector<float>> values;
  double max_frames = 0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    if (trim(lines[i]).empty()) continue;
    std::vector<float> v;
    rows.push_back(read_live_link_row(lines[i], i, cols, ict_shapes.size(), file, v, cap));
    max_frames = std::max(max_frames, rows.back().frames);
    values.push_back(std::move(v));
  }
  if (rows.size() - cap.empty_rows < 2)
    throw file_error(file, "", "expected at least 2 rows with weights, found " +
                                   std::to_string(rows.size() - cap.empty_rows));
  cap.times = row_times(rows, max_frames, file);
  const int S = static_cast<int>(ict_shapes.size());
  cap.weights.resize(static_cast<Eigen::Index>(rows.size()), S);
  cap.head.resize(static_cast<Eigen::Index>(rows.size()), 3);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (int k = 0; k < S; ++k) cap.weights(r, k) = values[r][k];
    for (int k = 0; k < 3; ++k) cap.head(r, k) = values[r][S + k];
  }
  return cap;
}

CaptureTrack resample_capture(const LiveLinkCapture& capture, const ResampleOptions& options) {
  if (!(options.rate_hz > 0)) throw Error("resample: rate must be > 0");
  if (options.repeat < 1)
    throw Error("resample: the capture must play at least once (repeat " + std::to_string(options.repeat) +
                ")");
  if (options.frames < 0)
    throw Error("resample: a frame count must not be negative (" + std::to_string(options.frames) +
                "; 0 keeps the capture's own length)");
  CaptureTrack track;
  track.rate_hz = options.rate_hz;
  track.shapes = capture.shapes;
  track.source_rows = static_cast<int>(capture.times.size());
  track.source_empty_rows = capture.empty_rows;
  const double duration = capture.times.empty() ? 0.0 : capture.times.back();
  track.source_duration_s = duration;
  const int natural = static_cast<int>(std::floor(duration * options.rate_hz + 1e-9)) + 1;
  const int T = options.frames > 0 ? options.frames : natural * options.repeat;
  const int S = static_cast<int>(capture.shapes.size());

  std::vector<HermiteSpline> weight_splines, head_splines;
  for (int k = 0; k < S; ++k) weight_splines.push_back(channel_spline(capture.times, capture.weights, k));
  for (int k = 0; k < 3; ++k) head_splines.push_back(channel_spline(capture.times, capture.head, k));

  track.weights.resize(T, S);
  track.head_angles.resize(T, 3);
  for (int j = 0; j < T; ++j) {
    double u = duration > 0 ? std::fmod(j / options.rate_hz, 2.0 * duration) : 0.0;
    if (u > duration) u = 2.0 * duration - u;  // ping-pong: continuous at the turns
    for (int k = 0; k < S; ++k)
      track.weights(j, k) =
          weight_splines[k].empty() ? 0.0f : static_cast<float>(std::clamp(weight_splines[k](u), 0.0, 1.0));
    for (int k = 0; k < 3; ++k)
      track.head_angles(j, k) = head_splines[k].empty() ? 0.0f : static_cast<float>(head_splines[k](u));
  }
  return track;
}

HeadMotion synthesize_head_motion(const CaptureTrack& track, const HeadMotionOptions& options) {
  const int T = track.frame_count();
  HeadMotion motion;
  motion.rotation.resize(T);
  motion.translation.resize(T);
  motion.yaw_rad.resize(T);
  Rng rng(options.seed, "head motion");

  // Smooth random signal with unit RMS: a few sinusoids at slow, head-like frequencies.
  auto smooth_signal = [&](Eigen::VectorXd& out) {
    constexpr int kTerms = 4;
    double f[kTerms], phase[kTerms], a[kTerms], power = 0;
    for (int i = 0; i < kTerms; ++i) {
      f[i] = options.speed * rng.uniform(0.03, 0.4);
      phase[i] = rng.uniform(0, 2 * std::numbers::pi);
      a[i] = rng.uniform(0.5, 1.0);
      power += a[i] * a[i] / 2;
    }
    out.resize(T);
    for (int j = 0; j < T; ++j) {
      const double t = j / track.rate_hz;
      double s = 0;
      for (int i = 0; i < kTerms; ++i) s += a[i] * std::sin(2 * std::numbers::pi * f[i] * t + phase[i]);
      out[j] = s / std::sqrt(power);
    }
  };

  double max_abs_capture = 0;
  for (int j = 0; j < T; ++j) max_abs_capture = std::max<double>(max_abs_capture, track.head_angles.row(j).cwiseAbs().maxCoeff());
  motion.from_capture = max_abs_capture > 1e-4;

  Eigen::VectorXd angle[3], shift[3];
  if (motion.from_capture) {
    const double limit = options.max_capture_angle_deg * std::numbers::pi / 180.0;
    const double scale = max_abs_capture > limit ? limit / max_abs_capture : 1.0;
    for (int k = 0; k < 3; ++k) angle[k] = track.head_angles.col(k).cast<double>() * scale;
  } else {
    const double rms[3] = {options.yaw_rms_deg, options.pitch_rms_deg, options.roll_rms_deg};
    for (int k = 0; k < 3; ++k) {
      smooth_signal(angle[k]);
      angle[k] *= rms[k] * std::numbers::pi / 180.0;
    }
    // A slight nod with the jaw (low-passed over ~0.3 s), as talkers do.
    const int jaw = [&] {
      for (int k = 0; k < static_cast<int>(track.shapes.size()); ++k)
        if (track.shapes[k] == "jawOpen") return k;
      return -1;
    }();
    if (jaw >= 0 && T > 0) {
      const double alpha = 1.0 - std::exp(-1.0 / (0.3 * track.rate_hz));
      double low = track.weights(0, jaw), mean = track.weights.col(jaw).cast<double>().mean();
      for (int j = 0; j < T; ++j) {
        low += alpha * (track.weights(j, jaw) - low);
        angle[1][j] += (low - mean) * 1.5 * std::numbers::pi / 180.0;
      }
    }
  }
  for (int k = 0; k < 3; ++k) {
    smooth_signal(shift[k]);
    shift[k] *= options.translation_rms_mm[k];
  }
  for (int j = 0; j < T; ++j) {
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(angle[0][j], Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(angle[1][j], Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(angle[2][j], Eigen::Vector3d::UnitZ()))
                                  .toRotationMatrix();
    const Eigen::Vector3d d(shift[0][j], shift[1][j], shift[2][j]);
    motion.rotation[j] = R;
    motion.translation[j] = options.pivot_mm + options.placement_mm + d - R * options.pivot_mm;
    motion.yaw_rad[j] = angle[0][j];
    for (int k = 0; k < 3; ++k)
      motion.max_angle_deg = std::max(motion.max_angle_deg, std::abs(angle[k][j]) * 180.0 / std::numbers::pi);
    motion.max_translation_mm = std::max(motion.max_translation_mm, d.norm());
  }
  return motion;
}

}  // namespace dh
