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
  throw Error("--camera: expected front, three-quarter or profile, got '" + name + "'");
}

Camera frame_camera(std::span<const float> positions, float aspect, const CameraOptions& options) {
  const float yaw = glm::radians(options.yaw_deg) + (options.view == CameraView::front           ? 0.0f
                                                     : options.view == CameraView::three_quarter ? glm::radians(35.0f)
                                                                                                 : glm::radians(90.0f));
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
