// A sparse triangulation file (`densehead build --triangulation`): one triangle per line, three marker labels
// or three 0-based marker indices, separated by spaces, tabs or commas; '#' starts a comment.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "common/sparse_model.h"

namespace dh {

// Throws dh::Error naming the file and line (an unknown label, an index out of range, a triangle with a
// repeated marker, a line without exactly three fields, no triangle at all).
SparseTriangles read_triangulation_file(const std::filesystem::path& path,
                                        const std::vector<std::string>& labels);

}  // namespace dh
