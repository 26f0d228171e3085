// GpuBuffer / GpuImage: one Vulkan object (plus its memory, view) each, owned by one C++ object, movable,
// destroyed in reverse order of creation. Plain vkAllocateMemory per resource: the engine holds a few
// dozen resources, far below maxMemoryAllocationCount, so a sub-allocator would buy nothing here.
#pragma once

#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace dh {

class GpuContext;

class GpuBuffer {
 public:
  GpuBuffer() = default;
  // host_visible: HOST_VISIBLE|HOST_COHERENT, persistently mapped; else DEVICE_LOCAL.
  GpuBuffer(const GpuContext& ctx, VkDeviceSize size, VkBufferUsageFlags usage, bool host_visible);
  ~GpuBuffer();
  GpuBuffer(GpuBuffer&& other) noexcept;
  GpuBuffer& operator=(GpuBuffer&& other) noexcept;
  GpuBuffer(const GpuBuffer&) = delete;
  GpuBuffer& operator=(const GpuBuffer&) = delete;

  VkBuffer buffer() const { return buffer_; }
  VkDeviceSize size() const { return size_; }
  void* mapped() const { return mapped_; }
  explicit operator bool() const { return buffer_ != VK_NULL_HANDLE; }

 private:
  void reset();
  VkDevice device_ = VK_NULL_HANDLE;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkDeviceSize size_ = 0;
  void* mapped_ = nullptr;
};

// A device-local buffer filled from `bytes` through a staging buffer (waits for the copy).
GpuBuffer upload_buffer(const GpuContext& ctx, std::span<const std::byte> bytes, VkBufferUsageFlags usage);

template <class T>
GpuBuffer upload_buffer(const GpuContext& ctx, std::span<const T> values, VkBufferUsageFlags usage) {
  return upload_buffer(ctx, std::as_bytes(values), usage);
}

struct GpuImageInfo {
  uint32_t width = 1, height = 1;
  VkFormat format = VK_FORMAT_UNDEFINED;
  VkImageUsageFlags usage = 0;
  VkSampleCountFlagBits samples = VK_SAMPLE_COUNT_1_BIT;
  VkImageAspectFlags aspect = VK_IMAGE_ASPECT_COLOR_BIT;
};

class GpuImage {
 public:
  GpuImage() = default;
  GpuImage(const GpuContext& ctx, const GpuImageInfo& info);
  ~GpuImage();
  GpuImage(GpuImage&& other) noexcept;
  GpuImage& operator=(GpuImage&& other) noexcept;
  GpuImage(const GpuImage&) = delete;
  GpuImage& operator=(const GpuImage&) = delete;

  VkImage image() const { return image_; }
  VkImageView view() const { return view_; }
  const GpuImageInfo& info() const { return info_; }
  explicit operator bool() const { return image_ != VK_NULL_HANDLE; }

 private:
  void reset();
  VkDevice device_ = VK_NULL_HANDLE;
  VkImage image_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkImageView view_ = VK_NULL_HANDLE;
  GpuImageInfo info_;
};

// Layout transition with a full-pipeline-in-practice synchronization2 barrier between the given stages.
void image_barrier(VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect, VkImageLayout from,
                   VkImageLayout to, VkPipelineStageFlags2 src_stage, VkAccessFlags2 src_access,
                   VkPipelineStageFlags2 dst_stage, VkAccessFlags2 dst_access);
// A depth image whose old contents are not needed (UNDEFINED) made a depth attachment, after the previous
// frame's depth tests on it.
void discard_into_depth_attachment(VkCommandBuffer cmd, VkImage depth);
void memory_barrier(VkCommandBuffer cmd, VkPipelineStageFlags2 src_stage, VkAccessFlags2 src_access,
                    VkPipelineStageFlags2 dst_stage, VkAccessFlags2 dst_access);

VkShaderModule create_shader_module(VkDevice device, std::span<const std::uint32_t> spirv);

// A linear-filtered, clamp-to-edge sampler without mipmaps (the skin texture, post-process inputs).
VkSampler create_linear_clamp_sampler(VkDevice device);

// One descriptor set layout from `bindings`, a pool sized for exactly `count` sets of it, and the sets
// (freed with the pool). The owner destroys the pool, then the layout. Throws leaving nothing behind.
struct DescriptorSets {
  VkDescriptorSetLayout layout = VK_NULL_HANDLE;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  std::vector<VkDescriptorSet> sets;
};
DescriptorSets create_descriptor_sets(VkDevice device, std::span<const VkDescriptorSetLayoutBinding> bindings,
                                      uint32_t count);

}  // namespace dh
