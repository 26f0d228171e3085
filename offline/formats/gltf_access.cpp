#include "formats/gltf_access.h"

#include <cmath>
#include <cstring>
#include <limits>

#include "common/error.h"
#include "formats/mesh_io.h"

namespace dh::gltf {

namespace {

std::uint32_t load_u32(std::span<const std::uint8_t> bytes, std::size_t at) {
  std::uint32_t v;
  std::memcpy(&v, bytes.data() + at, 4);  // glb is little-endian, as is every machine we build for
  return v;
}

constexpr std::uint32_t kChunkJson = 0x4E4F534A;  // "JSON"
constexpr std::uint32_t kChunkBin = 0x004E4942;   // "BIN\0"

int component_size(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
    case TINYGLTF_COMPONENT_TYPE_DOUBLE:
      return 8;
    default:
      return 0;
  }
}

template <typename T>
T load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));  // accessor data need not be aligned for T in a malformed file
  return v;
}

// One component as float; glTF 2.0 §3.11 for normalized integers.
float component_value(const std::uint8_t* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const float c = load<std::int8_t>(p);
      return normalized ? std::max(c / 127.0f, -1.0f) : c;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
      const float c = load<std::uint8_t>(p);
      return normalized ? c / 255.0f : c;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      const float c = load<std::int16_t>(p);
      return normalized ? std::max(c / 32767.0f, -1.0f) : c;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      const float c = load<std::uint16_t>(p);
      return normalized ? c / 65535.0f : c;
    }
    case TINYGLTF_COMPONENT_TYPE_INT:
      return float(load<std::int32_t>(p));
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      return float(load<std::uint32_t>(p));
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return load<float>(p);
    case TINYGLTF_COMPONENT_TYPE_DOUBLE:
      return float(load<double>(p));
  }
  return 0.0f;
}

struct AccessorBytes {
  const std::uint8_t* first = nullptr;  // element 0
  std::size_t stride = 0;
  std::size_t count = 0;
  int component_type = 0;
  int components = 0;
  bool normalized = false;
};

AccessorBytes locate(const tinygltf::Model& model, int index, const std::string& file,
                     const std::string& what) {
  const std::string place = what + " (accessor " + std::to_string(index) + ")";
  if (index < 0 || index >= static_cast<int>(model.accessors.size()))
    throw file_error(file, what,
                     "accessor " + std::to_string(index) + " does not exist (the file has " +
                         std::to_string(model.accessors.size()) + ")");
  const tinygltf::Accessor& a = model.accessors[index];
  if (a.sparse.isSparse) throw file_error(file, place, "sparse accessors are not supported");
  if (a.bufferView < 0 || a.bufferView >= static_cast<int>(model.bufferViews.size()))
    throw file_error(file, place, "bufferView " + std::to_string(a.bufferView) + " does not exist");
  const tinygltf::BufferView& view = model.bufferViews[a.bufferView];
  if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size()))
    throw file_error(file, place, "buffer " + std::to_string(view.buffer) + " does not exist");
  const tinygltf::Buffer& buffer = model.buffers[view.buffer];
  if (view.byteOffset > buffer.data.size() || view.byteLength > buffer.data.size() - view.byteOffset)
    throw file_error(file, place,
                     "bufferView " + std::to_string(a.bufferView) + " (bytes " +
                         std::to_string(view.byteOffset) + " + " + std::to_string(view.byteLength) +
                         ") lies outside its buffer of " + std::to_string(buffer.data.size()) + " bytes");
  const int csize = component_size(a.componentType);
  const int ncomp = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type));
  if (csize == 0 || ncomp <= 0)
    throw file_error(
        file, place,
        "unknown componentType " + std::to_string(a.componentType) + " or type " + std::to_string(a.type));
  const std::size_t element = std::size_t(csize) * std::size_t(ncomp);
  const std::size_t stride = view.byteStride ? view.byteStride : element;
  if (stride < element)
    throw file_error(file, place, "byteStride " + std::to_string(stride) + " < element size");
  if (a.count == 0) throw file_error(file, place, "count is 0, expected at least 1 element");
  const std::size_t available = view.byteLength;
  // byteOffset + (count − 1)·stride + element ≤ available, without overflow.
  if (a.byteOffset > available || element > available - a.byteOffset ||
      a.count - 1 > (available - a.byteOffset - element) / stride)
    throw file_error(file, place,
                     std::to_string(a.count) + " elements of " + std::to_string(element) + " bytes (stride " +
                         std::to_string(stride) + ", offset " + std::to_string(a.byteOffset) +
                         ") do not fit in bufferView " + std::to_string(a.bufferView) + " of " +
                         std::to_string(available) + " bytes");
  AccessorBytes out;
  out.first = buffer.data.data() + view.byteOffset + a.byteOffset;
  out.stride = stride;
  out.count = a.count;
  out.component_type = a.componentType;
  out.components = ncomp;
  out.normalized = a.normalized;
  return out;
}

