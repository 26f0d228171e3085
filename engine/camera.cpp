#include "camera.h"

#include <algorithm>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <limits>

#include "common/error.h"

namespace dh {

CameraView parse_camera_view(const std::string& name) {
  if (name == "front") return CameraView::front;
  if (name == "three-quarter") return CameraView::three_quarter;
  if (name == "profile") return CameraView::profile;
  if (name == "mouth") return CameraView::mouth;
  throw Error("expected a camera view (front, three-quarter, profile or mouth), got '" + name + "'");
}

const char* camera_view_name(CameraView view) {
  switch (view) {
    case CameraView::front: return "front";
    case CameraView::three_quarter: return "three-quarter";
    case CameraView::profile: return "profile";
    case CameraView::mouth: return "mouth";
  }
  return "front";
}

CameraSubjects camera_subjects(const DenseModel& model) {
  CameraSubjects out;
  const int V = model.vertex_count(), q = model.mode_count();
  std::vector<double> motion(size_t(V), 0.0);
  double largest = 0;
  for (int v = 0; v < V; ++v) {
    for (int c = 0; c < 3; ++c) out.face.push_back(model.mean.positions(v, c));
    double sum = 0;
    for (int k = 0; k < q; ++k) {
      const double sigma = k < model.sigma.size() && model.sigma[k] > 0 ? model.sigma[k] : 1.0;
      sum += sigma * sigma * model.position_modes.block(3 * v, k, 3, 1).cast<double>().squaredNorm();
    }
    motion[size_t(v)] = std::sqrt(sum);
    largest = std::max(largest, motion[size_t(v)]);
  }
  // The mouth itself where the model has its cavity (head_parts.h): it lies right behind the lips. The
  // vertices that move most are the chin's as much as the lips' (the jaw opening moves the chin furthest),
  // and framing them put the sample's lips in the top quarter of the close-up.
  // The cavity as the modes move it (each at ±3σ, the sliders' default reach), so that the open mouth stays
  // in the frame.
  for (const ModelPart& part : model.parts) {
    if (part.name != "mouth_cavity") continue;
    const Eigen::Index n = part.mesh.positions.rows();
    for (int k = -1; k < q; ++k)
      for (const float side : {-3.0f, 3.0f}) {
        if (k < 0 && side > 0) continue;  // the mean once
        const float sigma =
            k >= 0 && k < model.sigma.size() && model.sigma[k] > 0 ? float(model.sigma[k]) : 1.0f;
        for (Eigen::Index v = 0; v < n; ++v)
          for (int c = 0; c < 3; ++c)
            out.mouth.push_back(part.mesh.positions(v, c) +
                                (k >= 0 && k < part.position_modes.cols()
                                     ? side * sigma * part.position_modes(3 * v + c, k)
                                     : 0.0f));
      }
    out.mouth_margin = 1.3f;
  }
  if (out.mouth.empty())
    for (int v = 0; v < V; ++v)
      if (largest > 0 && motion[size_t(v)] >= 0.5 * largest)
        for (int c = 0; c < 3; ++c) out.mouth.push_back(model.mean.positions(v, c));
  if (out.mouth.empty()) out.mouth = out.face;
  return out;
}

Camera model_camera(const CameraSubjects& subjects, float aspect, const CameraOptions& options) {
  if (options.view != CameraView::mouth) return frame_camera(subjects.face, aspect, options);
  CameraOptions close_up = options;
  close_up.margin = subjects.mouth_margin * options.margin / 1.08f;
  return frame_camera(subjects.mouth, aspect, close_up);
}

Camera frame_camera(std::span<const float> positions, float aspect, const CameraOptions& options) {
  const float yaw = glm::radians(options.yaw_deg) + (options.view == CameraView::three_quarter ? glm::radians(35.0f)
                                                     : options.view == CameraView::profile     ? glm::radians(90.0f)
                                                                                               : 0.0f);
  const float pitch = glm::radians(std::clamp(options.pitch_deg, -85.0f, 85.0f));
  // Camera axes in model space: it orbits around y towards +x (the face's left side), then up over the
  // head by the pitch; the image's up stays in the plane of the model's y axis.
  const glm::vec3 back(std::sin(yaw) * std::cos(pitch), std::sin(pitch), std::cos(yaw) * std::cos(pitch));
  const glm::vec3 right = glm::normalize(glm::cross(glm::vec3(0.0f, 1.0f, 0.0f), back));
  const glm::vec3 up = pitch == 0.0f ? glm::vec3(0.0f, 1.0f, 0.0f) : glm::cross(back, right);

  glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  for (size_t i = 0; i + 2 < positions.size(); i += 3) {
    const glm::vec3 p(positions[i], positions[i + 1], positions[i + 2]);
    const glm::vec3 q(glm::dot(p, right), glm::dot(p, up), glm::dot(p, back));
    lo = glm::min(lo, q);
    hi = glm::max(hi, q);
  }
  if (positions.size() < 3) lo = hi = glm::vec3(0.0f);
  const glm::vec3 centre_cam = 0.5f * (lo + hi);
  const glm::vec3 half = glm::max(0.5f * (hi - lo), glm::vec3(1e-3f));
  const float tan_v = std::tan(glm::radians(options.vertical_fov_deg) * 0.5f);
  const float fit = std::max(half.y * options.margin / tan_v, half.x * options.margin / (tan_v * aspect));
  // From the box centre: the front of the box must fit too. Zoomed in, the camera stays outside the box.
  const float distance = fit / std::max(options.zoom, 1e-3f) + half.z;

  const glm::vec3 centre = centre_cam.x * right + centre_cam.y * up + centre_cam.z * back;
  Camera cam;
  cam.eye = centre + distance * back;
  cam.view = glm::lookAtRH(cam.eye, centre, up);
  const float near_plane = std::max(distance - 4.0f * half.z - 1.0f, distance * 0.05f);
  const float far_plane = distance + 4.0f * std::max({half.x, half.y, half.z}) + 1.0f;
  cam.proj = glm::perspectiveRH_ZO(glm::radians(options.vertical_fov_deg), aspect, near_plane, far_plane);
  cam.proj[1][1] *= -1.0f;  // Vulkan clip space has y down; the image stays upright
  return cam;
}

}  // namespace dh
