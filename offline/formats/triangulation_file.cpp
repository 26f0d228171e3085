#include "formats/triangulation_file.h"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "common/error.h"

namespace dh {

SparseTriangles read_triangulation_file(const std::filesystem::path& path,
                                        const std::vector<std::string>& labels) {
  std::ifstream in(path);
  if (!in) throw file_error(path.string(), "", "cannot open the triangulation file");
  std::map<std::string, int> by_label;
  for (size_t i = 0; i < labels.size(); ++i) by_label[labels[i]] = static_cast<int>(i);
  std::vector<std::array<int, 3>> tris;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream fields(line);
    std::vector<std::string> words;
    for (std::string w; fields >> w;) words.push_back(w);
    if (words.empty()) continue;
    const std::string place = "line " + std::to_string(line_no);
    if (words.size() != 3)
      throw file_error(path.string(), place,
                       "expected 3 marker labels or indices, found " + std::to_string(words.size()));
    std::array<int, 3> t{};
    for (int k = 0; k < 3; ++k) {
      if (auto it = by_label.find(words[k]); it != by_label.end()) {
        t[k] = it->second;
        continue;
      }
      char* end = nullptr;
      const long idx = std::strtol(words[k].c_str(), &end, 10);
      if (end == words[k].c_str() || *end != '\0')
        throw file_error(path.string(), place, "'" + words[k] + "' is neither a marker label nor an index");
      if (idx < 0 || idx >= static_cast<long>(labels.size()))
        throw file_error(
            path.string(), place,
            "marker index " + words[k] + " out of range 0.." + std::to_string(labels.size() - 1));
      t[k] = static_cast<int>(idx);
    }
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
      throw file_error(path.string(), place, "a triangle needs three different markers");
    tris.push_back(t);
  }
  if (tris.empty()) throw file_error(path.string(), "", "no triangles in the triangulation file");
  SparseTriangles f(static_cast<int>(tris.size()), 3);
  for (size_t i = 0; i < tris.size(); ++i) f.row(i) << tris[i][0], tris[i][1], tris[i][2];
  return f;
}

}  // namespace dh
