#include "imgui_layer.h"

#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_vulkan.h>

#include <cmath>
#include <cstdio>

#include "gpu_context.h"
#include "swapchain_target.h"
#include "vk_check.h"

namespace dh {

namespace {

void check_imgui_vulkan(VkResult result) {
  if (result != VK_SUCCESS) throw_vulkan_error("Dear ImGui's Vulkan backend", __FILE__, __LINE__, result);
}

float srgb_to_linear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }

// DejaVu Sans (Debian: fonts-dejavu-core) with the glyphs phoneme labels need (IPA, spacing modifiers,
// combining diacritics); ImGui's built-in font has ASCII only and would draw IPA as '?'.
constexpr const char* kUiFont = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

void load_ui_font() {
  static const ImWchar ranges[] = {0x0020, 0x00FF,   // Basic Latin, Latin-1
                                   0x0100, 0x024F,   // Latin Extended-A/B
                                   0x0250, 0x02FF,   // IPA Extensions, Spacing Modifier Letters
                                   0x0300, 0x036F,   // Combining Diacritical Marks
                                   0x0370, 0x03FF,   // Greek (β, θ, χ in IPA)
                                   0x1D00, 0x1DBF,   // Phonetic Extensions
                                   0x2010, 0x2027,   // dashes, quotes, ellipsis
                                   0};
  ImGuiIO& io = ImGui::GetIO();
  if (std::FILE* f = std::fopen(kUiFont, "rb")) {
    std::fclose(f);
    io.Fonts->AddFontFromFileTTF(kUiFont, 15.0f, nullptr, ranges);
  } else {
    io.Fonts->AddFontDefault();  // phoneme labels outside ASCII show as '?'
  }
}

void linearise_style_colors() {
  for (ImVec4& c : ImGui::GetStyle().Colors) {
    c.x = srgb_to_linear(c.x);
    c.y = srgb_to_linear(c.y);
    c.z = srgb_to_linear(c.z);
  }
}

// Load what the face pass drew, draw the UI over it, leave it as a colour attachment.
VkRenderPass create_overlay_render_pass(VkDevice dev, VkFormat format) {
  VkAttachmentDescription color{};
  color.format = format;
  color.samples = VK_SAMPLE_COUNT_1_BIT;
  color.loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
  color.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
  color.stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
  color.stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  color.initialLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
  color.finalLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
  VkAttachmentReference ref{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
  VkSubpassDescription subpass{};
  subpass.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
  subpass.colorAttachmentCount = 1;
  subpass.pColorAttachments = &ref;
  // After the face pass's writes (or its resolve) to the same image.
  VkSubpassDependency dependency{};
  dependency.srcSubpass = VK_SUBPASS_EXTERNAL;
  dependency.dstSubpass = 0;
  dependency.srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
  dependency.dstStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
  dependency.srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
  dependency.dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
  auto info = vk_info<VkRenderPassCreateInfo>(VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO);
  info.attachmentCount = 1;
  info.pAttachments = &color;
  info.subpassCount = 1;
  info.pSubpasses = &subpass;
  info.dependencyCount = 1;
  info.pDependencies = &dependency;
  VkRenderPass pass = VK_NULL_HANDLE;
  VK_CHECK(vkCreateRenderPass(dev, &info, nullptr, &pass));
  return pass;
}

VkDescriptorPool create_font_descriptor_pool(VkDevice dev) {
  const VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1};
  auto info = vk_info<VkDescriptorPoolCreateInfo>(VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO);
  info.flags = VK_DESCRIPTOR_POOL_CREATE_FREE_DESCRIPTOR_SET_BIT;
  info.maxSets = 1;  // the font atlas
  info.poolSizeCount = 1;
  info.pPoolSizes = &size;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  VK_CHECK(vkCreateDescriptorPool(dev, &info, nullptr, &pool));
  return pool;
}

}  // namespace

