#include "gpu_context.h"

#include <vulkan/vk_enum_string_helper.h>

#if defined(__SANITIZE_ADDRESS__)
#include <dlfcn.h>
#endif

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "common/error.h"
#include "vk_check.h"

namespace dh {

const char* vk_result_name(VkResult result) { return string_VkResult(result); }

void throw_vulkan_error(const char* call, const char* file, int line, VkResult result) {
  throw VulkanError(std::string(call) + " failed at " + file + ":" + std::to_string(line) + ": " +
                        string_VkResult(result),
                    result);
}

namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

std::mutex g_totals_mutex;
ValidationCounts g_totals;

bool validation_requested(const GpuContextOptions& options) {
  if (options.validation) return *options.validation;
  if (const char* env = std::getenv("DENSEHEAD_VALIDATION")) return std::strcmp(env, "0") != 0;
#ifdef NDEBUG
  return false;
#else
  return true;
#endif
}

bool has_layer(const char* name) {
  uint32_t count = 0;
  VK_CHECK(vkEnumerateInstanceLayerProperties(&count, nullptr));
  std::vector<VkLayerProperties> layers(count);
  VK_CHECK(vkEnumerateInstanceLayerProperties(&count, layers.data()));
  return std::any_of(layers.begin(), layers.end(),
                     [&](const VkLayerProperties& l) { return std::strcmp(l.layerName, name) == 0; });
}

bool has_instance_extension(const char* name) {
  uint32_t count = 0;
  VK_CHECK(vkEnumerateInstanceExtensionProperties(nullptr, &count, nullptr));
  std::vector<VkExtensionProperties> extensions(count);
  VK_CHECK(vkEnumerateInstanceExtensionProperties(nullptr, &count, extensions.data()));
  return std::any_of(extensions.begin(), extensions.end(),
                     [&](const VkExtensionProperties& e) { return std::strcmp(e.extensionName, name) == 0; });
}

const char* type_name(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete GPU";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated GPU";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual GPU";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "CPU device";
    default: return "other device";
  }
}

int type_rank(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 1;
    default: return 0;
  }
}

std::string version_string(uint32_t v) {
  return std::to_string(VK_API_VERSION_MAJOR(v)) + "." + std::to_string(VK_API_VERSION_MINOR(v)) + "." +
         std::to_string(VK_API_VERSION_PATCH(v));
}

bool has_device_extension(VkPhysicalDevice device, const char* name) {
  uint32_t count = 0;
  VK_CHECK(vkEnumerateDeviceExtensionProperties(device, nullptr, &count, nullptr));
  std::vector<VkExtensionProperties> extensions(count);
  VK_CHECK(vkEnumerateDeviceExtensionProperties(device, nullptr, &count, extensions.data()));
  return std::any_of(extensions.begin(), extensions.end(),
                     [&](const VkExtensionProperties& e) { return std::strcmp(e.extensionName, name) == 0; });
}

// What `device` lacks for the engine, empty when it fits. Sets `family` to a graphics+compute queue (that
// can present to `surface`, when there is one).
std::string missing_requirements(VkPhysicalDevice device, VkSurfaceKHR surface, uint32_t& family) {
  std::vector<std::string> missing;
  VkPhysicalDeviceProperties props;
  vkGetPhysicalDeviceProperties(device, &props);
  if (props.apiVersion < VK_API_VERSION_1_3) missing.push_back("Vulkan 1.3 (has " + version_string(props.apiVersion) + ")");

  uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(device, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(device, &count, families.data());
  bool found = false;
  for (uint32_t i = 0; i < count && !found; ++i) {
    const VkQueueFlags want = VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT;
    VkBool32 presents = VK_TRUE;
    if (surface != VK_NULL_HANDLE) VK_CHECK(vkGetPhysicalDeviceSurfaceSupportKHR(device, i, surface, &presents));
    if ((families[i].queueFlags & want) == want && presents) {
      family = i;
      found = true;
    }
  }
  if (!found) missing.push_back(surface ? "a queue with graphics, compute and presentation to the window"
                                        : "a queue with graphics and compute");
  if (surface != VK_NULL_HANDLE && !has_device_extension(device, VK_KHR_SWAPCHAIN_EXTENSION_NAME))
    missing.push_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);

  if (props.apiVersion >= VK_API_VERSION_1_3) {
    auto f13 = vk_info<VkPhysicalDeviceVulkan13Features>(VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES);
    auto f2 = vk_info<VkPhysicalDeviceFeatures2>(VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &f13);
    vkGetPhysicalDeviceFeatures2(device, &f2);
    if (!f13.dynamicRendering) missing.push_back("dynamicRendering");
    if (!f13.synchronization2) missing.push_back("synchronization2");
  }
  VkPhysicalDeviceFeatures features;
  vkGetPhysicalDeviceFeatures(device, &features);
  if (!features.independentBlend) missing.push_back("independentBlend");  // overlays mask data attachments
  struct FormatNeed {
    VkFormat format;
    VkFormatFeatureFlags features;
    const char* what;
  };
  const FormatNeed needs[] = {
      {GpuContext::kColorFormat, VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT, "RGBA16F colour attachments"},
      {GpuContext::kDistanceFormat, VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT, "R32F colour attachments"},
      {GpuContext::kDepthFormat, VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT, "D32 depth attachments"},
      {VK_FORMAT_R8G8B8A8_SRGB, VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT, "linear-filtered sRGB textures"},
  };
  for (const auto& need : needs) {
    VkFormatProperties fp;
    vkGetPhysicalDeviceFormatProperties(device, need.format, &fp);
    if ((fp.optimalTilingFeatures & need.features) != need.features) missing.push_back(need.what);
  }
  std::string out;
  for (const auto& m : missing) out += (out.empty() ? "" : ", ") + m;
  return out;
}

}  // namespace

