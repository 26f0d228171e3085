// What `densehead build` tells the user: report.json (every diagnostic), a short stdout summary, and a
// self-contained report.html with inline SVG plots (EM objective per iteration; the markers in a frontal
// view coloured by observation rate, like the paper's Fig. 2; explained variance per mode; per-viseme
// errors).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "dense/build_model.h"

namespace dh {

nlohmann::json build_report_json(const BuildResult& result);
std::string build_report_html(const BuildResult& result);
std::string build_summary(const BuildResult& result);

}  // namespace dh
