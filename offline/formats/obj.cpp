// Wavefront OBJ read through tinyobjloader (v/vt/vn kept as separate index arrays, so the vertex count and
// order stay exactly the file's `v` lines). tinyobjloader turns unparsable numbers into 0 and does not say
// on which line a face went wrong, so a light pre-scan of our own checks every v/vt/vn/f line first and
// names the line of any bad coordinate or index.
#include <tiny_obj_loader.h>

#include <charconv>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"
#include "formats/mesh_io.h"

namespace dh {

namespace {

struct ObjCounts {
  long long v = 0, vt = 0, vn = 0;
  std::vector<long long> face_lines;  // 1-based line number of each `f` line, in file order
};

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

std::string_view next_token(std::string_view& rest) {
  std::size_t i = 0;
  while (i < rest.size() && is_space(rest[i])) ++i;
  std::size_t j = i;
  while (j < rest.size() && !is_space(rest[j])) ++j;
  std::string_view token = rest.substr(i, j - i);
  rest.remove_prefix(j);
  return token;
}

// Reads at least `min_count` finite numbers after the keyword; more are allowed (w, vertex colours).
void check_numbers(std::string_view rest, int min_count, const std::string& file, long long line,
                   const char* what) {
  int n = 0;
  for (std::string_view t = next_token(rest); !t.empty(); t = next_token(rest)) {
    if (t[0] == '#') break;
    double value = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
    if (ec != std::errc() || end != t.data() + t.size() || !std::isfinite(value))
      throw file_error(file, "line " + std::to_string(line),
                       "'" + std::string(t) + "' is not a finite number (expected " + what + ")");
    ++n;
  }
  if (n < min_count)
    throw file_error(file, "line " + std::to_string(line),
                     "found " + std::to_string(n) + " numbers, expected " + what);
}

// One index of a face corner ("3", "-1"); resolves relative indices against `count` defined so far.
void check_index(std::string_view text, long long count, const std::string& file, long long line,
                 const char* kind) {
  long long index = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), index);
  if (ec != std::errc() || end != text.data() + text.size())
    throw file_error(file, "line " + std::to_string(line),
                     "'" + std::string(text) + "' is not an integer " + kind + " index");
  const long long resolved = index < 0 ? count + index + 1 : index;
  if (count == 0)
    throw file_error(file, "line " + std::to_string(line),
                     std::string(kind) + " index " + std::to_string(index) + " refers to none: no " + kind +
                         " is defined before this line");
  if (index == 0 || resolved < 1 || resolved > count)
    throw file_error(file, "line " + std::to_string(line),
                     std::string(kind) + " index " + std::to_string(index) + " is out of range (" +
                         std::to_string(count) + " defined so far; expected 1.." + std::to_string(count) +
                         " or -1..-" + std::to_string(count) + ")");
}

ObjCounts prescan(std::string_view text, const std::string& file) {
  ObjCounts counts;
  long long line = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    std::string_view rest = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line;
    const std::string_view key = next_token(rest);
    if (key == "v") {
      check_numbers(rest, 3, file, line, "3 coordinates x y z");
      ++counts.v;
    } else if (key == "vt") {
      check_numbers(rest, 1, file, line, "texture coordinates u [v]");
      ++counts.vt;
    } else if (key == "vn") {
      check_numbers(rest, 3, file, line, "3 normal components");
      ++counts.vn;
    } else if (key == "f") {
      int corners = 0;
      for (std::string_view t = next_token(rest); !t.empty(); t = next_token(rest)) {
        if (t[0] == '#') break;
        // v, v/vt, v//vn or v/vt/vn
        const std::size_t s1 = t.find('/');
        check_index(t.substr(0, s1), counts.v, file, line, "vertex");
        if (s1 != std::string_view::npos) {
          const std::size_t s2 = t.find('/', s1 + 1);
          const std::string_view vt = t.substr(s1 + 1, s2 == std::string_view::npos ? s2 : s2 - s1 - 1);
          if (!vt.empty()) check_index(vt, counts.vt, file, line, "texture coordinate");
          if (s2 != std::string_view::npos) check_index(t.substr(s2 + 1), counts.vn, file, line, "normal");
        }
        ++corners;
      }
      if (corners < 3)
        throw file_error(file, "line " + std::to_string(line),
                         "face has " + std::to_string(corners) + " corners, expected at least 3");
      counts.face_lines.push_back(line);
    }
  }
  return counts;
}

}  // namespace

