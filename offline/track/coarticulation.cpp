// Cohen, M. M. & Massaro, D. W. (1993), "Modeling coarticulation in synthetic visual speech", in Models and
// Techniques in Computer Animation: dominance functions blended per frame (formula in coarticulation.h).
#include "track/coarticulation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "common/error.h"

namespace dh {

namespace {

struct Segment {
  double start, end;
  int cls;                     // index into the table's classes
  std::string label;           // as in the timeline ("" = silence)
  double left = 0, right = 0;  // support: where D ≥ 1e-9 α
};

// The timeline as contiguous segments from `begin`: gaps filled with silence, long silences cut in pieces.
std::vector<Segment> segments_of(const PhonemeTimeline& timeline, const VisemeTable& table, double begin,
                                 double end, double piece, std::map<std::string, int>& unknown) {
  std::vector<Segment> out;
  auto silence = [&](double a, double b) {
    const int n = std::max(1, static_cast<int>(std::round((b - a) / piece)));
    for (int k = 0; k < n; ++k)
      out.push_back({a + (b - a) * k / n, a + (b - a) * (k + 1) / n, table.silence, ""});
  };
  double t = begin;
  for (const PhonemeInterval& iv : timeline.intervals) {
    if (iv.start > t + 1e-9) silence(t, iv.start);
    int cls = table.class_of(iv.label);
    if (cls < 0) ++unknown[iv.label], cls = table.silence;
    if (cls == table.silence)
      silence(iv.start, iv.end);
    else
      out.push_back({iv.start, iv.end, cls, iv.label});
    t = iv.end;
  }
  if (end > t + 1e-9) silence(t, end);
  for (Segment& s : out) {
    const VisemeClass& c = table.classes[size_t(s.cls)];
    const double hold = c.hold * 0.5 * (s.end - s.start), centre = 0.5 * (s.start + s.end);
    const double log_range = std::log(1e9);  // D/α = 1e-9 at a^c·θ = ln 1e9
    auto radius = [&](double theta) {
      return theta > 0 ? std::pow(log_range / theta, 1.0 / c.exponent)
                       : std::numeric_limits<double>::infinity();
    };
    s.left = centre - hold - radius(c.theta_before);
    s.right = centre + hold + radius(c.theta_after);
  }
  return out;
}

// log D_s(t) (formula in coarticulation.h).
double log_dominance(const Segment& s, const VisemeClass& c, double t) {
  const double tau = 0.5 * (s.start + s.end) - t;
  const double a = std::max(0.0, std::abs(tau) - c.hold * 0.5 * (s.end - s.start));
  return std::log(c.dominance) - (tau >= 0 ? c.theta_before : c.theta_after) * std::pow(a, c.exponent);
}

}  // namespace

std::vector<Eigen::VectorXd> class_targets(
    const VisemeTable& table, const std::vector<std::pair<std::string, Eigen::VectorXd>>& visemes,
    const std::string& model_name) {
  std::vector<Eigen::VectorXd> targets;
  for (const VisemeClass& c : table.classes) {
    const auto it =
        std::find_if(visemes.begin(), visemes.end(), [&](const auto& v) { return v.first == c.viseme; });
    if (it == visemes.end()) {
      std::string have;
      for (const auto& v : visemes) have += (have.empty() ? "" : " ") + v.first;
      throw file_error(table.source, "line " + std::to_string(c.line),
                       "class '" + c.name + "' uses viseme '" + c.viseme + "', which " + model_name +
                           " does not have (its visemes: " + (have.empty() ? "none" : have) + ")");
    }
    targets.push_back(it->second);
  }
  return targets;
}

CoarticulationResult coarticulate(const PhonemeTimeline& timeline, const VisemeTable& table,
                                  const std::vector<Eigen::VectorXd>& targets,
                                  const std::vector<std::string>& mode_names,
                                  const CoarticulationOptions& options) {
  const double begin = std::min(0.0, timeline.intervals.front().start);
  const double end = std::max(timeline_end(timeline), options.end_time);
  std::map<std::string, int> unknown;
  const std::vector<Segment> segments =
      segments_of(timeline, table, begin, end, options.silence_piece, unknown);
  const int q = static_cast<int>(mode_names.size());
  const int frames = static_cast<int>(std::floor((end - begin) * options.rate_hz + 1e-9)) + 1;

  CoarticulationResult result;
  Track& track = result.track;
  track.mode_names = mode_names;
  track.rate_hz = options.rate_hz;
  track.times.resize(frames);
  track.coefficients.resize(frames, q);
  track.phonemes.resize(size_t(frames));

  // Segments enter the active set in the order of their support's left end and leave past its right end.
  std::vector<int> by_left(segments.size());
  for (size_t i = 0; i < segments.size(); ++i) by_left[i] = int(i);
  std::sort(by_left.begin(), by_left.end(),
            [&](int a, int b) { return segments[size_t(a)].left < segments[size_t(b)].left; });
  std::vector<int> active;
  std::vector<char> is_active(segments.size(), 0);
  std::vector<double> logs;
  size_t next = 0, current = 0;  // current: the segment containing t
  Eigen::VectorXd f(q);
  for (int i = 0; i < frames; ++i) {
    const double t = begin + i / options.rate_hz;
    track.times[i] = t;
    auto enter = [&](int s) {
      if (!is_active[size_t(s)]) active.push_back(s), is_active[size_t(s)] = 1;
    };
    for (; next < by_left.size() && segments[size_t(by_left[next])].left <= t; ++next) enter(by_left[next]);
    while (current + 1 < segments.size() && segments[current].end <= t) ++current;
    std::erase_if(active, [&](int s) {
      const bool gone = segments[size_t(s)].right < t && size_t(s) != current;
      if (gone) is_active[size_t(s)] = 0;
      return gone;
    });
    enter(int(current));
    logs.resize(active.size());
    double top = -std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < active.size(); ++k) {
      const Segment& s = segments[size_t(active[k])];
      logs[k] = log_dominance(s, table.classes[size_t(s.cls)], t);
      top = std::max(top, logs[k]);
    }
    f.setZero();
    double sum = 0;
    for (size_t k = 0; k < active.size(); ++k) {
      const double w = std::exp(logs[k] - top);
      f += w * targets[size_t(segments[size_t(active[k])].cls)];
      sum += w;
    }
    track.coefficients.row(i) = (f / sum).cast<float>().transpose();
    track.phonemes[size_t(i)] = segments[current].label;
  }
  for (const auto& [symbol, count] : unknown) result.unknown.emplace_back(symbol, count);
  return result;
}

}  // namespace dh
