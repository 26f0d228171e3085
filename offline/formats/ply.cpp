// PLY (Stanford polygon file) read and write. Read: ascii, binary_little_endian, binary_big_endian; any
// scalar type for any property; vertex x y z [nx ny nz] [u v | s t | texture_u texture_v | texture_s
// texture_t]; face `vertex_indices`/`vertex_index` lists (any count/index type, polygons split by fan) and
// MeshLab's per-corner `texcoord` list; `comment TextureFile x.png`. Every other element or property is
// skipped. PLY's v axis points up (OpenGL, MeshLab) and Mesh's down, so v is flipped on read and write.
//
// Index: header parsing, data readers (binary by memcpy at byte offsets, ascii by tokens with line numbers),
// read_ply, write_ply.
#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"
#include "formats/mesh_io.h"

namespace dh {

namespace {

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

int type_size(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 0;
}

bool is_integer_type(PlyType t) {
  return t != PlyType::kFloat32 && t != PlyType::kFloat64;
}

std::optional<PlyType> parse_type(std::string_view s) {
  if (s == "char" || s == "int8") return PlyType::kInt8;
  if (s == "uchar" || s == "uint8") return PlyType::kUint8;
  if (s == "short" || s == "int16") return PlyType::kInt16;
  if (s == "ushort" || s == "uint16") return PlyType::kUint16;
  if (s == "int" || s == "int32") return PlyType::kInt32;
  if (s == "uint" || s == "uint32") return PlyType::kUint32;
  if (s == "float" || s == "float32") return PlyType::kFloat32;
  if (s == "double" || s == "float64") return PlyType::kFloat64;
  return std::nullopt;
}

struct PlyProperty {
  std::string name;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
  PlyType type = PlyType::kFloat32;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
  int find(std::string_view key) const {
    for (std::size_t i = 0; i < properties.size(); ++i)
      if (properties[i].name == key) return static_cast<int>(i);
    return -1;
  }
  // Fewest bytes one element can take in the file, to refuse counts the file cannot hold.
  std::uint64_t min_bytes(bool ascii) const {
    std::uint64_t n = 0;
    for (const PlyProperty& p : properties) n += ascii ? 2 : type_size(p.is_list ? p.count_type : p.type);
    return n;
  }
};

enum class PlyFormat { kAscii, kBinaryLittle, kBinaryBig };

struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<PlyElement> elements;
  std::string texture_file;
  std::size_t data_offset = 0;  // first byte after "end_header\n"
  long long data_line = 0;      // line number of the first data line (ascii)
};

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) words.push_back(line.substr(i, j - i));
    i = j;
  }
  return words;
}

// "property TYPE NAME" or "property list COUNT_TYPE TYPE NAME" (words w).
PlyProperty parse_property(const std::vector<std::string_view>& w, const std::string& place,
                           const std::string& file) {
  PlyProperty p;
  if (w.size() == 5 && w[1] == "list") {
    const auto ct = parse_type(w[2]);
    const auto t = parse_type(w[3]);
    if (!ct || !t || !is_integer_type(*ct))
      throw file_error(file, place, "expected 'property list INTEGER_TYPE TYPE NAME'");
    p.is_list = true;
    p.count_type = *ct;
    p.type = *t;
    p.name = std::string(w[4]);
  } else if (w.size() == 3) {
    const auto t = parse_type(w[1]);
    if (!t) throw file_error(file, place, "unknown property type '" + std::string(w[1]) + "'");
    p.type = *t;
    p.name = std::string(w[2]);
  } else {
    throw file_error(file, place, "expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME'");
  }
  return p;
}

// The name in "comment TextureFile NAME": everything after "TextureFile " (it may contain spaces).
std::string texture_file_name(std::string_view line) {
  const std::size_t at = line.find("TextureFile") + std::strlen("TextureFile");
  std::string_view name = line.substr(at);
  while (!name.empty() && (name.front() == ' ' || name.front() == '\t')) name.remove_prefix(1);
  while (!name.empty() && (name.back() == ' ' || name.back() == '\r')) name.remove_suffix(1);
  return std::string(name);
}