ValidationCounts validation_totals() {
  std::lock_guard lock(g_totals_mutex);
  return g_totals;
}

VKAPI_ATTR VkBool32 VKAPI_CALL GpuContext::debug_callback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                          VkDebugUtilsMessageTypeFlagsEXT /*types*/,
                                                          const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                          void* user) {
  const bool error = severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  const bool warning = severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT;
  if (!error && !warning) return VK_FALSE;
  const std::string text = std::string(error ? "validation error: " : "validation warning: ") +
                           (data && data->pMessage ? data->pMessage : "(no message)");
  std::fprintf(stderr, "engine: %s\n", text.c_str());
  auto count = [&](ValidationCounts& c) {
    (error ? c.errors : c.warnings) += 1;
    if (c.messages.size() < 20) c.messages.push_back(text);
  };
  {
    std::lock_guard lock(g_totals_mutex);
    count(g_totals);
  }
  auto* self = static_cast<GpuContext*>(user);
  std::lock_guard lock(self->messages_mutex_);
  count(self->counts_);
  return VK_FALSE;
}

#if defined(__SANITIZE_ADDRESS__)
// LeakSanitizer reports what the Vulkan driver and layer allocate and keep. The loader unloads them at
// vkDestroyInstance, so by exit their stack frames have no module and tools/lsan.supp cannot match them;
// pinning the modules (never unloaded) keeps those frames named. Sanitizer builds only.
static void pin_vulkan_modules_for_leak_reports() {
  for (const char* name : {"libvulkan_lvp.so", "libVkLayer_khronos_validation.so", "libvulkan.so.1"})
    dlopen(name, RTLD_NOW | RTLD_GLOBAL | RTLD_NODELETE);
}
#endif

GpuContext::GpuContext(const GpuContextOptions& options) {
#if defined(__SANITIZE_ADDRESS__)
  pin_vulkan_modules_for_leak_reports();
#endif
  auto log = options.log ? options.log : [](const std::string& s) { std::fprintf(stderr, "%s\n", s.c_str()); };

  bool validation = validation_requested(options);
  if (validation && !(has_layer(kValidationLayer) && has_instance_extension(VK_EXT_DEBUG_UTILS_EXTENSION_NAME))) {
    if (options.require_validation)
      throw Error(std::string("Vulkan validation was requested but ") + kValidationLayer +
                  " or VK_EXT_debug_utils is not installed (Debian: vulkan-validationlayers)");
    log("engine: validation requested but the layer is not installed; running without it");
    validation = false;
  }

  auto messenger_info = vk_info<VkDebugUtilsMessengerCreateInfoEXT>(VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT);
  messenger_info.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT |
                                   VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  messenger_info.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                               VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                               VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  messenger_info.pfnUserCallback = &GpuContext::debug_callback;
  messenger_info.pUserData = this;
  create_instance(options, validation, messenger_info);

  // From here on a throw must undo what was made: the destructor does, so hand over to it.
  try {
    if (validation) {
      auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
          vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
      VK_CHECK(create(instance_, &messenger_info, nullptr, &messenger_));
    }
    if (options.create_surface) {
      surface_ = options.create_surface(instance_);
      if (surface_ == VK_NULL_HANDLE) throw Error("engine: the window system gave no Vulkan surface");
    }
    pick_physical_device(log);
    create_device();
  } catch (...) {
    destroy();
    throw;
  }
}