bool decode_image_callback(tinygltf::Image* image, const int image_index, std::string* err, std::string*, int,
                           int, const unsigned char* bytes, int size, void*) {
  try {
    Image decoded = decode_image(std::span(bytes, static_cast<std::size_t>(size)),
                                 "image " + std::to_string(image_index));
    image->width = decoded.width;
    image->height = decoded.height;
    image->component = decoded.channels;
    image->bits = 8;
    image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    image->image = std::move(decoded.pixels);
    return true;
  } catch (const Error& e) {
    if (err) *err += e.what();
    return false;
  }
}

}  // namespace

GlbChunks split_glb(std::span<const std::uint8_t> bytes, const std::string& file) {
  if (bytes.size() < 12)
    throw file_error(file, "byte 0",
                     "file of " + std::to_string(bytes.size()) +
                         " bytes is too short for a glTF binary header (12 bytes)");
  if (std::memcmp(bytes.data(), "glTF", 4) != 0)
    throw file_error(file, "byte 0", "wrong magic, expected 'glTF'");
  const std::uint32_t version = load_u32(bytes, 4);
  if (version != 2)
    throw file_error(file, "byte 4", "glTF binary version " + std::to_string(version) + ", expected 2");
  const std::uint32_t length = load_u32(bytes, 8);
  if (length != bytes.size())
    throw file_error(file, "byte 8",
                     "header says the file has " + std::to_string(length) + " bytes, it has " +
                         std::to_string(bytes.size()) + " (truncated?)");
  GlbChunks chunks;
  std::size_t at = 12;
  int chunk_index = 0;
  while (at < bytes.size()) {
    if (bytes.size() - at < 8)
      throw file_error(file, "byte " + std::to_string(at), "chunk header cut off (truncated?)");
    const std::uint32_t chunk_length = load_u32(bytes, at);
    const std::uint32_t chunk_type = load_u32(bytes, at + 4);
    if (chunk_length > bytes.size() - at - 8)
      throw file_error(file, "byte " + std::to_string(at),
                       "chunk of " + std::to_string(chunk_length) + " bytes runs past the end of the file (" +
                           std::to_string(bytes.size() - at - 8) + " bytes left)");
    const auto payload = bytes.subspan(at + 8, chunk_length);
    if (chunk_index == 0) {
      if (chunk_type != kChunkJson)
        throw file_error(file, "byte " + std::to_string(at + 4), "first chunk is not JSON");
      chunks.json = std::string_view(reinterpret_cast<const char*>(payload.data()), payload.size());
    } else if (chunk_index == 1 && chunk_type == kChunkBin) {
      chunks.bin = payload;
    }
    at += 8 + std::size_t(chunk_length);
    ++chunk_index;
  }
  if (chunk_index == 0) throw file_error(file, "byte 12", "no JSON chunk");
  return chunks;
}

tinygltf::Model load_model(std::span<const std::uint8_t> bytes, bool binary, const std::string& base_dir,
                           const std::string& file) {
  if (binary) split_glb(bytes, file);  // container errors with byte offsets before tinygltf's own
  if (bytes.size() > std::numeric_limits<unsigned int>::max())
    throw file_error(file, "", "file too large for tinygltf");
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(decode_image_callback, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  bool ok = false;
  try {  // tinygltf reports through `err`, but a library exception (e.g. from its JSON parser) must not
         // escape
    ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(),
                                              static_cast<unsigned int>(bytes.size()), base_dir)
                : loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes.data()),
                                             static_cast<unsigned int>(bytes.size()), base_dir);
  } catch (const std::exception& e) {
    throw file_error(file, "", std::string("cannot parse glTF: ") + e.what());
  }
  if (!ok) throw file_error(file, "", "cannot parse glTF: " + (err.empty() ? warn : err));
  return model;
}

RowMatrixXf read_floats(const tinygltf::Model& model, int index, int components, const std::string& file,
                        const std::string& what, bool finite) {
  const AccessorBytes a = locate(model, index, file, what);
  const std::string place = what + " (accessor " + std::to_string(index) + ")";
  if (a.components != components)
    throw file_error(
        file, place,
        std::to_string(a.components) + " components per element, expected " + std::to_string(components));
  const int csize = component_size(a.component_type);
  RowMatrixXf out(static_cast<Eigen::Index>(a.count), components);
  for (std::size_t i = 0; i < a.count; ++i) {
    const std::uint8_t* p = a.first + i * a.stride;
    for (int c = 0; c < components; ++c) {
      const float value = component_value(p + std::size_t(c) * csize, a.component_type, a.normalized);
      if (finite && !std::isfinite(value))
        throw file_error(file, place,
                         "element " + std::to_string(i) + " is not finite, expected finite numbers");
      out(static_cast<Eigen::Index>(i), c) = value;
    }
  }
  return out;
}

