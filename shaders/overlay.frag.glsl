#version 450
// Wireframe overlay: a flat colour; the pipeline masks the normal and distance attachments.
#extension GL_GOOGLE_include_directive : require
#include "shared_layout.h"

layout(std140, set = 0, binding = DH_BIND_FRAME) uniform Frame { FrameUniforms frame; };
// Declared to match face.vert's outputs (same interface as face.frag), unused.
layout(location = 0) in vec3 v_camera_position;
layout(location = 1) in vec3 v_camera_normal;
layout(location = 2) in vec2 v_uv;
layout(location = 3) in float v_difference_mm;
layout(location = 4) in vec4 v_albedo;

layout(location = DH_OUT_COLOR) out vec4 out_color;

void main() { out_color = vec4(frame.overlay_color.rgb, 1.0); }
