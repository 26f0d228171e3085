// The parts of the head beside the scanned face (issue 14), added to a dense model: the mouth cavity and
// the teeth (mouth_interior.h, on the jaw of jaw_motion.h), the eyeballs (eyeballs.h) and patches over the
// scan's holes (hole_patches.h), each where find_face_openings (face_openings.h) finds its opening.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "common/dense_model.h"
#include "common/front_view.h"
#include "dense/eyeballs.h"
#include "dense/face_openings.h"
#include "dense/jaw_motion.h"
#include "dense/mouth_interior.h"

namespace dh {

struct HeadPartsOptions {
  bool mouth = true, eyes = true, holes = true;
  FaceOpeningOptions openings;
  JawRegionOptions jaw;
  MouthInteriorOptions mouth_interior;
  EyeballOptions eyeballs;
};

struct HeadPartsResult {
  FaceOpenings openings;
  std::optional<JawMotion> jaw;           // when the face has a mouth opening
  std::optional<MouthInterior> interior;  // its diagnostics (the parts themselves moved into the model)
  std::vector<Eigen::Vector3d> eye_centres;  // per eyeball (mm)
  std::vector<double> eye_radii;
  int holes_closed = 0;
  std::vector<std::string> messages;      // one line per part, for the build log
  std::vector<std::string> warnings;      // e.g. a face with no mouth opening: no teeth
};

// Replaces model.parts. `frame`: the face's front view (axis towards the viewer, up).
HeadPartsResult add_head_parts(DenseModel& model, const FrontViewFrame& frame, const HeadPartsOptions& options = {});

}  // namespace dh