PlyHeader parse_header(std::string_view data, const std::string& file) {
  if (data.size() < 4 || data.substr(0, 3) != "ply" || (data[3] != '\n' && data[3] != '\r'))
    throw file_error(file, "byte 0", "not a PLY file (expected the magic line 'ply')");
  PlyHeader header;
  bool have_format = false;
  std::size_t pos = 0;
  long long line_no = 0;
  constexpr std::size_t kMaxHeader = 1 << 20;
  while (true) {
    const std::size_t eol = data.find('\n', pos);
    if (eol == std::string_view::npos || eol > kMaxHeader)
      throw file_error(file, "line " + std::to_string(line_no + 1),
                       "header ends without 'end_header' (truncated file?)");
    const std::string_view line = data.substr(pos, eol - pos);
    ++line_no;
    const std::string place = "line " + std::to_string(line_no);
    pos = eol + 1;
    const std::vector<std::string_view> w = split_words(line);
    if (line_no == 1) continue;  // "ply"
    if (w.empty()) continue;
    if (w[0] == "end_header") break;
    if (w[0] == "comment" || w[0] == "obj_info") {
      if (w.size() >= 3 && w[0] == "comment" && w[1] == "TextureFile")
        header.texture_file = texture_file_name(line);
      continue;
    }
    if (w[0] == "format") {
      if (w.size() != 3 || w[2] != "1.0")
        throw file_error(file, place, "expected 'format ascii|binary_little_endian|binary_big_endian 1.0'");
      if (w[1] == "ascii")
        header.format = PlyFormat::kAscii;
      else if (w[1] == "binary_little_endian")
        header.format = PlyFormat::kBinaryLittle;
      else if (w[1] == "binary_big_endian")
        header.format = PlyFormat::kBinaryBig;
      else
        throw file_error(file, place, "unknown format '" + std::string(w[1]) + "'");
      have_format = true;
    } else if (w[0] == "element") {
      if (w.size() != 3) throw file_error(file, place, "expected 'element NAME COUNT'");
      PlyElement e;
      e.name = std::string(w[1]);
      const auto [end, ec] = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
      if (ec != std::errc() || end != w[2].data() + w[2].size())
        throw file_error(file, place,
                         "element count '" + std::string(w[2]) + "' is not a non-negative integer");
      header.elements.push_back(std::move(e));
    } else if (w[0] == "property") {
      if (header.elements.empty()) throw file_error(file, place, "property before any element");
      header.elements.back().properties.push_back(parse_property(w, place, file));
    } else {
      throw file_error(file, place, "unknown header keyword '" + std::string(w[0]) + "'");
    }
  }
  if (!have_format) throw file_error(file, "header", "no 'format' line");
  header.data_offset = pos;
  header.data_line = line_no + 1;
  return header;
}

// Reads scalars from the data section, binary or ascii, and says where it is for error messages.
class PlyReader {
 public:
  PlyReader(std::string_view data, const PlyHeader& header, std::string file)
      : data_(data),
        pos_(header.data_offset),
        line_(header.data_line),
        format_(header.format),
        file_(std::move(file)) {
    last_token_line_ = line_ - 1;
  }

  // Where the next value starts: for ascii the line of the next token (or of the last one at the end).
  std::string place() {
    if (format_ != PlyFormat::kAscii) return "byte " + std::to_string(pos_);
    skip_space();
    return "line " + std::to_string(pos_ < data_.size() ? line_ : last_token_line_);
  }
  std::size_t remaining() const { return data_.size() - pos_; }

  double read(PlyType type, const char* what) {
    return format_ == PlyFormat::kAscii ? read_ascii(type, what) : read_binary(type, what);
  }

  [[noreturn]] void fail(const std::string& message) { throw file_error(file_, place(), message); }

