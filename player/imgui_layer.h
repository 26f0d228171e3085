// ImGuiLayer: Dear ImGui (Debian's 1.86, its GLFW and Vulkan backends) drawn as the frame loop's overlay
// pass onto the swapchain image. ImGui 1.86's Vulkan backend needs a VkRenderPass (no dynamic rendering), so
// the layer keeps one (load the face pass's image, store it, stay in COLOR_ATTACHMENT_OPTIMAL: the target
// transitions it for presentation) and one framebuffer per swapchain image, rebuilt when the swapchain is.
//
// The swapchain is sRGB and ImGui's colours are meant as sRGB values: the style's colours are converted
// to linear once, so the hardware's encoding gives back the colours ImGui intends.
#pragma once

#include <vulkan/vulkan.h>

#include <cstdint>
#include <vector>

struct GLFWwindow;

namespace dh {

class GpuContext;
class SwapchainTarget;

class ImGuiLayer {
 public:
  // Installs ImGui's GLFW callbacks on `window` (chaining any already there).
  ImGuiLayer(GLFWwindow* window, const GpuContext& ctx, const SwapchainTarget& target);
  ~ImGuiLayer();
  ImGuiLayer(const ImGuiLayer&) = delete;
  ImGuiLayer& operator=(const ImGuiLayer&) = delete;

  void new_frame();  // before any ImGui:: call of the frame
  // ImGui::Render() and the draw commands onto the target's current image (frame loop's overlay pass).
  void record(VkCommandBuffer cmd, const SwapchainTarget& target);
  // True when ImGui wants the mouse (a slider is dragged): the camera orbit then ignores it.
  bool wants_mouse() const;

 private:
  void create_framebuffers(const SwapchainTarget& target);
  void destroy_framebuffers();
  void shutdown();

  const GpuContext& ctx_;
  VkRenderPass render_pass_ = VK_NULL_HANDLE;
  VkDescriptorPool pool_ = VK_NULL_HANDLE;
  std::vector<VkFramebuffer> framebuffers_;
  uint64_t generation_ = 0;  // of the swapchain the framebuffers were made for
  bool glfw_ready_ = false, vulkan_ready_ = false;
};

}  // namespace dh