std::vector<std::int32_t> read_indices(const tinygltf::Model& model, int index, int vertex_count,
                                       const std::string& file, const std::string& what) {
  const AccessorBytes a = locate(model, index, file, what);
  const std::string place = what + " (accessor " + std::to_string(index) + ")";
  if (a.components != 1) throw file_error(file, place, "indices must be scalars");
  if (a.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
      a.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
      a.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
    throw file_error(file, place,
                     "index componentType " + std::to_string(a.component_type) +
                         ", expected UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
  std::vector<std::int32_t> out(a.count);
  for (std::size_t i = 0; i < a.count; ++i) {
    const std::uint8_t* p = a.first + i * a.stride;
    std::uint32_t v = 0;
    if (a.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE)
      v = load<std::uint8_t>(p);
    else if (a.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT)
      v = load<std::uint16_t>(p);
    else
      v = load<std::uint32_t>(p);
    if (v >= static_cast<std::uint32_t>(vertex_count))
      throw file_error(file, place,
                       "index " + std::to_string(i) + " = " + std::to_string(v) +
                           " is out of range, expected 0.." + std::to_string(vertex_count - 1));
    out[i] = static_cast<std::int32_t>(v);
  }
  return out;
}

Mesh read_primitive(const tinygltf::Model& model, const tinygltf::Primitive& primitive,
                    const std::string& file) {
  if (primitive.mode != -1 && primitive.mode != TINYGLTF_MODE_TRIANGLES)
    throw file_error(file, "meshes[0].primitives[0]",
                     "mode " + std::to_string(primitive.mode) + ", expected TRIANGLES (4)");
  const auto attribute = [&](const char* name) {
    const auto it = primitive.attributes.find(name);
    return it == primitive.attributes.end() ? -1 : it->second;
  };
  const int position = attribute("POSITION");
  if (position < 0) throw file_error(file, "meshes[0].primitives[0]", "no POSITION attribute");
  Mesh mesh;
  mesh.positions = read_floats(model, position, 3, file, "POSITION");
  const int V = mesh.vertex_count();
  const auto same_count = [&](const RowMatrixXf& m, const char* name) {
    if (m.rows() != V)
      throw file_error(
          file, name,
          std::to_string(m.rows()) + " elements, expected " + std::to_string(V) + " (the POSITION count)");
  };
  if (const int normal = attribute("NORMAL"); normal >= 0) {
    mesh.normals = read_floats(model, normal, 3, file, "NORMAL");
    same_count(mesh.normals, "NORMAL");
  }
  if (const int uv = attribute("TEXCOORD_0"); uv >= 0) {
    mesh.uvs = read_floats(model, uv, 2, file, "TEXCOORD_0");
    same_count(mesh.uvs, "TEXCOORD_0");
  }
  std::vector<std::int32_t> indices;
  if (primitive.indices >= 0) {
    indices = read_indices(model, primitive.indices, V, file, "indices");
  } else {
    indices.resize(V);
    for (int i = 0; i < V; ++i) indices[i] = i;
  }
  if (indices.size() % 3 != 0)
    throw file_error(file, "indices", std::to_string(indices.size()) + " indices, expected a multiple of 3");
  mesh.triangles =
      Eigen::Map<const RowMatrixX3i>(indices.data(), static_cast<Eigen::Index>(indices.size() / 3), 3);

  // Base colour texture, when the material has one.
  if (primitive.material >= 0 && primitive.material < static_cast<int>(model.materials.size())) {
    const int texture = model.materials[primitive.material].pbrMetallicRoughness.baseColorTexture.index;
    if (texture >= 0) {
      if (texture >= static_cast<int>(model.textures.size()))
        throw file_error(file, "materials[" + std::to_string(primitive.material) + "]",
                         "baseColorTexture " + std::to_string(texture) + " does not exist");
      const int source = model.textures[texture].source;
      if (source < 0 || source >= static_cast<int>(model.images.size()))
        throw file_error(file, "textures[" + std::to_string(texture) + "]",
                         "image " + std::to_string(source) + " does not exist");
      const tinygltf::Image& image = model.images[source];
      if (image.image.empty() || image.bits != 8)
        throw file_error(
            file, "images[" + std::to_string(source) + "]",
            "base colour image '" + image.uri + "' was not loaded (file missing, or not an 8-bit PNG/JPEG)");
      mesh.texture.width = image.width;
      mesh.texture.height = image.height;
      mesh.texture.channels = image.component;
      mesh.texture.pixels = image.image;
      mesh.texture_name = !image.uri.empty() ? image.uri : !image.name.empty() ? image.name : "texture.png";
    }
  }
  return mesh;
}

}  // namespace dh::gltf