 private:
  template <typename T>
  double load(const char* what) {
    if (remaining() < sizeof(T))
      fail(std::string("file ends inside ") + what + " (truncated: expected " + std::to_string(sizeof(T)) +
           " more bytes)");
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, data_.data() + pos_, sizeof(T));  // memcpy: data is not aligned
    const bool swap = (format_ == PlyFormat::kBinaryBig) == (std::endian::native == std::endian::little);
    if (swap) std::reverse(bytes, bytes + sizeof(T));
    T value;
    std::memcpy(&value, bytes, sizeof(T));
    pos_ += sizeof(T);
    return static_cast<double>(value);
  }

  double read_binary(PlyType type, const char* what) {
    switch (type) {
      case PlyType::kInt8:
        return load<std::int8_t>(what);
      case PlyType::kUint8:
        return load<std::uint8_t>(what);
      case PlyType::kInt16:
        return load<std::int16_t>(what);
      case PlyType::kUint16:
        return load<std::uint16_t>(what);
      case PlyType::kInt32:
        return load<std::int32_t>(what);
      case PlyType::kUint32:
        return load<std::uint32_t>(what);
      case PlyType::kFloat32:
        return load<float>(what);
      case PlyType::kFloat64:
        return load<double>(what);
    }
    return 0;
  }

  void skip_space() {
    while (pos_ < data_.size()) {
      const char c = data_[pos_];
      if (c == '\n')
        ++line_;
      else if (c != ' ' && c != '\t' && c != '\r')
        break;
      ++pos_;
    }
  }

  double read_ascii(PlyType type, const char* what) {
    skip_space();
    std::size_t end = pos_;
    while (end < data_.size() && data_[end] != ' ' && data_[end] != '\t' && data_[end] != '\r' &&
           data_[end] != '\n')
      ++end;
    if (end == pos_) fail(std::string("file ends before ") + what + " (truncated?)");
    const std::string_view token = data_.substr(pos_, end - pos_);
    double value = 0;
    const auto [stop, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (ec != std::errc() || stop != token.data() + token.size())
      fail("'" + std::string(token) + "' is not a number (expected " + what + ")");
    if (is_integer_type(type) && (value != std::floor(value) || !std::isfinite(value)))
      fail("'" + std::string(token) + "' is not an integer (expected " + what + ")");
    pos_ = end;
    last_token_line_ = line_;
    return value;
  }

  std::string_view data_;
  std::size_t pos_;
  long long line_;
  long long last_token_line_ = 0;
  PlyFormat format_;
  std::string file_;
};

// Slots of the vertex properties we keep (-1 = absent).
struct VertexLayout {
  int x = -1, y = -1, z = -1, nx = -1, ny = -1, nz = -1, u = -1, v = -1;
};

VertexLayout vertex_layout(const PlyElement& e) {
  VertexLayout l;
  l.x = e.find("x");
  l.y = e.find("y");
  l.z = e.find("z");
  l.nx = e.find("nx");
  l.ny = e.find("ny");
  l.nz = e.find("nz");
  for (const auto& [u, v] : {std::pair{"u", "v"}, std::pair{"s", "t"}, std::pair{"texture_u", "texture_v"},
                             std::pair{"texture_s", "texture_t"}}) {
    if (e.find(u) >= 0 && e.find(v) >= 0) {
      l.u = e.find(u);
      l.v = e.find(v);
      break;
    }
  }
  return l;
}

}  // namespace

