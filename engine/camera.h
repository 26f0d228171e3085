// Camera framing: a perspective camera looking at the face from the front, three-quarter (35°) or in
// profile (90°), at the distance that fits the face's bounding box (taken in the camera's orientation)
// into the image with a margin; or a close-up of the mouth: from the front, framing the vertices the modes
// move most. Model convention (glTF/ICT): y up, the face looks along +z, mm.
#pragma once

#include <glm/glm.hpp>
#include <span>
#include <string>
#include <vector>

#include "common/dense_model.h"

namespace dh {

enum class CameraView { front, three_quarter, profile, mouth };
CameraView parse_camera_view(const std::string& name);  // "front" | "three-quarter" | "profile" | "mouth"
const char* camera_view_name(CameraView view);

struct Camera {
  glm::mat4 view{1.0f};  // model -> camera (right-handed, looking down -z)
  glm::mat4 proj{1.0f};  // camera -> Vulkan clip (y down, depth 0..1)
  glm::vec3 eye{0.0f};   // camera centre in model coordinates, mm
};

struct CameraOptions {
  CameraView view = CameraView::front;
  float vertical_fov_deg = 25.0f;  // a portrait lens: little perspective distortion
  float margin = 1.08f;            // bounding box × margin fits the frame
  // Orbit (the player's mouse): added to the view's yaw (degrees, towards the face's left), pitch
  // (degrees, positive looks from above), and zoom (> 1 moves closer; the framed box then overflows).
  float yaw_deg = 0.0f;
  float pitch_deg = 0.0f;
  float zoom = 1.0f;
};

// positions: 3V floats (x0 y0 z0 …, mm), the shape to frame (usually the mean). The mouth view frames
// them from the front.
Camera frame_camera(std::span<const float> positions, float aspect, const CameraOptions& options = {});

// The points each view frames on a model: the mean (3V floats), and for the mouth close-up the mouth
// cavity's vertices (the part "mouth_cavity", behind the lips), or, for a model without one, the vertices
// whose motion over the modes, √(Σ_k (σ_k·|Δ_k(v)|)²), is at least half the largest (the lips and the chin
// of a speech model; the mean when nothing moves).
struct CameraSubjects {
  std::vector<float> face;
  std::vector<float> mouth;
  // The close-up's margin over the front view's: the cavity is the mouth's own size, the moving vertices
  // reach past the lips to the chin already.
  float mouth_margin = 2.2f;
};
CameraSubjects camera_subjects(const DenseModel& model);
// frame_camera of the view's subject; the mouth close-up with its margin (the lips, chin and some cheek).
Camera model_camera(const CameraSubjects& subjects, float aspect, const CameraOptions& options = {});

}  // namespace dh
