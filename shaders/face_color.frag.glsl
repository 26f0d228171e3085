#version 450
// Face pass, colour output only (targets without normal / distance attachments): see face_shading.h.
#extension GL_GOOGLE_include_directive : require
#include "shared_layout.h"
#include "face_shading.h"
