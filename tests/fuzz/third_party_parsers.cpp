// The fuzz tree only: the parsers the readers hand their bytes to, compiled here from their headers.
// Debian ships stb, tinyobjloader and tinygltf as shared libraries built without coverage instrumentation
// or sanitizers, so against them libFuzzer would see none of their branches (the image target found 26
// edges in all) and ASan none of their memory accesses. The fuzz targets link this instead of the three
// libraries (CMakeLists.txt).
#define STB_IMAGE_IMPLEMENTATION
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image.h>
#include <stb_image_write.h>

#define TINYOBJLOADER_IMPLEMENTATION
#include <tiny_obj_loader.h>

#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_INCLUDE_STB_IMAGE        // declared above, implemented above
#define TINYGLTF_NO_INCLUDE_STB_IMAGE_WRITE
#include <tiny_gltf.h>
