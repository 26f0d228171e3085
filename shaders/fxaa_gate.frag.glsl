#version 450
// FXAA pass, first draw: copies every pixel of the input and marks the pixels with an edge in the
// pass's depth buffer (0: edge, 1: none). The second draw (fxaa.frag) runs behind an early depth test
// against these marks, so a CPU device (which shades whole blocks of pixels with every branch taken)
// shades only the blocks that hold an edge, instead of running the edge search everywhere.
#extension GL_GOOGLE_include_directive : require
#include "shared_layout.h"
#include "fxaa_common.h"

layout(location = 0) out vec4 out_color;

void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  vec4 centre = texelFetch(source, p, 0);
  out_color = centre;
  bool edge = has_edge(luma(centre), luma_texel(p, ivec2(0, -1)), luma_texel(p, ivec2(0, 1)),
                       luma_texel(p, ivec2(-1, 0)), luma_texel(p, ivec2(1, 0)));
  gl_FragDepth = edge ? 0.0 : 1.0;
}
