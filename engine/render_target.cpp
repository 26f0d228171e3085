#include "render_target.h"

#include "gpu_resources.h"
#include "vk_check.h"

namespace dh {

void record_clear_outputs(VkCommandBuffer cmd, const std::array<VkImageView, 3>& views, VkExtent2D extent,
                          const RenderTarget& target) {
  VkRenderingAttachmentInfo clear[3];
  for (int i = 0; i < 3; ++i) {
    clear[i] = vk_info<VkRenderingAttachmentInfo>(VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO);
    clear[i].imageView = views[size_t(i)];
    clear[i].imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
    clear[i].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    clear[i].storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    clear[i].clearValue.color = target.clear_value(i);
  }
  auto rendering = vk_info<VkRenderingInfo>(VK_STRUCTURE_TYPE_RENDERING_INFO);
  rendering.renderArea = {{0, 0}, extent};
  rendering.layerCount = 1;
  rendering.colorAttachmentCount = 3;
  rendering.pColorAttachments = clear;
  vkCmdBeginRendering(cmd, &rendering);
  vkCmdEndRendering(cmd);
  // The face pass's writes (draws or resolves) come after the clear's.
  memory_barrier(cmd, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                 VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                 VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT);
}

}  // namespace dh
