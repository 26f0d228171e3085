#version 450
// Face pass, all outputs (colour, camera-space normal, camera distance): see face_shading.h.
#extension GL_GOOGLE_include_directive : require
#include "shared_layout.h"
#define DH_FACE_DATA_CHANNELS 1
#include "face_shading.h"
