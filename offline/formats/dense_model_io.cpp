#include "formats/dense_model_io.h"

#include "common/error.h"

namespace dh {

void write_dense_model_glb(const std::filesystem::path& path, const DenseModel&) {
  throw Error(path.string() + ": write_dense_model_glb is not written yet");
}
DenseModel read_dense_model_glb(const std::filesystem::path& path) {
  throw Error(path.string() + ": read_dense_model_glb is not written yet");
}

}  // namespace dh
