// SkinTexture: the colour map of the sample scans, like the paper's Fig. 1: a procedural skin albedo
// (subtle multi-scale noise, redder lips, darker brows) with the painted white markers as small white
// dots at the markers' positions. Painted in UV space by rasterising the ICT triangles; every texel's
// colour is a function of its 3-D point on the neutral face, so the texture is continuous across UV seams.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "common/mesh.h"
#include "synth/face_basis.h"
#include "synth/marker_layout.h"

namespace dh {

struct SkinTextureOptions {
  int size = 1024;                 // width = height, texels
  std::uint64_t seed = 1;
  double marker_radius_mm = 1.3;   // painted dot radius
  double margin = 0.02;            // UV box margin (fraction) around the face's UVs
};

struct SkinTexture {
  Image image;  // RGB
  // UV' = (uv.x · s.x + o.x, uv.y · s.y + o.y) maps the ICT UVs into this texture (it covers the face's
  // UV bounding box only): stored as (s.x, s.y, o.x, o.y).
  Eigen::Vector4f uv_transform;
};

SkinTexture make_skin_texture(const FaceBasis& face, const MarkerLayout& layout, const SkinTextureOptions& options);

}  // namespace dh
