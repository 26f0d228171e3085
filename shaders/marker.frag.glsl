#version 450
#extension GL_GOOGLE_include_directive : require
#include "shared_layout.h"

layout(std140, set = 0, binding = DH_BIND_FRAME) uniform Frame { FrameUniforms frame; };
layout(location = DH_OUT_COLOR) out vec4 out_color;

void main() {
  if (length(gl_PointCoord - vec2(0.5)) > 0.5) discard;  // round dot
  out_color = vec4(frame.overlay_color.rgb, 1.0);
}
