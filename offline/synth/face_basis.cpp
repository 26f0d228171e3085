#include "synth/face_basis.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "common/atomic_file.h"
#include "common/error.h"

namespace dh {

namespace {

constexpr char kMagic[8] = {'D', 'H', 'F', 'A', 'C', 'E', '0', '1'};
constexpr int kNameBytes = 32;

class Reader {
 public:
  Reader(const std::string& bytes, std::string file) : bytes_(bytes), file_(std::move(file)) {}
  void read(void* out, std::size_t n, const char* what) {
    if (n > bytes_.size() - pos_)
      throw file_error(file_, "byte " + std::to_string(pos_),
                       std::string("file ends early: expected ") + what + " (" + std::to_string(n) + " bytes)");
    std::memcpy(out, bytes_.data() + pos_, n);
    pos_ += n;
  }
  std::uint32_t u32(const char* what) {
    std::uint8_t b[4];
    read(b, 4, what);
    return b[0] | (b[1] << 8) | (b[2] << 16) | (std::uint32_t(b[3]) << 24);
  }
  std::size_t pos() const { return pos_; }
  std::size_t remaining() const { return bytes_.size() - pos_; }

 private:
  const std::string& bytes_;
  std::string file_;
  std::size_t pos_ = 0;
};

static_assert(std::endian::native == std::endian::little, "the asset reader assumes a little-endian host");

}  // namespace

int FaceBasis::shape_index(const std::string& name) const {
  for (int k = 0; k < shape_count(); ++k)
    if (shape_names[k] == name) return k;
  return -1;
}

RowMatrixX3f FaceBasis::deformed(std::span<const float> weights) const {
  RowMatrixX3f x = neutral;
  for (int k = 0; k < shape_count() && k < static_cast<int>(weights.size()); ++k)
    if (weights[k] != 0.0f) x += weights[k] * deltas[k];
  return x;
}

Eigen::Vector3f FaceBasis::surface_point(const RowMatrixX3f& vertices, int triangle,
                                         const Eigen::Vector3f& bary) const {
  Eigen::Vector3f p = Eigen::Vector3f::Zero();
  for (int j = 0; j < 3; ++j) p += bary[j] * vertices.row(triangles(triangle, j)).transpose();
  return p;
}

Eigen::Vector2f FaceBasis::surface_uv(int triangle, const Eigen::Vector3f& bary) const {
  Eigen::Vector2f uv = Eigen::Vector2f::Zero();
  for (int j = 0; j < 3; ++j) uv += bary[j] * corner_uvs.row(3 * triangle + j).transpose();
  return uv;
}

Eigen::VectorXf FaceBasis::max_displacement() const {
  Eigen::VectorXf m = Eigen::VectorXf::Zero(vertex_count());
  for (const auto& d : deltas) m = m.cwiseMax(d.rowwise().norm());
  return m;
}

FaceBasis load_face_basis(const std::filesystem::path& path) {
  const std::string bytes = read_file_bytes(path);
  const std::string file = path.string();
  Reader in(bytes, file);
  char magic[8];
  in.read(magic, 8, "magic 'DHFACE01'");
  if (std::memcmp(magic, kMagic, 8) != 0)
    throw file_error(file, "byte 0", "wrong magic: expected 'DHFACE01' (an ICT face basis from make_assets.py)");
  const std::uint32_t v = in.u32("vertex count"), f = in.u32("triangle count"), s = in.u32("shape count");
  in.u32("reserved word");
  // Refuse counts the file cannot hold before allocating anything.
  const std::uint64_t need = std::uint64_t(s) * kNameBytes + 12ull * v + 12ull * f + 24ull * f + 12ull * v * s;
  if (v == 0 || f == 0 || v > (1u << 24) || f > (1u << 25) || s > 1024 || need != in.remaining())
    throw file_error(file, "byte 8",
                     "counts V=" + std::to_string(v) + " F=" + std::to_string(f) + " S=" + std::to_string(s) +
                         " need " + std::to_string(need) + " bytes of data but the file has " +
                         std::to_string(in.remaining()));
  FaceBasis face;
  for (std::uint32_t k = 0; k < s; ++k) {
    char name[kNameBytes + 1] = {};
    in.read(name, kNameBytes, "shape name");
    face.shape_names.emplace_back(name);
  }
  face.neutral.resize(v, 3);
  in.read(face.neutral.data(), 12ull * v, "neutral positions");
  face.triangles.resize(f, 3);
  const std::size_t tri_at = in.pos();
  in.read(face.triangles.data(), 12ull * f, "triangles");
  face.corner_uvs.resize(3 * f, 2);
  in.read(face.corner_uvs.data(), 24ull * f, "corner UVs");
  face.deltas.resize(s);
  for (auto& d : face.deltas) {
    d.resize(v, 3);
    in.read(d.data(), 12ull * v, "shape deltas");
  }
  if (!face.neutral.allFinite())
    throw file_error(file, "neutral positions", "non-finite coordinate");
  for (const auto& d : face.deltas)
    if (!d.allFinite()) throw file_error(file, "shape deltas", "non-finite coordinate");
  for (Eigen::Index i = 0; i < face.triangles.size(); ++i)
    if (face.triangles.data()[i] < 0 || face.triangles.data()[i] >= static_cast<std::int32_t>(v))
      throw file_error(file, "byte " + std::to_string(tri_at + 4 * i),
                       "triangle index " + std::to_string(face.triangles.data()[i]) + " out of range [0, " +
                           std::to_string(v) + ")");
  return face;
}

void write_face_basis(const std::filesystem::path& path, const FaceBasis& face) {
  std::string out(kMagic, 8);
  auto u32 = [&](std::uint32_t x) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((x >> (8 * i)) & 0xFF));
  };
  auto raw = [&](const void* p, std::size_t n) { out.append(static_cast<const char*>(p), n); };
  u32(face.vertex_count());
  u32(face.triangle_count());
  u32(face.shape_count());
  u32(0);
  for (const auto& name : face.shape_names) {
    std::string padded = name.substr(0, kNameBytes - 1);
    padded.resize(kNameBytes, '\0');
    out += padded;
  }
  raw(face.neutral.data(), 12ull * face.vertex_count());
  raw(face.triangles.data(), 12ull * face.triangle_count());
  raw(face.corner_uvs.data(), 24ull * face.triangle_count());
  for (const auto& d : face.deltas) raw(d.data(), 12ull * face.vertex_count());
  write_file_atomic(path, std::string_view(out));
}

std::filesystem::path default_assets_dir(const std::filesystem::path& fallback) {
  if (const char* env = std::getenv("DENSEHEAD_ASSETS"); env && *env) return env;
  return fallback;
}

}  // namespace dh
