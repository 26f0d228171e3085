// The whole offline stage (paper §3 + §4): marker capture + viseme scans → DenseModel.
//
//   markers ─ compute_sparse_modes (sparse/) ─▶ SparseModel ─ triangulate (or a file) ─▶ sparse mesh
//   scans ─ fit_sparse_model_to_scan (per scan, in parallel) ─▶ T, α per viseme ─ the painted dots in
//   the scans' textures (detect_marker_dots, fit_sparse_model_to_dots) ─▶ α, sparse mesh ─ register (T⁻¹) ─▶
//   transfer_visemes (reference = --reference) ─▶ matched visemes ─ slid by the scans' textures
//   (TextureSlider) ─ densify (β = α) ─▶ dense mean + modes ─ the lip band's and the uncovered skin's
//   entries from that model (first_model_entries), slid the same way, densify again
//   ─▶ DenseModel (reference topology, UVs, texture; normal deltas per mode) + leave-one-viseme-out errors
//   + the mouth opening of every viseme rebuilt through the model beside its scan's (mouth_opening.h).
//
// Nothing is read or written here: `densehead build` (player/cmd_build.cpp) reads the files (the scans with
// read_scan_folder, formats/scan_folder.h), calls this, and
// writes model.glb and the reports atomically, so a failure leaves no partial output.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "common/dense_model.h"
#include "common/marker_sequence.h"
#include "common/mesh.h"
#include "dense/densify.h"
#include "dense/first_model_entries.h"
#include "dense/head_parts.h"
#include "dense/marker_dot_fit.h"
#include "dense/marker_dots.h"
#include "dense/marker_paint_removal.h"
#include "dense/mouth_opening.h"
#include "dense/normal_transfer.h"
#include "dense/sparse_scan_fit.h"
#include "dense/sparse_triangulation.h"
#include "dense/texture_slide.h"
#include "dense/truth_comparison.h"
#include "formats/scan_folder.h"
#include "sparse/sparse_modes.h"

namespace dh {

struct BuildOptions {
  SparseModesOptions sparse;                 // modes (q), rigid pattern, EM settings
  std::string reference = "a";               // reference viseme label (its topology becomes the model's)
  std::filesystem::path triangulation_file;  // empty = Delaunay of the mean sparse shape
  SparseTriangulationOptions triangulation;
  ScanFitOptions fit;                        // estimate_scale = --scale
  bool marker_dots = true;                   // α and the transfer's sparse meshes from the painted dots
  MarkerDotOptions dots;                     // … found in the scans' textures (marker_dots.h)
  MarkerDotFitOptions dot_fit;               // … matched to the markers (marker_dot_fit.h)
  NormalTransferOptions transfer;
  DensifyOptions densify;
  bool second_pass = true;                   // entries from the first model, eq. 3 again (first_model_entries.h)
  FirstModelEntryOptions first_model_entries;
  TextureSlideOptions texture_slide;  // entries slid to where the scans' texture matches (texture_slide.h)
  bool weight_visemes_by_fit = true;         // densify weights (median ICP RMS / RMS_i)², capped at 1
  bool leave_one_out = true;                 // leave-one-viseme-out errors (report)
  bool remove_marker_paint = true;           // the painted dots filled with skin in the model's texture
  PaintRemovalOptions paint_removal;         // … (marker_paint_removal.h)
  bool head_parts = true;                    // mouth cavity, teeth, eyeballs, hole patches (head_parts.h)
  HeadPartsOptions parts;
  bool mouth_openings = true;                // every viseme rebuilt and its scan seen from the front (report)
  bool mouth_opening_images = false;         // … and their pictures kept (report.html)
  int threads = 2;                           // every stage's workers, the sparse stage's too (sparse.threads is
                                             // not used; 0 = all cores); same result for any
  std::function<void(const std::string&)> progress;  // one line per stage (optional)
};

struct StageTime {
  std::string stage;
  double seconds = 0;
};

struct VisemeBuildInfo {
  std::string label;
  std::filesystem::path file;
  int vertices = 0, triangles = 0;
  ScanFitResult fit;                 // fit.alpha: the dots' when dot_fit.used, else the surface fit's
  Eigen::VectorXd surface_alpha;     // the surface fit's α (q), before the dots
  int dots_found = 0;                // painted dots found on the scan (marker_dots.h)
  MarkerDotFitResult dot_fit;
  double hit_rate = 0;               // transfer hits / covered reference vertices
  double refused = 0;                // of the same, the hits refused by the normal agreement test
                                     // (NormalTransferOptions::normal_agreement_factor)
  double slide_rms_mm = 0;           // how far the kept hits slid along the scan (RMS, mm; normal_slide.h)
  double loo_median = -1, loo_p95 = -1;  // leave-one-out point-to-surface error (mm), −1 = not computed
  int folded_triangles = 0;  // of the model's face at this viseme's α, turned over (folded_triangles.h)
};

struct BuildResult {
  SparseModesResult sparse;
  SparseTriangulationResult triangulation;  // from the file: only `triangles` and `frontal_axis` set
  std::vector<VisemeBuildInfo> visemes;     // in scan order
  int reference = 0;                         // index into visemes
  RowMatrixX3f reference_head;               // reference scan in the head frame
  MatchedVisemes matched;                   // the entries of the final densification (the second pass's included)
  std::vector<std::vector<std::uint8_t>> transferred;  // d × V: which of them the transfer found (its own)
  DensifyResult dense;
  // The second pass's entries from the first model, of those sought: the lip band's, the uncovered skin's.
  FirstModelEntryCount second_pass_band, second_pass_skin;
  TextureSlideResult texture_slide;              // the transfer's entries slid by texture (texture_slide.h)
  TextureSlideResult second_pass_texture_slide;  // … and the second pass's
  DensifyOptions densify_options;  // as used: the options' with the viseme weights and the mode prior filled in
  DenseModel model;
  PaintRemovalResult paint_removal;  // the painted dots taken out of the model's texture
  HeadPartsResult parts;        // what add_head_parts found and built (the parts are in model.parts)
  MouthOpeningResult openings;  // every viseme rebuilt through the model vs its scan, seen from the front
  std::vector<HeldOutShape> held_out;  // d: each viseme rebuilt by the leave-one-out model without it (or empty)
  std::vector<StageTime> timings;
  std::vector<std::string> warnings;
};

// Throws dh::Error with a clear message for: fewer visemes than q + 1, a missing reference label, a scan
// whose fit fails (names the scan, its residual and inlier share: e.g. a scan that does not show the face).
BuildResult build_dense_model(const MarkerSequence& markers, const std::vector<LabelledScan>& scans,
                              const BuildOptions& options = {});

// Point-to-surface distances (mm) of `points` (head frame) to a scan, through its fit (y = sRx + t).
std::vector<double> distances_to_scan(const Eigen::MatrixX3d& points, const MeshSurface& scan,
                                      const ScanFitResult& fit);

}  // namespace dh
