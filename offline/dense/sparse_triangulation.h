// The sparse mesh the dense stage works on (paper §4.2): a triangulation of the markers, made from the mean
// sparse shape by a Delaunay triangulation in its frontal projection, with the mouth opening left open —
// no triangle joins the upper and the lower lip, or the normal transfer would paste lip skin across the
// mouth. (Or read from a file: formats/triangulation_file.h.) Per-vertex normals of the sparse mesh.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "common/sparse_model.h"

namespace dh {

struct SparseTriangulationOptions {
  // Border clean-up: the Delaunay triangulation covers the convex hull; triangles on the border with an
  // edge longer than this × the median edge length span no face and are peeled off (repeatedly).
  double max_edge_factor = 2.5;
  // Mouth opening: an edge whose length changes, over the modes at ±1σ, by more than this fraction of its
  // mean length crosses the lip gap (lips part and close; skin stretches far less). Triangles with such an
  // edge are removed.
  double mouth_strain_threshold = 0.45;
  // Markers left out of the triangulation (e.g. rigid markers off the face).
  std::vector<int> excluded_markers;
};

struct SparseTriangulationResult {
  SparseTriangles triangles;                  // counter-clockwise seen from the front
  Eigen::Vector3d frontal_axis;               // unit, head frame, pointing out of the face
  std::vector<std::pair<int, int>> mouth_edges;  // the lip-gap edges found (marker index pairs)
  int removed_border = 0;                     // triangles peeled off the hull
  int removed_mouth = 0;                      // triangles removed across the mouth opening
  std::vector<double> edge_strain;            // per Delaunay edge, diagnostics (same order as edges)
  std::vector<std::pair<int, int>> edges;     // Delaunay edges (before removals)
};

// Delaunay in the frontal projection of the model's mean shape, border and mouth removed.
SparseTriangulationResult triangulate_sparse_model(const SparseModel& model,
                                                   const SparseTriangulationOptions& options = {});

// Plain 2D Delaunay (Bowyer–Watson) of points (n × 2); triangles counter-clockwise in the plane.
SparseTriangles delaunay_2d(const Eigen::MatrixX2d& points);

// Area-weighted unit vertex normals of a sparse mesh (N × 3); zero rows for markers in no triangle.
Eigen::MatrixX3d sparse_vertex_normals(const Eigen::MatrixX3d& positions, const SparseTriangles& triangles);

}  // namespace dh
