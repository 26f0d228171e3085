// What `densehead build` tells the user: report.json (every diagnostic), a short stdout summary, and a
// self-contained report.html with inline SVG plots (EM objective per iteration; the markers in a frontal
// view coloured by observation rate, like the paper's Fig. 2; explained variance per mode; per-viseme
// errors).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "dense/build_model.h"

namespace dh {

// The model measured against a known truth (`build --truth`, truth_comparison.h), for the reports.
struct TruthReport {
  std::string source;                    // the dataset's folder
  CorrespondenceReport correspondence;
  long off_the_scans = 0;                // perfect-transfer points where a scan has no skin
  double frame_fit_rms_mm = 0;           // the truth's head frame fitted onto the build's (markers' RMS)
};

// truth: optional; when given, report.json's "truth", a section of report.html and lines of the summary.
nlohmann::json build_report_json(const BuildResult& result, const TruthReport* truth = nullptr);
std::string build_report_html(const BuildResult& result, const TruthReport* truth = nullptr);
std::string build_summary(const BuildResult& result, const TruthReport* truth = nullptr);

}  // namespace dh
