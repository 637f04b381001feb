// Image files through OpenImageIO: reading stored values, writing renders
// without ever leaving a partial file behind.
#ifndef RELIEF_STIMULI_IMAGE_IO_H_
#define RELIEF_STIMULI_IMAGE_IO_H_

#include <cstdint>
#include <string>
#include <vector>

#include "relief/stimuli/texture.h"

namespace relief::stimuli {

/// An image's stored values scaled to [0, 1] (8-bit v/255, 16-bit v/65535,
/// float as stored), channels interleaved.
struct ImageData {
  int width = 0;
  int height = 0;
  int channels = 0;
  int alpha_channel = -1;  // index of the alpha channel, -1 if none
  SampleFormat format = SampleFormat::kUInt8;
  std::vector<double> values;
};

struct ImageReadLimits {
  int64_t max_pixels = int64_t{1} << 28;
  int max_dimension = 1 << 16;
};

/// Reads `path`. Returns false and a one-line `error` naming the file for a
/// missing file, a directory, an unreadable or truncated image, zero or
/// absurd declared dimensions (checked before pixel data is read), more
/// than 4 channels or an unsupported sample type. Values are not range-
/// checked here.
bool ReadImage(const std::string& path, const ImageReadLimits& limits,
               ImageData* image, std::string* error);

/// Writes `pixels` (width x height x channels, interleaved, values in
/// [0, 1]) to `path` in the format of its extension, keeping `format` where
/// the file format allows: 8-bit as round(255 v), 16-bit as round(65535 v),
/// float as float (PNG and other integer-only formats get 16-bit for float,
/// JPEG 8-bit). Values are clamped to [0, 1] and NaN is written as 0. The
/// file is written to a temporary name in the same folder and renamed into
/// place, so a failure leaves no partial file. Returns false and a one-line
/// `error` on failure.
bool WriteImage(const std::string& path, int width, int height, int channels,
                const float* pixels, SampleFormat format, std::string* error);

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_IMAGE_IO_H_
