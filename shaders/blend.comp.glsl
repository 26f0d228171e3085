#version 450
// Dense blend (paper eq. 3): x = mean + Σ_k α_k Δ_k over the 3V position components, 4 at a time; each
// invocation sums DH_BLEND_VEC4_PER_INVOCATION vec4s of one tile (layout: shared_layout.h). Two
// independent accumulators per invocation keep two loads in flight on a CPU device.
#extension GL_GOOGLE_include_directive : require
#include "shared_layout.h"

layout(local_size_x = DH_BLEND_WORKGROUP_SIZE) in;

layout(std430, set = 0, binding = DH_BIND_MEAN) readonly buffer Mean { vec4 mean[]; };
layout(set = 0, binding = DH_BIND_MODES) uniform samplerBuffer modes;  // RGBA32F texels, tiled
layout(std140, set = 0, binding = DH_BIND_COEFFS) uniform BlendCoefficients { vec4 alpha4[DH_MAX_MODES / 4]; };
layout(std430, set = 0, binding = DH_BIND_POSITIONS) writeonly buffer Positions { vec4 positions[]; };
layout(push_constant) uniform Push { BlendPush pc; };

const uint kTileVec4 = DH_BLEND_TILE_FLOATS / 4;
const uint kHalf = DH_BLEND_INVOCATIONS_PER_TILE;  // second vec4 of an invocation: kHalf after the first

void main() {
  uint g = gl_GlobalInvocationID.x;
  uint tile = g / DH_BLEND_INVOCATIONS_PER_TILE;
  uint e = g % DH_BLEND_INVOCATIONS_PER_TILE;
  uint j0 = tile * kTileVec4 + e;  // vec4 index into mean / positions
  if (j0 >= pc.vec4_count) return;
  uint j1 = j0 + kHalf;
  bool second = j1 < pc.vec4_count;
  int texel = int(tile * pc.mode_count * kTileVec4 + e);  // mode 0's slice of this tile
  vec4 x0 = pc.add_mean != 0u ? mean[j0] : vec4(0.0);
  vec4 x1 = second && pc.add_mean != 0u ? mean[j1] : vec4(0.0);
  for (uint k = 0u; k < pc.mode_count; ++k) {
    float a = alpha4[k >> 2u][k & 3u];
    x0 += a * texelFetch(modes, texel);
    x1 += a * texelFetch(modes, texel + int(kHalf));  // inside the (zero padded) tile even when !second
    texel += int(kTileVec4);
  }
  positions[j0] = x0;
  if (second) positions[j1] = x1;
}
