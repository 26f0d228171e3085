#version 450
// Face pass vertex stage: model (mm) -> camera space for shading, -> clip for rasterisation.
#extension GL_GOOGLE_include_directive : require
#include "shared_layout.h"

layout(location = DH_LOC_POSITION) in vec3 in_position;
layout(location = DH_LOC_NORMAL) in vec3 in_normal;
layout(location = DH_LOC_UV) in vec2 in_uv;
layout(location = DH_LOC_DIFFERENCE) in vec3 in_difference;  // heat map: the compared shape's offset, mm
layout(location = DH_LOC_ALBEDO) in vec4 in_albedo;          // a head part's colour, or w = 1: the texture

layout(std140, set = 0, binding = DH_BIND_FRAME) uniform Frame { FrameUniforms frame; };

layout(location = 0) out vec3 v_camera_position;
layout(location = 1) out vec3 v_camera_normal;
layout(location = 2) out vec2 v_uv;
layout(location = 3) out float v_difference_mm;
layout(location = 4) out vec4 v_albedo;

void main() {
  vec4 p = frame.view * vec4(in_position, 1.0);
  v_camera_position = p.xyz;
  v_camera_normal = mat3(frame.view) * in_normal;  // view is rigid: no inverse-transpose needed
  v_uv = in_uv;
  v_albedo = in_albedo;
  v_difference_mm = frame.surface.y > 0.0 ? length(in_difference) : 0.0;
  gl_Position = frame.proj * p;
}