void GpuContext::create_instance(const GpuContextOptions& options, bool validation,
                                 const VkDebugUtilsMessengerCreateInfoEXT& messenger_info) {
  auto app = vk_info<VkApplicationInfo>(VK_STRUCTURE_TYPE_APPLICATION_INFO);
  app.pApplicationName = "densehead";
  app.pEngineName = "densehead";
  app.apiVersion = VK_API_VERSION_1_3;

  std::vector<const char*> layers, extensions;
  if (validation) {
    layers.push_back(kValidationLayer);
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  }
  for (const std::string& name : options.instance_extensions) {
    if (!has_instance_extension(name.c_str()))
      throw Error("the Vulkan driver lacks the instance extension " + name + " that the window system needs");
    extensions.push_back(name.c_str());
  }
  auto instance_info = vk_info<VkInstanceCreateInfo>(VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO);
  instance_info.pNext = validation ? &messenger_info : nullptr;  // also covers create/destroy instance
  instance_info.pApplicationInfo = &app;
  instance_info.enabledLayerCount = static_cast<uint32_t>(layers.size());
  instance_info.ppEnabledLayerNames = layers.data();
  instance_info.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  instance_info.ppEnabledExtensionNames = extensions.data();
  const VkResult created = vkCreateInstance(&instance_info, nullptr, &instance_);
  if (created == VK_ERROR_INCOMPATIBLE_DRIVER)
    throw Error("no Vulkan 1.3 driver found (vkCreateInstance: VK_ERROR_INCOMPATIBLE_DRIVER); install a GPU "
                "driver or Mesa's lavapipe (Debian: mesa-vulkan-drivers)");
  VK_CHECK(created);
}

void GpuContext::create_device() {
  const float priority = 1.0f;
  auto queue_info = vk_info<VkDeviceQueueCreateInfo>(VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO);
  queue_info.queueFamilyIndex = queue_family_;
  queue_info.queueCount = 1;
  queue_info.pQueuePriorities = &priority;

  VkPhysicalDeviceFeatures supported{};
  vkGetPhysicalDeviceFeatures(physical_device_, &supported);
  auto f13 = vk_info<VkPhysicalDeviceVulkan13Features>(VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES);
  f13.dynamicRendering = VK_TRUE;
  f13.synchronization2 = VK_TRUE;
  auto features = vk_info<VkPhysicalDeviceFeatures2>(VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &f13);
  // Optional: the overlays use them when present.
  features.features.fillModeNonSolid = supported.fillModeNonSolid;
  features.features.largePoints = supported.largePoints;
  features.features.independentBlend = VK_TRUE;

  const char* swapchain = VK_KHR_SWAPCHAIN_EXTENSION_NAME;
  auto device_info = vk_info<VkDeviceCreateInfo>(VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO);
  device_info.pNext = &features;
  device_info.queueCreateInfoCount = 1;
  device_info.pQueueCreateInfos = &queue_info;
  device_info.enabledExtensionCount = surface_ ? 1 : 0;
  device_info.ppEnabledExtensionNames = surface_ ? &swapchain : nullptr;
  VK_CHECK(vkCreateDevice(physical_device_, &device_info, nullptr, &device_));
  vkGetDeviceQueue(device_, queue_family_, 0, &queue_);

  auto pool_info = vk_info<VkCommandPoolCreateInfo>(VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO);
  pool_info.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pool_info.queueFamilyIndex = queue_family_;
  VK_CHECK(vkCreateCommandPool(device_, &pool_info, nullptr, &command_pool_));
}

void GpuContext::pick_physical_device(const std::function<void(const std::string&)>& log) {
  uint32_t count = 0;
  VK_CHECK(vkEnumeratePhysicalDevices(instance_, &count, nullptr));
  std::vector<VkPhysicalDevice> devices(count);
  VK_CHECK(vkEnumeratePhysicalDevices(instance_, &count, devices.data()));
  if (devices.empty())
    throw Error("no Vulkan device found; install a GPU driver or Mesa's lavapipe (Debian: mesa-vulkan-drivers)");

  int best_rank = -1;
  std::string rejected;
  for (VkPhysicalDevice d : devices) {
    VkPhysicalDeviceProperties props;
    vkGetPhysicalDeviceProperties(d, &props);
    uint32_t family = 0;
    const std::string missing = missing_requirements(d, surface_, family);
    const std::string name = std::string("'") + props.deviceName + "' (" + type_name(props.deviceType) + ")";
    if (!missing.empty()) {
      rejected += "\n  " + name + " lacks " + missing;
      continue;
    }
    const int rank = type_rank(props.deviceType);
    if (rank > best_rank) {
      best_rank = rank;
      physical_device_ = d;
      queue_family_ = family;
      properties_ = props;
    }
  }
  if (physical_device_ == VK_NULL_HANDLE)
    throw Error("no Vulkan device fits the engine:" + rejected);

  vkGetPhysicalDeviceMemoryProperties(physical_device_, &memory_properties_);
  uint32_t family_count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical_device_, &family_count, nullptr);
  std::vector<VkQueueFamilyProperties> families(family_count);
  vkGetPhysicalDeviceQueueFamilyProperties(physical_device_, &family_count, families.data());
  if (families[queue_family_].timestampValidBits > 0)
    timestamp_period_ns_ = properties_.limits.timestampPeriod;

  const char* why = best_rank == 4   ? "a discrete GPU is preferred"
                    : best_rank == 3 ? "no suitable discrete GPU, using the integrated one"
                    : best_rank == 1 ? "no suitable GPU, falling back to the CPU implementation"
                                     : "no suitable discrete or integrated GPU";
  device_description_ = std::string(properties_.deviceName) + " (" + type_name(properties_.deviceType) +
                        ", Vulkan " + version_string(properties_.apiVersion) + ")";
  log("engine: using " + device_description_ + ": " + why + (rejected.empty() ? "" : "; rejected:" + rejected));
}

