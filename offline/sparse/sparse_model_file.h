// The sparse stage's result and sparse.json (formats/sparse_model_json.h), both ways: `densehead sparse`
// writes the file from a result, `densehead build --sparse` takes the result back from the file instead of
// running the stage again.
#pragma once

#include "formats/sparse_model_json.h"
#include "sparse/sparse_modes.h"

namespace dh {

SparseModelFile make_sparse_model_file(const SparseModesResult& result, const SparseModesOptions& options);

// What sparse.json keeps of a result: the model, the head-motion and PCA summaries, the warnings, the
// frames used (all but the excluded ones). Not kept, so empty: the per-frame head poses and residuals, the
// head's rigid markers (input indices), the per-frame coefficients, the kept markers' input indices, the
// timings.
SparseModesResult sparse_modes_from_file(const SparseModelFile& file);

}  // namespace dh
