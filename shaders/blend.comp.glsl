#version 450
// Dense blend (paper eq. 3): x_v = mean_v + Σ_k α_k Δ_k,v, one invocation per vertex.
#extension GL_GOOGLE_include_directive : require
#include "shared_layout.h"

layout(local_size_x = DH_BLEND_WORKGROUP_SIZE) in;

layout(std430, set = 0, binding = DH_BIND_MEAN) readonly buffer Mean { float mean_xyz[]; };
layout(std430, set = 0, binding = DH_BIND_MODES) readonly buffer Modes { float modes[]; };
layout(std430, set = 0, binding = DH_BIND_COEFFS) readonly buffer Coeffs { float alpha[]; };
layout(std430, set = 0, binding = DH_BIND_POSITIONS) writeonly buffer Positions { float positions[]; };
layout(push_constant) uniform Push { BlendPush pc; };

void main() {
  uint v = gl_GlobalInvocationID.x;
  if (v >= pc.vertex_count) return;
  uint base = 3u * v;
  uint stride = 3u * pc.vertex_count;  // floats per mode (mode-major layout)
  vec3 x = vec3(mean_xyz[base], mean_xyz[base + 1u], mean_xyz[base + 2u]);
  for (uint k = 0u; k < pc.mode_count; ++k) {
    uint o = k * stride + base;
    x += alpha[k] * vec3(modes[o], modes[o + 1u], modes[o + 2u]);
  }
  positions[base] = x.x;
  positions[base + 1u] = x.y;
  positions[base + 2u] = x.z;
}