GpuContext::~GpuContext() { destroy(); }

void GpuContext::destroy() {
  // Reverse order of creation. Validation reports objects still alive at vkDestroyDevice.
  if (device_ != VK_NULL_HANDLE) {
    vkDeviceWaitIdle(device_);
    if (command_pool_ != VK_NULL_HANDLE) vkDestroyCommandPool(device_, command_pool_, nullptr);
    vkDestroyDevice(device_, nullptr);
  }
  if (messenger_ != VK_NULL_HANDLE) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    destroy(instance_, messenger_, nullptr);
  }
  if (surface_ != VK_NULL_HANDLE) vkDestroySurfaceKHR(instance_, surface_, nullptr);
  if (instance_ != VK_NULL_HANDLE) vkDestroyInstance(instance_, nullptr);
  surface_ = VK_NULL_HANDLE;
  command_pool_ = VK_NULL_HANDLE;
  device_ = VK_NULL_HANDLE;
  messenger_ = VK_NULL_HANDLE;
  instance_ = VK_NULL_HANDLE;
}

VkSampleCountFlagBits GpuContext::msaa_samples(int wanted) const {
  const VkSampleCountFlags supported = properties_.limits.framebufferColorSampleCounts &
                                       properties_.limits.framebufferDepthSampleCounts;
  for (int s = 64; s > 1; s /= 2)
    if (s <= wanted && (supported & s)) return static_cast<VkSampleCountFlagBits>(s);
  return VK_SAMPLE_COUNT_1_BIT;
}

uint32_t GpuContext::find_memory_type(uint32_t type_bits, VkMemoryPropertyFlags wanted) const {
  for (uint32_t i = 0; i < memory_properties_.memoryTypeCount; ++i)
    if ((type_bits & (1u << i)) && (memory_properties_.memoryTypes[i].propertyFlags & wanted) == wanted) return i;
  throw VulkanError("no Vulkan memory type with the wanted properties", VK_ERROR_OUT_OF_DEVICE_MEMORY);
}

void GpuContext::submit_and_wait(const std::function<void(VkCommandBuffer)>& record) const {
  auto alloc = vk_info<VkCommandBufferAllocateInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO);
  alloc.commandPool = command_pool_;
  alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  alloc.commandBufferCount = 1;
  VkCommandBuffer cmd = VK_NULL_HANDLE;
  VK_CHECK(vkAllocateCommandBuffers(device_, &alloc, &cmd));
  VkFence fence = VK_NULL_HANDLE;
  try {
    auto begin = vk_info<VkCommandBufferBeginInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO);
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    VK_CHECK(vkBeginCommandBuffer(cmd, &begin));
    record(cmd);
    VK_CHECK(vkEndCommandBuffer(cmd));
    auto fence_info = vk_info<VkFenceCreateInfo>(VK_STRUCTURE_TYPE_FENCE_CREATE_INFO);
    VK_CHECK(vkCreateFence(device_, &fence_info, nullptr, &fence));
    auto cmd_info = vk_info<VkCommandBufferSubmitInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_SUBMIT_INFO);
    cmd_info.commandBuffer = cmd;
    auto submit = vk_info<VkSubmitInfo2>(VK_STRUCTURE_TYPE_SUBMIT_INFO_2);
    submit.commandBufferInfoCount = 1;
    submit.pCommandBufferInfos = &cmd_info;
    VK_CHECK(vkQueueSubmit2(queue_, 1, &submit, fence));
    VK_CHECK(vkWaitForFences(device_, 1, &fence, VK_TRUE, UINT64_MAX));
  } catch (...) {
    if (fence != VK_NULL_HANDLE) {
      vkDeviceWaitIdle(device_);
      vkDestroyFence(device_, fence, nullptr);
    }
    vkFreeCommandBuffers(device_, command_pool_, 1, &cmd);
    throw;
  }
  vkDestroyFence(device_, fence, nullptr);
  vkFreeCommandBuffers(device_, command_pool_, 1, &cmd);
}

ValidationCounts GpuContext::validation_counts() const {
  std::lock_guard lock(messages_mutex_);
  return counts_;
}

}  // namespace dh
