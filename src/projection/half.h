#pragma once
/// \file
/// IEEE 754 binary16 conversion for cached tensors (round to nearest even). Bulk
/// conversions use the CPU's F16C instructions when present (checked at run time).

#include <cstddef>
#include <cstdint>

namespace lidarpr::projection {

std::uint16_t float_to_half(float value);
float half_to_float(std::uint16_t bits);

void floats_to_halves(const float* in, std::uint16_t* out, std::size_t count);
void halves_to_floats(const std::uint16_t* in, float* out, std::size_t count);

}  // namespace lidarpr::projection
