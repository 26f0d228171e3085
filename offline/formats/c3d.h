// Byte-level number decoding for C3D's three processor types (internal to formats/, exposed for tests).
// The parameter header's byte 4 names the processor: 84 Intel (little-endian IEEE), 85 DEC (little-endian
// 16-bit words, VAX F_floating floats), 86 SGI/MIPS (big-endian IEEE). Every read goes through bytes
// assembled into integers, so nothing is read unaligned.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "formats/marker_io.h"

namespace dh::c3d {

inline std::uint16_t decode_u16(const unsigned char* p, C3dProcessor processor) {
  if (processor == C3dProcessor::Mips) return static_cast<std::uint16_t>(p[0] << 8 | p[1]);
  return static_cast<std::uint16_t>(p[0] | p[1] << 8);
}

inline std::int16_t decode_i16(const unsigned char* p, C3dProcessor processor) {
  return static_cast<std::int16_t>(decode_u16(p, processor));
}

// DEC F_floating: the first 16-bit word holds sign, 8-bit exponent (bias 128) and the high mantissa bits,
// with a hidden leading 0.1 (binary). Read as IEEE after swapping the two 16-bit words, the value is 4 times
// too big, so the IEEE exponent is the DEC one minus 2. Exponent 0 is zero (or, with the sign set, DEC's
// "reserved operand", returned as NaN so callers reject it).
inline float decode_dec_float(const unsigned char* p) {
  const std::uint32_t high = static_cast<std::uint32_t>(p[0] | p[1] << 8);
  const std::uint32_t low = static_cast<std::uint32_t>(p[2] | p[3] << 8);
  const std::uint32_t bits = high << 16 | low;
  const std::uint32_t sign = bits & 0x80000000u;
  const std::uint32_t exponent = (bits >> 23) & 0xFFu;
  const std::uint32_t mantissa = bits & 0x7FFFFFu;
  if (exponent == 0) return sign ? std::numeric_limits<float>::quiet_NaN() : 0.0f;
  if (exponent > 2) return std::bit_cast<float>(sign | (exponent - 2) << 23 | mantissa);
  // The smallest DEC exponents land in IEEE's subnormal range.
  const double magnitude = std::ldexp(1.0 + mantissa / 8388608.0, static_cast<int>(exponent) - 129);
  return static_cast<float>(sign ? -magnitude : magnitude);
}

inline float decode_f32(const unsigned char* p, C3dProcessor processor) {
  switch (processor) {
    case C3dProcessor::Intel:
      return std::bit_cast<float>(static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
                                  static_cast<std::uint32_t>(p[2]) << 16 |
                                  static_cast<std::uint32_t>(p[3]) << 24);
    case C3dProcessor::Mips:
      return std::bit_cast<float>(static_cast<std::uint32_t>(p[3]) | static_cast<std::uint32_t>(p[2]) << 8 |
                                  static_cast<std::uint32_t>(p[1]) << 16 |
                                  static_cast<std::uint32_t>(p[0]) << 24);
    case C3dProcessor::Dec:
      return decode_dec_float(p);
  }
  return 0.0f;
}

}  // namespace dh::c3d
