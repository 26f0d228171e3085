#version 450
// Sparse markers as round dots (point list).
#extension GL_GOOGLE_include_directive : require
#include "shared_layout.h"

layout(location = DH_LOC_POSITION) in vec3 in_position;
layout(std140, set = 0, binding = DH_BIND_FRAME) uniform Frame { FrameUniforms frame; };

void main() {
  gl_Position = frame.proj * (frame.view * vec4(in_position, 1.0));
  gl_PointSize = frame.overlay_color.w;
}