namespace {

// The elements and properties read_ply reads: the vertex element (x y z, optional normals and UVs) and the
// face element (the index list, an optional per-corner texcoord list).
struct MeshLayout {
  const PlyElement* vertex = nullptr;
  const PlyElement* face = nullptr;
  VertexLayout vl;
  bool has_normals = false, has_uv = false;
  int index_slot = -1, texcoord_slot = -1;
};

MeshLayout mesh_layout(const PlyHeader& header, const std::string& file) {
  MeshLayout m;
  for (const PlyElement& e : header.elements) {
    if (e.name == "vertex" && !m.vertex) m.vertex = &e;
    if (e.name == "face" && !m.face) m.face = &e;
  }
  if (!m.vertex) throw file_error(file, "header", "no 'element vertex', expected a mesh");
  if (!m.face) throw file_error(file, "header", "no 'element face', expected a mesh");
  const VertexLayout& vl = m.vl = vertex_layout(*m.vertex);
  if (vl.x < 0 || vl.y < 0 || vl.z < 0)
    throw file_error(file, "header", "element vertex has no x, y and z properties");
  for (const int slot : {vl.x, vl.y, vl.z, vl.nx, vl.ny, vl.nz, vl.u, vl.v})
    if (slot >= 0 && m.vertex->properties[slot].is_list)
      throw file_error(
          file, "header",
          "vertex property '" + m.vertex->properties[slot].name + "' is a list, expected a scalar");
  m.has_normals = vl.nx >= 0 && vl.ny >= 0 && vl.nz >= 0;
  m.has_uv = vl.u >= 0;
  m.index_slot = m.face->find("vertex_indices");
  if (m.index_slot < 0) m.index_slot = m.face->find("vertex_index");
  if (m.index_slot < 0 || !m.face->properties[m.index_slot].is_list)
    throw file_error(file, "header", "element face has no 'vertex_indices' (or 'vertex_index') list");
  m.texcoord_slot = m.face->find("texcoord");
  if (m.texcoord_slot >= 0 && !m.face->properties[m.texcoord_slot].is_list)
    throw file_error(file, "header", "face property 'texcoord' is not a list");
  return m;
}

// Refuses counts the file cannot hold, before anything is allocated from them.
void check_counts(std::string_view data, const PlyHeader& header, const MeshLayout& m,
                  const std::string& file) {
  const bool ascii = header.format == PlyFormat::kAscii;
  const std::uint64_t available = data.size() - header.data_offset;
  std::uint64_t needed = 0;
  for (const PlyElement& e : header.elements) {
    const std::uint64_t per = e.min_bytes(ascii);
    if (per > 0 && e.count > (available - std::min(needed, available)) / per)
      throw file_error(file, "header",
                       "element '" + e.name + "' declares " + std::to_string(e.count) +
                           " items of at least " + std::to_string(per) + " bytes each, but only " +
                           std::to_string(available) +
                           " bytes follow the header (truncated file or wrong count?)");
    needed += e.count * per;
  }
  if (m.vertex->count > std::uint64_t(std::numeric_limits<int>::max()) ||
      m.face->count > std::uint64_t(std::numeric_limits<int>::max() / 3))
    throw file_error(file, "header", "too many vertices or faces for one mesh");
  if (m.vertex->count == 0 || m.face->count == 0)
    throw file_error(file, "header", "element vertex or face has count 0, expected a mesh");
}

// What the data section gives: positions (normals, UVs) per vertex; triangles (the polygons split by fan)
// with their corners' UVs.
struct PlyData {
  Mesh mesh;
  std::vector<std::int32_t> tri;
  std::vector<float> corner_uv;
};

void store_vertex(const MeshLayout& m, const std::vector<double>& values, int v, const std::string& place,
                  const std::string& file, Mesh& mesh) {
  const VertexLayout& vl = m.vl;
  for (const int slot : {vl.x, vl.y, vl.z, vl.nx, vl.ny, vl.nz, vl.u, vl.v})
    if (slot >= 0 && !std::isfinite(values[slot]))
      throw file_error(file, place,
                       "vertex " + std::to_string(v) + " has a non-finite '" +
                           m.vertex->properties[slot].name + "', expected a finite number");
  mesh.positions.row(v) << float(values[vl.x]), float(values[vl.y]), float(values[vl.z]);
  if (m.has_normals) mesh.normals.row(v) << float(values[vl.nx]), float(values[vl.ny]), float(values[vl.nz]);
  if (m.has_uv) mesh.uvs.row(v) << float(values[vl.u]), float(1.0 - values[vl.v]);
}

void store_face(const MeshLayout& m, const std::vector<double>& corners, const std::vector<double>& texcoords,
                std::uint64_t i, int vertex_count, const std::string& place, const std::string& file,
                PlyData& out) {
  const std::size_t n = corners.size();
  if (n < 3)
    throw file_error(
        file, place,
        "face " + std::to_string(i) + " has " + std::to_string(n) + " vertices, expected at least 3");
  for (std::size_t k = 0; k < n; ++k)
    if (corners[k] < 0 || corners[k] >= vertex_count)
      throw file_error(file, place,
                       "face " + std::to_string(i) + " vertex index " +
                           std::to_string(static_cast<long long>(corners[k])) +
                           " is out of range, expected 0.." + std::to_string(vertex_count - 1));
  if (m.texcoord_slot >= 0) {
    if (texcoords.size() != 2 * n)
      throw file_error(file, place,
                       "face " + std::to_string(i) + " has " + std::to_string(texcoords.size()) +
                           " texcoord values, expected 2 per vertex = " + std::to_string(2 * n));
    for (const double t : texcoords)
      if (!std::isfinite(t))
        throw file_error(file, place, "face " + std::to_string(i) + " has a non-finite texcoord");
  }
  for (std::size_t k = 1; k + 1 < n; ++k)
    for (const std::size_t c : {std::size_t(0), k, k + 1}) {
      out.tri.push_back(static_cast<std::int32_t>(corners[c]));
      if (m.texcoord_slot >= 0) {
        out.corner_uv.push_back(float(texcoords[2 * c]));
        out.corner_uv.push_back(float(1.0 - texcoords[2 * c + 1]));
      }
    }
}

// Every element in file order; the vertex and face elements stored, the others read past.
PlyData read_elements(std::string_view data, const PlyHeader& header, const MeshLayout& m,
                      const std::string& file) {
  const bool ascii = header.format == PlyFormat::kAscii;
  const int vertex_count = static_cast<int>(m.vertex->count);
  PlyData out;
  PlyReader reader(data, header, file);
  std::vector<double> values;
  std::vector<double> corner_values;  // current face's indices
  std::vector<double> texcoord_values;
  for (const PlyElement& e : header.elements) {
    const bool is_vertex = &e == m.vertex;
    const bool is_face = &e == m.face;
    if (is_vertex) {
      out.mesh.positions.resize(vertex_count, 3);
      if (m.has_normals) out.mesh.normals.resize(vertex_count, 3);
      if (m.has_uv) out.mesh.uvs.resize(vertex_count, 2);
      values.assign(e.properties.size(), 0.0);
    }
    if (is_face) out.tri.reserve(3 * e.count);
    for (std::uint64_t i = 0; i < e.count; ++i) {
      const std::string item_place = reader.place();
      for (std::size_t p = 0; p < e.properties.size(); ++p) {
        const PlyProperty& prop = e.properties[p];
        if (!prop.is_list) {
          const double value = reader.read(prop.type, "a property value");
          if (is_vertex) values[p] = value;
          continue;
        }
        const double n = reader.read(prop.count_type, "a list count");
        if (n < 0) reader.fail("negative list count " + std::to_string(n));
        // Each list entry takes at least 1 byte (binary) or 2 (ascii "0 "): refuse a count the file can't
        // hold.
        const std::size_t per = ascii ? 2 : static_cast<std::size_t>(type_size(prop.type));
        if (n > double(reader.remaining() / per))
          reader.fail("list count " + std::to_string(static_cast<long long>(n)) +
                      " is more than the rest of the file can hold (truncated?)");
        const std::size_t count = static_cast<std::size_t>(n);
        std::vector<double>* sink = nullptr;
        if (is_face && static_cast<int>(p) == m.index_slot) sink = &corner_values;
        if (is_face && static_cast<int>(p) == m.texcoord_slot) sink = &texcoord_values;
        if (sink) sink->resize(count);
        for (std::size_t k = 0; k < count; ++k) {
          const double value = reader.read(prop.type, "a list entry");
          if (sink) (*sink)[k] = value;
        }
      }
      if (is_vertex)
        store_vertex(m, values, static_cast<int>(i), item_place, file, out.mesh);
      else if (is_face)
        store_face(m, corner_values, texcoord_values, i, vertex_count, item_place, file, out);
    }
  }
  return out;
}

}  // namespace

