#include "data/lzf.h"

#include "core/error.h"

namespace lidarpr::data {

std::vector<std::uint8_t> lzf_decompress(const std::uint8_t* data, std::size_t size,
                                         std::size_t expected_size) {
  if (expected_size > size * kLzfMaxExpansion) {
    fail("LZF block of {} bytes cannot expand to the {} bytes announced (at most {} per byte)",
         size, expected_size, kLzfMaxExpansion);
  }
  std::vector<std::uint8_t> out(expected_size);
  std::size_t in = 0, written = 0;
  while (in < size) {
    const std::size_t control = data[in++];
    if (control < 32) {
      const std::size_t run = control + 1;
      if (in + run > size) fail("LZF literal run at byte {} is cut off by the end", in - 1);
      if (written + run > expected_size) {
        fail("LZF data expands beyond the {} bytes announced", expected_size);
      }
      for (std::size_t k = 0; k < run; ++k) out[written + k] = data[in + k];
      in += run;
      written += run;
      continue;
    }
    std::size_t length = control >> 5;
    if (in >= size) fail("LZF back reference at byte {} is cut off by the end", in - 1);
    if (length == 7) {
      length += data[in++];
      if (in >= size) fail("LZF back reference at byte {} is cut off by the end", in - 2);
    }
    const std::size_t distance = (((control & 31u) << 8) | data[in++]) + 1;
    length += 2;
    if (distance > written) {
      fail("LZF back reference at byte {} points {} bytes back, before the start", in - 1,
           distance);
    }
    if (written + length > expected_size) {
      fail("LZF data expands beyond the {} bytes announced", expected_size);
    }
    // Byte by byte: a reference may overlap the bytes it produces (a repeated pattern).
    for (std::size_t k = 0; k < length; ++k) out[written + k] = out[written + k - distance];
    written += length;
  }
  if (written != expected_size) {
    fail("LZF data expands to {} bytes, but {} were announced", written, expected_size);
  }
  return out;
}

}  // namespace lidarpr::data
