// Smooth patches over the scan's holes (issue 14): each hole (a small boundary loop of the reference, not
// the mouth, an eye or the border) is covered by rings of new vertices down to a centre, and every new
// vertex's mean, modes and UV solve Laplace's equation with the hole's rim as the boundary (uniform
// weights, one sparse Cholesky factorisation per patch, all the columns at once): a membrane that moves with
// the skin around it and takes its colour from the texture the rim's UVs span.
#pragma once

#include <string>
#include <vector>

#include "common/dense_model.h"

namespace dh {

struct HolePatches {
  ModelPart part;  // "hole_patches": every patch, its rim vertices marked in face_vertex
  int holes = 0, new_vertices = 0;
  std::string message;
};

// `holes`: the hole loops (face vertex indices in the order their boundary edges run).
HolePatches build_hole_patches(const DenseModel& face, const std::vector<std::vector<int>>& holes);

}  // namespace dh