Mesh read_ply(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string bytes = read_file_bytes(path);
  const std::string_view data(bytes);
  const PlyHeader header = parse_header(data, file);
  const MeshLayout layout = mesh_layout(header, file);
  check_counts(data, header, layout, file);
  const int vertex_count = static_cast<int>(layout.vertex->count);
  PlyData read = read_elements(data, header, layout, file);
  Mesh& mesh = read.mesh;
  const std::vector<std::int32_t>& tri = read.tri;
  const int triangle_count = static_cast<int>(tri.size() / 3);
  mesh.triangles = Eigen::Map<const RowMatrixX3i>(tri.data(), triangle_count, 3);
  if (layout.texcoord_slot >= 0) {
    mesh.corner_uvs = Eigen::Map<const RowMatrixX2f>(read.corner_uv.data(), 3 * triangle_count, 2);
    if (!layout.has_uv) {  // per-vertex UV = the UV of each vertex's first corner
      mesh.uvs = RowMatrixX2f::Zero(vertex_count, 2);
      std::vector<bool> seen(vertex_count, false);
      for (std::size_t k = 0; k < tri.size(); ++k) {
        if (seen[tri[k]]) continue;
        seen[tri[k]] = true;
        mesh.uvs.row(tri[k]) = mesh.corner_uvs.row(static_cast<Eigen::Index>(k));
      }
    }
  }
  if (!header.texture_file.empty()) {
    const std::filesystem::path texture_path =
        (path.has_parent_path() ? path.parent_path() : std::filesystem::path(".")) / header.texture_file;
    std::error_code ec;
    if (!std::filesystem::exists(texture_path, ec))
      throw file_error(file, "header",
                       "comment TextureFile names '" + header.texture_file + "', which does not exist at " +
                           texture_path.string());
    mesh.texture = read_image(texture_path);
    mesh.texture_name = header.texture_file;
  }
  return std::move(mesh);
}

namespace {

void put_float(std::string& out, float value, bool binary) {
  if (binary) {
    char b[4];
    std::memcpy(b, &value, 4);
    if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + 4);
    out.append(b, 4);
  } else {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, value);  // shortest form that reads back exactly
    out.append(buf, r.ptr);
  }
}

