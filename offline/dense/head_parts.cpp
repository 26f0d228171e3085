// The head parts put together (see head_parts.h).
#include "dense/head_parts.h"

#include "dense/hole_patches.h"
#include "dense/mouth_opening.h"

namespace dh {

HeadPartsResult add_head_parts(DenseModel& model, const FrontViewFrame& frame, const HeadPartsOptions& opt) {
  HeadPartsResult r;
  model.parts.clear();
  const Eigen::Vector3d mouth_centre = most_moving_centroid(model.mean.positions.cast<double>(),
                                                            model.position_modes.cast<double>(), model.sigma);
  r.openings = find_face_openings(model.mean.positions, model.mean.triangles, mouth_centre, frame, opt.openings);
  const FaceOpenings& o = r.openings;

  if (opt.mouth && o.mouth >= 0) {
    const std::vector<int>& rim = o.loops[o.mouth].vertices;
    r.jaw = fit_jaw_motion(model.mean.positions, model.position_modes, chin_region(model.mean.positions, rim, frame, opt.jaw));
    r.messages.push_back(r.jaw->message);
    MouthInterior interior = build_mouth_interior(model, rim, *r.jaw, frame, opt.mouth_interior);
    r.messages.push_back(interior.message);
    model.parts.push_back(std::move(interior.cavity));
    model.parts.push_back(std::move(interior.upper_teeth));
    model.parts.push_back(std::move(interior.lower_teeth));
    r.interior = std::move(interior);
  } else if (opt.mouth) {
    r.warnings.push_back("the reference shows no mouth opening (closed lips): no mouth interior or teeth are added");
  }
  if (opt.eyes && !o.eyes.empty()) {
    std::vector<std::vector<int>> loops;
    for (int l : o.eyes) loops.push_back(o.loops[l].vertices);
    Eyeballs eyes = build_eyeballs(model, loops, frame, opt.eyeballs);
    r.messages.push_back(eyes.message);
    r.eye_centres = eyes.centres;
    r.eye_radii = eyes.radii;
    model.parts.push_back(std::move(eyes.part));
  } else if (opt.eyes) {
    r.messages.push_back("eyes: no eye openings in the reference (closed eyes, or outside the scan): no eyeballs");
  }
  if (opt.holes && !o.holes.empty()) {
    std::vector<std::vector<int>> loops;
    for (int l : o.holes) loops.push_back(o.loops[l].vertices);
    HolePatches patches = build_hole_patches(model, loops);
    r.messages.push_back(patches.message);
    r.holes_closed = patches.holes;
    model.parts.push_back(std::move(patches.part));
  }
  return r;
}

}  // namespace dh