namespace {

// The triangles' corners: vertex index, UV (when the file has texcoords) and normal index (-1 when none).
struct ObjCorners {
  std::vector<std::int32_t> tri;
  std::vector<float> corner_uv;
  std::vector<int> corner_normal;
};

// Triangles by fan (0, i, i+1), faces in file order (shapes follow the file, faces within each too).
ObjCorners fan_triangles(const tinyobj::attrib_t& attrib, const std::vector<tinyobj::shape_t>& shapes,
                         const ObjCounts& counts, int vertex_count, const std::string& file) {
  ObjCorners out;
  std::vector<std::int32_t>& tri = out.tri;
  std::vector<float>& corner_uv = out.corner_uv;
  std::vector<int>& corner_normal = out.corner_normal;
  const bool has_uv = !attrib.texcoords.empty();
  std::size_t face_index = 0;
  for (const tinyobj::shape_t& shape : shapes) {
    std::size_t offset = 0;
    for (const unsigned char n : shape.mesh.num_face_vertices) {
      if (offset + n > shape.mesh.indices.size() || face_index >= counts.face_lines.size())
        throw file_error(file, "", "tinyobjloader's faces disagree with the file's 'f' lines");
      const tinyobj::index_t* corners = &shape.mesh.indices[offset];
      for (int i = 1; i + 1 < n; ++i) {
        for (const int c : {0, i, i + 1}) {
          const tinyobj::index_t& idx = corners[c];
          if (idx.vertex_index < 0 || idx.vertex_index >= vertex_count)
            throw file_error(file, "line " + std::to_string(counts.face_lines[face_index]),
                             "vertex index out of range");
          tri.push_back(idx.vertex_index);
          corner_normal.push_back(idx.normal_index);
          if (has_uv) {
            const bool ok =
                idx.texcoord_index >= 0 && 2 * std::size_t(idx.texcoord_index) + 1 < attrib.texcoords.size();
            corner_uv.push_back(ok ? attrib.texcoords[2 * idx.texcoord_index] : 0.0f);
            corner_uv.push_back(ok ? 1.0f - attrib.texcoords[2 * idx.texcoord_index + 1] : 0.0f);
          }
        }
      }
      offset += n;
      ++face_index;
    }
  }
  if (face_index != counts.face_lines.size())
    throw file_error(file, "",
                     "tinyobjloader read " + std::to_string(face_index) + " faces, the file has " +
                         std::to_string(counts.face_lines.size()) + " 'f' lines");
  return out;
}

// The first material's map_Kd, relative to the OBJ's folder (base_dir), into the mesh.
void read_texture(const std::vector<tinyobj::material_t>& materials, const std::string& base_dir,
                  const std::string& file, Mesh& mesh) {
  for (const tinyobj::material_t& material : materials) {
    if (material.diffuse_texname.empty()) continue;
    const std::filesystem::path texture_path = std::filesystem::path(base_dir) / material.diffuse_texname;
    std::error_code ec;
    if (!std::filesystem::exists(texture_path, ec))
      throw file_error(file, "material '" + material.name + "'",
                       "map_Kd names '" + material.diffuse_texname + "', which does not exist at " +
                           texture_path.string());
    mesh.texture = read_image(texture_path);
    mesh.texture_name = texture_path.filename().string();
    break;
  }
}

}  // namespace

Mesh read_obj(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string text = read_file_bytes(path);
  const ObjCounts counts = prescan(text, file);
  if (counts.v == 0) throw file_error(file, "", "no vertices ('v' lines), expected a mesh");
  if (counts.face_lines.empty()) throw file_error(file, "", "no faces ('f' lines), expected a mesh");

  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
  std::string warn, err;
  const std::string base_dir = (path.has_parent_path() ? path.parent_path().string() : ".") + "/";
  // triangulate = false: we fan polygons ourselves so the corner order is under our control.
  if (!tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, file.c_str(), base_dir.c_str(), false))
    throw file_error(file, "", "cannot parse OBJ: " + err);
  if (static_cast<long long>(attrib.vertices.size()) != 3 * counts.v)
    throw file_error(file, "",
                     "tinyobjloader read " + std::to_string(attrib.vertices.size() / 3) +
                         " vertices, the file has " + std::to_string(counts.v) + " 'v' lines");

  Mesh mesh;
  const int vertex_count = static_cast<int>(counts.v);
  mesh.positions = Eigen::Map<const RowMatrixX3f>(attrib.vertices.data(), vertex_count, 3);

  const ObjCorners corners = fan_triangles(attrib, shapes, counts, vertex_count, file);
  const std::vector<std::int32_t>& tri = corners.tri;
  const bool has_uv = !attrib.texcoords.empty();
  const int triangle_count = static_cast<int>(tri.size() / 3);
  mesh.triangles = Eigen::Map<const RowMatrixX3i>(tri.data(), triangle_count, 3);

  // Per-vertex attributes from each vertex's first corner (a vertex no face uses keeps zeros).
  std::vector<bool> seen(vertex_count, false);
  if (has_uv) {
    mesh.corner_uvs = Eigen::Map<const RowMatrixX2f>(corners.corner_uv.data(), 3 * triangle_count, 2);
    mesh.uvs = RowMatrixX2f::Zero(vertex_count, 2);
  }
  const bool has_normals = !attrib.normals.empty();
  if (has_normals) mesh.normals = RowMatrixX3f::Zero(vertex_count, 3);
  for (std::size_t k = 0; k < tri.size(); ++k) {
    const int v = tri[k];
    if (seen[v]) continue;
    seen[v] = true;
    if (has_uv) mesh.uvs.row(v) = mesh.corner_uvs.row(static_cast<Eigen::Index>(k));
    if (has_normals && corners.corner_normal[k] >= 0 &&
        3 * std::size_t(corners.corner_normal[k]) + 2 < attrib.normals.size())
      mesh.normals.row(v) =
          Eigen::Map<const Eigen::RowVector3f>(&attrib.normals[3 * std::size_t(corners.corner_normal[k])]);
  }

  read_texture(materials, base_dir, file, mesh);
  return mesh;
}

}  // namespace dh