void put_int(std::string& out, std::int32_t value, bool binary) {
  if (binary) {
    char b[4];
    std::memcpy(b, &value, 4);
    if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + 4);
    out.append(b, 4);
  } else {
    out += std::to_string(value);
  }
}

}  // namespace

namespace {
std::string ply_header(bool binary, const std::string& texture_name, int V, int F, bool has_normals,
                       bool has_uv, bool has_corner_uv) {
  std::string out;
  out += "ply\nformat ";
  out += binary ? "binary_little_endian" : "ascii";
  out += " 1.0\ncomment written by densehead\n";
  if (!texture_name.empty()) out += "comment TextureFile " + texture_name + "\n";
  out += "element vertex " + std::to_string(V) + "\nproperty float x\nproperty float y\nproperty float z\n";
  if (has_normals) out += "property float nx\nproperty float ny\nproperty float nz\n";
  if (has_uv) out += "property float u\nproperty float v\n";
  out += "element face " + std::to_string(F) + "\nproperty list uchar int vertex_indices\n";
  if (has_corner_uv) out += "property list uchar float texcoord\n";
  out += "end_header\n";
  return out;
}
}  // namespace

void write_ply(const std::filesystem::path& path, const Mesh& mesh, const PlyWriteOptions& options) {
  const std::string file = path.string();
  const int V = mesh.vertex_count();
  const int F = mesh.triangle_count();
  const bool has_normals = mesh.normals.rows() == V && V > 0;
  const bool has_uv = mesh.uvs.rows() == V && V > 0;
  const bool has_corner_uv = mesh.corner_uvs.rows() == 3 * F && F > 0;
  if (mesh.normals.rows() != 0 && !has_normals)
    throw Error(file + ": cannot write PLY: " + std::to_string(mesh.normals.rows()) + " normals for " +
                std::to_string(V) + " vertices");
  if (mesh.uvs.rows() != 0 && !has_uv)
    throw Error(file + ": cannot write PLY: " + std::to_string(mesh.uvs.rows()) + " UVs for " +
                std::to_string(V) + " vertices");
  if (F > 0 && (mesh.triangles.minCoeff() < 0 || mesh.triangles.maxCoeff() >= V))
    throw Error(file + ": cannot write PLY: a triangle index is outside 0.." + std::to_string(V - 1));

  // The texture beside the PNG's name: the mesh's texture name (or the file's stem), never the PLY's own
  // name.
  std::string texture_name;
  if (!mesh.texture.empty()) {
    const std::filesystem::path stem =
        mesh.texture_name.empty() ? path.stem() : std::filesystem::path(mesh.texture_name).stem();
    texture_name = stem.string() + ".png";
    if (texture_name == path.filename().string()) texture_name = path.stem().string() + "_texture.png";
  }

  const bool binary = options.binary;
  std::string out = ply_header(binary, texture_name, V, F, has_normals, has_uv, has_corner_uv);
  out.reserve(out.size() + std::size_t(V) * (binary ? 32 : 96) + std::size_t(F) * (binary ? 38 : 80));

  const char sep = ' ';
  auto field = [&](float x, bool first) {
    if (!binary && !first) out += sep;
    put_float(out, x, binary);
  };
  for (int v = 0; v < V; ++v) {
    field(mesh.positions(v, 0), true);
    field(mesh.positions(v, 1), false);
    field(mesh.positions(v, 2), false);
    if (has_normals)
      for (int c = 0; c < 3; ++c) field(mesh.normals(v, c), false);
    if (has_uv) {
      field(mesh.uvs(v, 0), false);
      field(1.0f - mesh.uvs(v, 1), false);
    }
    if (!binary) out += '\n';
  }
  for (int f = 0; f < F; ++f) {
    if (binary)
      out += char(3);
    else
      out += '3';
    for (int c = 0; c < 3; ++c) {
      if (!binary) out += sep;
      put_int(out, mesh.triangles(f, c), binary);
    }
    if (has_corner_uv) {
      if (binary)
        out += char(6);
      else
        out += " 6";
      for (int c = 0; c < 3; ++c) {
        field(mesh.corner_uvs(3 * f + c, 0), false);
        field(1.0f - mesh.corner_uvs(3 * f + c, 1), false);
      }
    }
    if (!binary) out += '\n';
  }

  if (!texture_name.empty())
    write_png((path.has_parent_path() ? path.parent_path() : std::filesystem::path(".")) / texture_name,
              mesh.texture);
  write_file_atomic(path, out);
}

}  // namespace dh
