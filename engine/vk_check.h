// VK_CHECK: every Vulkan call that returns a VkResult goes through it; a failure throws dh::VulkanError
// naming the call, file:line and the VkResult, so tests and the CLI see what failed where.
#pragma once

#include <vulkan/vulkan.h>

#include <stdexcept>
#include <string>

namespace dh {

class VulkanError : public std::runtime_error {
 public:
  VulkanError(const std::string& message, VkResult result) : std::runtime_error(message), result_(result) {}
  VkResult result() const { return result_; }

 private:
  VkResult result_;
};

[[noreturn]] void throw_vulkan_error(const char* call, const char* file, int line, VkResult result);
const char* vk_result_name(VkResult result);

}  // namespace dh

#define VK_CHECK(call)                                                              \
  do {                                                                              \
    const VkResult dh_vk_result_ = (call);                                          \
    if (dh_vk_result_ != VK_SUCCESS)                                                \
      ::dh::throw_vulkan_error(#call, __FILE__, __LINE__, dh_vk_result_);           \
  } while (0)

namespace dh {
// A zeroed Vulkan struct with sType (and pNext) set; `VkFoo x{VK_STRUCTURE_TYPE_FOO}` would trip
// -Wmissing-field-initializers.
template <class T>
T vk_info(VkStructureType type, const void* next = nullptr) {
  T s{};
  s.sType = type;
  s.pNext = const_cast<void*>(next);
  return s;
}
}  // namespace dh
