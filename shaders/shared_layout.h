// The one description of GPU-visible data shared by the GLSL shaders and the C++ engine: binding numbers,
// workgroup sizes, push-constant blocks and uniform structs. Included by both (GLSL through
// GL_GOOGLE_include_directive), so a layout change is made once and both sides see it.
//
// Buffers of positions/normals are plain `float` arrays (x0 y0 z0 x1 …), never vec3, so std430 adds no
// padding and the C++ side can upload Eigen storage as is.
//
// Blend layout (the blend is a pure bandwidth problem: 3V·q floats read once per frame). The blend works
// on the flat array of 3V position components, 4 at a time (a vec4 is 4 consecutive components, not a
// vertex). Those are cut into tiles of DH_BLEND_TILE_FLOATS; the modes buffer stores, tile after tile, the
// q modes' slices of that tile one after the other:
//   modes[((t·q + k)·T + e]  = Δ_k[t·T + e],  T = DH_BLEND_TILE_FLOATS, 0 ≤ e < T   (zero past 3V)
// so one workgroup streams one contiguous q·T·4-byte block (on a CPU device: a few prefetch streams, not q
// streams 12 MB apart), and within a mode the consecutive invocations read consecutive vec4s (coalesced
// on a GPU). The modes are read through a uniform texel buffer (RGBA32F) because lavapipe turns texel
// fetches into vector gathers but SSBO loads into a per-lane scalar loop (~8x slower; measured by
// bench_render). Mean and positions are padded to whole vec4s (4·ceil(3V/4) floats).
#ifndef DH_SHARED_LAYOUT_H
#define DH_SHARED_LAYOUT_H

#ifdef __cplusplus
#include <cstddef>
#include <cstdint>
#include <glm/glm.hpp>
namespace dh::gpu {
using uint = std::uint32_t;
using vec4 = glm::vec4;
using mat4 = glm::mat4;
#endif

// Workgroup sizes (local_size_x) of the compute shaders.
#define DH_BLEND_WORKGROUP_SIZE 256
#define DH_BLEND_TILE_FLOATS 1024          // position components per tile (see above)
#define DH_BLEND_VEC4_PER_INVOCATION 2     // each blend invocation sums 2 vec4s of one tile (e, e + T/8)
#define DH_BLEND_INVOCATIONS_PER_TILE (DH_BLEND_TILE_FLOATS / (4 * DH_BLEND_VEC4_PER_INVOCATION))
#define DH_MAX_MODES 1024                  // coefficients uniform block: vec4[DH_MAX_MODES / 4] (16 KiB)
#define DH_NORMALS_WORKGROUP_SIZE 256

// Compute bindings (set 0 of the blend / normal pipelines).
#define DH_BIND_MEAN 0          // vec4[ceil(3V/4)] mean positions, mm (zero padded)
#define DH_BIND_MODES 1         // uniform texel buffer RGBA32F, Δ_k tiled (see above)
#define DH_BIND_COEFFS 2        // uniform block BlendCoefficients: α for this frame (vkCmdUpdateBuffer'd)
#define DH_BIND_POSITIONS 3     // float[3V]   blended positions (also the vertex buffer; padded to vec4s)
#define DH_BIND_TRIANGLES 4     // uint[3F]
#define DH_BIND_FACE_NORMALS 5  // float[3F]   area-weighted face normals (|n| = 2·area)
#define DH_BIND_ADJ_OFFSETS 6   // uint[V+1]   CSR offsets into DH_BIND_ADJ_FACES
#define DH_BIND_ADJ_FACES 7     // uint[Σ]     faces around each vertex
#define DH_BIND_NORMALS 8       // float[3V]   unit vertex normals (also the vertex buffer)

// Graphics bindings (set 0 of the face pipelines).
#define DH_BIND_FRAME 0    // FrameUniforms
#define DH_BIND_TEXTURE 1  // combined image sampler, sRGB colour map

// Graphics vertex input locations.
#define DH_LOC_POSITION 0
#define DH_LOC_NORMAL 1
#define DH_LOC_UV 2
#define DH_LOC_DIFFERENCE 3  // DenseBlender::difference(), the heat map's displacement
#define DH_LOC_ALBEDO 4      // linear RGB albedo, w: 1 = use the texture at the UV instead (ModelGeometry)

// Fragment outputs (colour attachments of the face pass, in this order).
#define DH_OUT_COLOR 0     // RGBA16F, linear radiance, alpha = coverage
#define DH_OUT_NORMAL 1    // RGBA16F, unit normal in camera space (x right, y up, z towards the viewer)
#define DH_OUT_DISTANCE 2  // R32F, Euclidean distance from the camera centre, mm

struct BlendPush {
  uint vertex_count;
  uint mode_count;
  uint vec4_count;  // ceil(3V / 4)
  uint add_mean;    // 1: x = mean + Σ α_k Δ_k (eq. 3); 0: Σ α_k Δ_k alone (a difference of two shapes)
};

#ifdef __cplusplus
// Number of floats of the tiled modes buffer and the texel index of (mode k, position component i).
inline std::size_t blend_tile_count(std::size_t vertex_count) {
  return (3 * vertex_count + DH_BLEND_TILE_FLOATS - 1) / DH_BLEND_TILE_FLOATS;
}
inline std::size_t blend_tiled_index(std::size_t i, std::size_t k, std::size_t mode_count) {
  return ((i / DH_BLEND_TILE_FLOATS) * mode_count + k) * DH_BLEND_TILE_FLOATS + i % DH_BLEND_TILE_FLOATS;
}
#endif

struct NormalsPush {
  uint vertex_count;
  uint triangle_count;
  uint pad0;
  uint pad1;
};

// std140 uniform block of the face pass; vec4/mat4 only so C++ (glm) and GLSL agree without padding rules.
struct FrameUniforms {
  mat4 view;            // model (mm) -> camera space (right-handed, camera looks down -z)
  mat4 proj;            // camera -> clip (Vulkan: y down, depth 0..1)
  vec4 key_light;       // xyz: direction towards the light, camera space; w: intensity
  vec4 fill_light;      // same for the fill light
  vec4 shading;         // x: ambient, y: specular strength, z: specular exponent, w: wrap (diffuse softness)
  vec4 overlay_color;   // wireframe / marker colour (linear RGB), w: marker point size in pixels
  vec4 surface;         // x: 1 textured, 0 a plain skin tone; y: 1 heat map of |difference| (mm) instead of
                        // the skin, 0 none; z: the heat map's full scale, mm
};

// FXAA pass (engine/fxaa_pass.h, shaders/fxaa*.glsl): set 0 binding 0 is the input colour
// (combined image sampler, linear filter, clamp to edge; premultiplied linear RGBA, A = coverage).
#define DH_BIND_FXAA_INPUT 0

// Push constants of the FXAA fragment stages (std430: 8 floats, no padding rules involved).
struct FxaaPush {
  float inv_width;           // 1 / extent.width: pixel coordinates -> normalised texture coordinates
  float inv_height;          // 1 / extent.height
  float edge_threshold;      // FxaaOptions (fxaa_pass.h)
  float edge_threshold_min;
  float subpixel;
  float pad0;
  float pad1;
  float pad2;
};

#ifdef __cplusplus
}  // namespace dh::gpu
#endif

#endif  // DH_SHARED_LAYOUT_H