ImGuiLayer::ImGuiLayer(GLFWwindow* window, const GpuContext& ctx, const SwapchainTarget& target) : ctx_(ctx) {
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini written into the user's folder
  ImGui::StyleColorsDark();
  linearise_style_colors();
  load_ui_font();
  try {
    render_pass_ = create_overlay_render_pass(ctx.device(), target.format());
    pool_ = create_font_descriptor_pool(ctx.device());
    glfw_ready_ = ImGui_ImplGlfw_InitForVulkan(window, true);
    ImGui_ImplVulkan_InitInfo info{};
    info.Instance = ctx.instance();
    info.PhysicalDevice = ctx.physical_device();
    info.Device = ctx.device();
    info.QueueFamily = ctx.queue_family();
    info.Queue = ctx.queue();
    info.DescriptorPool = pool_;
    info.MinImageCount = std::max(2u, target.image_count());
    info.ImageCount = std::max(2u, target.image_count());
    info.MSAASamples = VK_SAMPLE_COUNT_1_BIT;
    info.CheckVkResultFn = check_imgui_vulkan;
    vulkan_ready_ = ImGui_ImplVulkan_Init(&info, render_pass_);
    ctx.submit_and_wait([](VkCommandBuffer cmd) { ImGui_ImplVulkan_CreateFontsTexture(cmd); });
    ImGui_ImplVulkan_DestroyFontUploadObjects();
    create_framebuffers(target);
  } catch (...) {
    shutdown();
    throw;
  }
}

ImGuiLayer::~ImGuiLayer() { shutdown(); }

void ImGuiLayer::shutdown() {
  const VkDevice dev = ctx_.device();
  vkDeviceWaitIdle(dev);
  destroy_framebuffers();
  if (vulkan_ready_) ImGui_ImplVulkan_Shutdown();
  if (glfw_ready_) ImGui_ImplGlfw_Shutdown();
  vulkan_ready_ = glfw_ready_ = false;
  if (ImGui::GetCurrentContext()) ImGui::DestroyContext();
  if (pool_) vkDestroyDescriptorPool(dev, pool_, nullptr);
  if (render_pass_) vkDestroyRenderPass(dev, render_pass_, nullptr);
  pool_ = VK_NULL_HANDLE;
  render_pass_ = VK_NULL_HANDLE;
}

void ImGuiLayer::create_framebuffers(const SwapchainTarget& target) {
  for (uint32_t i = 0; i < target.image_count(); ++i) {
    const VkImageView view = target.image_view(i);
    auto info = vk_info<VkFramebufferCreateInfo>(VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO);
    info.renderPass = render_pass_;
    info.attachmentCount = 1;
    info.pAttachments = &view;
    info.width = target.extent().width;
    info.height = target.extent().height;
    info.layers = 1;
    VK_CHECK(vkCreateFramebuffer(ctx_.device(), &info, nullptr, &framebuffers_.emplace_back()));
  }
  generation_ = target.generation();
}

void ImGuiLayer::destroy_framebuffers() {
  for (VkFramebuffer f : framebuffers_)
    if (f) vkDestroyFramebuffer(ctx_.device(), f, nullptr);
  framebuffers_.clear();
}

void ImGuiLayer::new_frame() {
  ImGui_ImplVulkan_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
}

bool ImGuiLayer::wants_mouse() const { return ImGui::GetIO().WantCaptureMouse; }

void ImGuiLayer::record(VkCommandBuffer cmd, const SwapchainTarget& target) {
  ImGui::Render();
  if (generation_ != target.generation()) {  // the swapchain was re-created: the device is idle by then
    destroy_framebuffers();
    create_framebuffers(target);
  }
  auto begin = vk_info<VkRenderPassBeginInfo>(VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO);
  begin.renderPass = render_pass_;
  begin.framebuffer = framebuffers_.at(target.current_image());
  begin.renderArea = {{0, 0}, target.extent()};
  vkCmdBeginRenderPass(cmd, &begin, VK_SUBPASS_CONTENTS_INLINE);
  ImGui_ImplVulkan_RenderDrawData(ImGui::GetDrawData(), cmd);
  vkCmdEndRenderPass(cmd);
}

}  // namespace dh
