// The one description of GPU-visible data shared by the GLSL shaders and the C++ engine: binding numbers,
// workgroup sizes, push-constant blocks and uniform structs. Included by both (GLSL through
// GL_GOOGLE_include_directive), so a layout change is made once and both sides see it.
//
// Buffers of positions/normals are plain `float` arrays (x0 y0 z0 x1 …), never vec3, so std430 adds no
// padding and the C++ side can upload Eigen storage as is. Modes are mode-major: mode k occupies floats
// [k·3V, (k+1)·3V), which is exactly the column-major storage of DenseModel::position_modes (3V × q) and
// lets neighbouring invocations (vertices) read neighbouring addresses.
#ifndef DH_SHARED_LAYOUT_H
#define DH_SHARED_LAYOUT_H

#ifdef __cplusplus
#include <cstdint>
#include <glm/glm.hpp>
namespace dh::gpu {
using uint = std::uint32_t;
using vec4 = glm::vec4;
using mat4 = glm::mat4;
#endif

// Workgroup sizes (local_size_x) of the compute shaders.
#define DH_BLEND_WORKGROUP_SIZE 256
#define DH_NORMALS_WORKGROUP_SIZE 256

// Compute bindings (set 0 of the blend / normal pipelines).
#define DH_BIND_MEAN 0          // float[3V]   mean positions, mm
#define DH_BIND_MODES 1         // float[3V·q] Δ_k, mode-major
#define DH_BIND_COEFFS 2        // float[q]    α for this frame (vkCmdUpdateBuffer'd per frame)
#define DH_BIND_POSITIONS 3     // float[3V]   blended positions (also the vertex buffer)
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

// Fragment outputs (colour attachments of the face pass, in this order).
#define DH_OUT_COLOR 0     // RGBA16F, linear radiance, alpha = coverage
#define DH_OUT_NORMAL 1    // RGBA16F, unit normal in camera space (x right, y up, z towards the viewer)
#define DH_OUT_DISTANCE 2  // R32F, Euclidean distance from the camera centre, mm

struct BlendPush {
  uint vertex_count;
  uint mode_count;
  uint pad0;
  uint pad1;
};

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
};

#ifdef __cplusplus
}  // namespace dh::gpu
#endif

#endif  // DH_SHARED_LAYOUT_H
