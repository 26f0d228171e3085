// Shared by the two fragment stages of the FXAA pass (engine/fxaa_pass.h): the input, the push constants,
// perceptual luma and the edge test, so that the gate (fxaa_gate.frag) and the filter (fxaa.frag) agree
// on which pixels have an edge.

layout(set = 0, binding = DH_BIND_FXAA_INPUT) uniform sampler2D source;  // premultiplied linear RGBA
layout(push_constant) uniform Push { FxaaPush params; };

// Perceptual luma of a premultiplied linear colour, i.e. of the picture over black: sqrt of the Rec. 709
// luminance stands in for the sRGB curve (a linear luma would see no edge in the dark and overreact in
// the light).
float luma(vec4 c) { return sqrt(max(dot(c.rgb, vec3(0.2126, 0.7152, 0.0722)), 0.0)); }

// Luma of the pixel at p + d, the image border repeated (texel fetches: cheaper than filtered ones on a
// CPU device).
float luma_texel(ivec2 p, ivec2 d) {
  return luma(texelFetch(source, clamp(p + d, ivec2(0), textureSize(source, 0) - 1), 0));
}

// Local contrast of the 4-neighbourhood (lumas m centre, n s w e) large enough to treat as an edge.
bool has_edge(float m, float n, float s, float w, float e) {
  float lo = min(m, min(min(n, s), min(w, e)));
  float hi = max(m, max(max(n, s), max(w, e)));
  return hi - lo >= max(params.edge_threshold_min, hi * params.edge_threshold);
}
