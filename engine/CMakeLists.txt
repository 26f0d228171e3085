# The Vulkan engine (filled in by the engine work).
