// GpuContext: the Vulkan instance, validation messenger, chosen physical device, logical device, one
// graphics+compute queue and a command pool. Everything else in the engine borrows it and must be
// destroyed before it.
//
// Device choice (like vk-bootstrap, by hand): among devices with Vulkan 1.3, a graphics+compute queue,
// dynamic rendering, synchronization2 and the attachment formats we render to, prefer a discrete GPU, then
// an integrated one, then a virtual one, then the CPU (lavapipe). The choice and the reason are logged;
// when nothing fits, the error names each device and what it lacks.
//
// Validation: VK_LAYER_KHRONOS_validation + a VK_EXT_debug_utils messenger, on in debug builds, when
// DENSEHEAD_VALIDATION=1, or when GpuContextOptions::validation says so (every test). Messages of severity
// WARNING and ERROR are counted per context and process-wide (validation_totals()); the messenger lives
// until the instance is destroyed, so leaks reported at vkDestroyDevice are counted too.
#pragma once

#include <vulkan/vulkan.h>

#include <atomic>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace dh {

struct ValidationCounts {
  int errors = 0;
  int warnings = 0;
  std::vector<std::string> messages;  // the first few WARNING/ERROR messages, for test failure output
};

// Totals over every GpuContext this process has made (including ones already destroyed).
ValidationCounts validation_totals();

struct GpuContextOptions {
  // nullopt: on in debug builds or when the environment has DENSEHEAD_VALIDATION=1.
  std::optional<bool> validation;
  // Throw when validation is requested but the layer is not installed (tests: a silent run proves nothing).
  bool require_validation = false;
  // Prints the device choice; default: stderr. Set to a no-op to silence.
  std::function<void(const std::string&)> log;
  // Presentation (the windowed player; the engine knows no window system): the instance extensions the
  // window system needs, and a function creating the window's surface on the new instance. The context
  // then owns the surface, picks a device whose queue can present to it, and enables VK_KHR_swapchain.
  std::vector<std::string> instance_extensions;
  std::function<VkSurfaceKHR(VkInstance)> create_surface;
};

class GpuContext {
 public:
  explicit GpuContext(const GpuContextOptions& options = {});
  ~GpuContext();
  GpuContext(const GpuContext&) = delete;
  GpuContext& operator=(const GpuContext&) = delete;

  VkInstance instance() const { return instance_; }
  VkPhysicalDevice physical_device() const { return physical_device_; }
  VkDevice device() const { return device_; }
  VkQueue queue() const { return queue_; }
  uint32_t queue_family() const { return queue_family_; }
  VkCommandPool command_pool() const { return command_pool_; }
  VkSurfaceKHR surface() const { return surface_; }  // NULL without presentation
  const VkPhysicalDeviceProperties& properties() const { return properties_; }
  const std::string& device_description() const { return device_description_; }
  bool validation_enabled() const { return messenger_ != VK_NULL_HANDLE; }
  // Highest sample count ≤ wanted supported for the colour (RGBA16F, R32F) and depth attachments.
  VkSampleCountFlagBits msaa_samples(int wanted) const;
  // Nanoseconds per timestamp tick, or 0 when the queue has no timestamps.
  double timestamp_period_ns() const { return timestamp_period_ns_; }

  uint32_t find_memory_type(uint32_t type_bits, VkMemoryPropertyFlags wanted) const;
  // Records into a one-shot command buffer, submits and waits (uploads, readbacks, headless frames).
  void submit_and_wait(const std::function<void(VkCommandBuffer)>& record) const;

  ValidationCounts validation_counts() const;

  static constexpr VkFormat kColorFormat = VK_FORMAT_R16G16B16A16_SFLOAT;
  static constexpr VkFormat kNormalFormat = VK_FORMAT_R16G16B16A16_SFLOAT;
  static constexpr VkFormat kDistanceFormat = VK_FORMAT_R32_SFLOAT;
  static constexpr VkFormat kDepthFormat = VK_FORMAT_D32_SFLOAT;

 private:
  static VKAPI_ATTR VkBool32 VKAPI_CALL debug_callback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                       VkDebugUtilsMessageTypeFlagsEXT types,
                                                       const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                       void* user);
  void destroy();
  void create_instance(const GpuContextOptions& options, bool validation,
                       const VkDebugUtilsMessengerCreateInfoEXT& messenger_info);
  void create_device();
  void pick_physical_device(const std::function<void(const std::string&)>& log);

  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  VkSurfaceKHR surface_ = VK_NULL_HANDLE;
  VkPhysicalDevice physical_device_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  uint32_t queue_family_ = 0;
  VkCommandPool command_pool_ = VK_NULL_HANDLE;
  VkPhysicalDeviceProperties properties_{};
  VkPhysicalDeviceMemoryProperties memory_properties_{};
  double timestamp_period_ns_ = 0;
  std::string device_description_;
  mutable std::mutex messages_mutex_;
  ValidationCounts counts_;
};

}  // namespace dh
