#version 450
// FXAA-class post-process anti-aliasing of one pixel (our own formulation of the method of T. Lottes,
// "FXAA", NVIDIA white paper 2009, quality variant 3.11):
//   1. local contrast of the 4-neighbourhood in perceptual luma; below the thresholds: pass through;
//   2. edge orientation from the second differences of the 3×3 block (horizontal or vertical);
//   3. search along the edge in both directions until the luma leaves the edge's local average: the
//      pixel's position along the staircase step gives how far the true edge lies into this pixel;
//   4. a sub-pixel term for features a pixel wide (the 3×3 low-pass against the centre);
// then one bilinear fetch moved across the edge by the larger of the two offsets (≤ max(0.5, subpixel)
// pixel).
// Colour and alpha are fetched together, so coverage is anti-aliased exactly like colour.
// Second draw of the pass: only where fxaa_gate.frag marked an edge (early depth test).
#extension GL_GOOGLE_include_directive : require
#include "shared_layout.h"
#include "fxaa_common.h"

layout(early_fragment_tests) in;  // the gate's marks decide before shading, so unmarked blocks cost nothing
layout(location = 0) out vec4 out_color;

// Search step lengths along the edge (pixels): one pixel at a time near the pixel, then longer strides
// whose bilinear fetches average the pixels they jump over (FXAA's quality preset 39 pattern).
const int kSearchSteps = 12;
const float kStride[kSearchSteps] = float[](1.0, 1.0, 1.0, 1.0, 1.0, 1.5, 2.0, 2.0, 2.0, 2.0, 4.0, 8.0);

// Bilinear fetch at a point in pixel coordinates (x right, y down; pixel centres at +0.5).
vec4 fetch(vec2 pixel) { return textureLod(source, pixel * vec2(params.inv_width, params.inv_height), 0.0); }
float luma_at(vec2 pixel) { return luma(fetch(pixel)); }

// Lumas of the 3×3 block around the pixel; n is the row above (y − 1).
struct Block {
  float m, n, s, w, e, nw, ne, sw, se;
};

// True when the block's luma changes mostly across rows (a horizontal edge): compares the summed second
// differences along y with those along x, the centre line weighted twice.
bool is_horizontal(Block b) {
  float across_rows = abs(b.nw + b.sw - 2.0 * b.w) + 2.0 * abs(b.n + b.s - 2.0 * b.m) + abs(b.ne + b.se - 2.0 * b.e);
  float across_columns = abs(b.nw + b.ne - 2.0 * b.n) + 2.0 * abs(b.w + b.e - 2.0 * b.m) + abs(b.sw + b.se - 2.0 * b.s);
  return across_rows >= across_columns;
}

// Offset across the edge (0 .. 0.5 pixel) from the pixel's place along the staircase step. `start`: the
// point on the edge between the pixel and its neighbour across it; `along`: unit step along the edge.
// The search in each direction stops where the luma differs from the edge's local average by more than
// `threshold` (the step ends there). Only the pixel nearer an end whose luma lies on the other side of
// the average than the centre's is moved (it is on the side of the step that the true edge crosses).
float edge_offset(vec2 start, vec2 along, float local_average, float threshold, bool centre_below) {
  vec2 neg = start - along, pos = start + along;
  float end_neg = luma_at(neg) - local_average, end_pos = luma_at(pos) - local_average;
  bool done_neg = abs(end_neg) >= threshold, done_pos = abs(end_pos) >= threshold;
  for (int i = 1; i < kSearchSteps && !(done_neg && done_pos); ++i) {
    if (!done_neg) {
      neg -= kStride[i] * along;
      end_neg = luma_at(neg) - local_average;
      done_neg = abs(end_neg) >= threshold;
    }
    if (!done_pos) {
      pos += kStride[i] * along;
      end_pos = luma_at(pos) - local_average;
      done_pos = abs(end_pos) >= threshold;
    }
  }
  float dist_neg = dot(start - neg, along), dist_pos = dot(pos - start, along);
  bool neg_nearer = dist_neg < dist_pos;
  float end = neg_nearer ? end_neg : end_pos;
  if ((end < 0.0) == centre_below) return 0.0;
  return 0.5 - min(dist_neg, dist_pos) / (dist_neg + dist_pos);
}

// Offset for single-pixel features (0 .. params.subpixel): how far the centre stands out of its 3×3
// low-pass, relative to the local contrast, shaped so that weak deviations are left alone.
float subpixel_offset(Block b) {
  float range = max(b.m, max(max(b.n, b.s), max(b.w, b.e))) - min(b.m, min(min(b.n, b.s), min(b.w, b.e)));
  float low_pass = (2.0 * (b.n + b.s + b.w + b.e) + b.nw + b.ne + b.sw + b.se) / 12.0;
  float t = smoothstep(0.0, 1.0, clamp(abs(low_pass - b.m) / range, 0.0, 1.0));
  return t * t * params.subpixel;
}

void main() {
  vec2 p = gl_FragCoord.xy;
  ivec2 ip = ivec2(p);
  vec4 centre = texelFetch(source, ip, 0);
  Block b;
  b.m = luma(centre);
  b.n = luma_texel(ip, ivec2(0, -1));
  b.s = luma_texel(ip, ivec2(0, 1));
  b.w = luma_texel(ip, ivec2(-1, 0));
  b.e = luma_texel(ip, ivec2(1, 0));
  if (!has_edge(b.m, b.n, b.s, b.w, b.e)) {
    out_color = centre;  // not taken behind the gate (same test); keeps the filter right on its own
    return;
  }
  b.nw = luma_texel(ip, ivec2(-1, -1));
  b.ne = luma_texel(ip, ivec2(1, -1));
  b.sw = luma_texel(ip, ivec2(-1, 1));
  b.se = luma_texel(ip, ivec2(1, 1));

  // Across the edge: towards the neighbour (of the two on either side) with the larger luma change.
  bool horizontal = is_horizontal(b);
  float before = horizontal ? b.n : b.w, after = horizontal ? b.s : b.e;
  bool towards_before = abs(before - b.m) >= abs(after - b.m);
  vec2 across = (horizontal ? vec2(0, 1) : vec2(1, 0)) * (towards_before ? -1.0 : 1.0);
  vec2 along = horizontal ? vec2(1, 0) : vec2(0, 1);
  float neighbour = towards_before ? before : after;
  float local_average = 0.5 * (b.m + neighbour);
  float threshold = 0.25 * max(abs(before - b.m), abs(after - b.m));

  float offset = max(edge_offset(p + 0.5 * across, along, local_average, threshold, b.m < local_average),
                     subpixel_offset(b));
  out_color = fetch(p + offset * across);
}
