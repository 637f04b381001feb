// Image files: reading stored values within a memory budget, writing renders
// so that no partial file is ever left under the final name.
//
// PNG (libspng; written by Relief's own encoder on libdeflate) and binary
// PGM/PPM are handled here; every other format (EXR, TIFF, JPEG, GIF, HDR,
// ...) through OpenImageIO in the image module, a shared library loaded only
// when such a file is met (docs/STIMULI.md, "Image files").
#ifndef RELIEF_STIMULI_IMAGE_IO_H_
#define RELIEF_STIMULI_IMAGE_IO_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "relief/base/file.h"
#include "relief/base/status.h"
#include "relief/stimuli/texture.h"

namespace relief::stimuli {

class ImageEncoding;

// ---------------------------------------------------------------------------
// The memory budget.

/// The default memory budget for decoding one image: 2 GiB.
inline constexpr int64_t kDefaultMemoryBudget = int64_t{2} << 30;

/// The memory budget in bytes: the value of SetMemoryBudget() if called,
/// else the environment variable RELIEF_MAX_MEMORY (ParseMemorySize's
/// syntax) if set and valid, else kDefaultMemoryBudget.
int64_t MemoryBudget();

/// Sets the budget for the rest of the process (`relief ... --max-memory`).
void SetMemoryBudget(int64_t bytes);

/// Parses a size: a number of bytes, optionally with a suffix K, M, G or T
/// (powers of 1024; "KiB", "MB", ... accepted alike), e.g. "512M", "4G",
/// "1.5G". Returns InvalidInput (naming `text`) for anything else, zero or
/// negative values.
Result<int64_t> ParseMemorySize(std::string_view text);

/// "1.5 GiB", "512 MiB", "200 KiB", "12 bytes".
std::string FormatBytes(int64_t bytes);

// ---------------------------------------------------------------------------
// Reading.

/// An image's samples as stored, channels interleaved, rows in file order
/// (row 0 first). Exactly one of u8, u16, f32 holds the samples (by
/// `format`): 8-bit v means v/255, 16-bit v/65535, float as stored.
struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  int alpha_channel = -1;  // index of the alpha channel, -1 if none
  SampleFormat format = SampleFormat::kUInt8;
  std::vector<uint8_t> u8;
  std::vector<uint16_t> u16;
  std::vector<float> f32;
  /// The object mask a Relief render stored in the file (PNG only; 1 =
  /// object, width x height); empty when the file carries none.
  std::vector<uint8_t> object_mask;

  size_t pixel_count() const { return size_t(width) * size_t(height); }
  size_t sample_count() const { return pixel_count() * size_t(channels); }
  /// Sample `i` scaled to [0, 1] (float samples as stored).
  double Value(size_t i) const {
    switch (format) {
      case SampleFormat::kUInt8:
        return u8[i] / 255.0;
      case SampleFormat::kUInt16:
        return u16[i] / 65535.0;
      default:
        return f32[i];
    }
  }
};

/// What a file declares (read before any pixel is decoded).
struct ImageInfo {
  int width = 0;
  int height = 0;
  int channels = 0;
  SampleFormat format = SampleFormat::kUInt8;
  int64_t file_bytes = 0;
  std::string codec;  // "png", "pnm", or the image module's reader name
  /// Bytes the decoded samples take.
  int64_t DecodedBytes() const;
};

struct ImageReadLimits {
  int64_t max_pixels = int64_t{1} << 28;
  int max_dimension = 1 << 16;
  /// The memory the decoded image and the caller's working memory may take
  /// together; 0 = MemoryBudget().
  int64_t max_bytes = 0;
  /// The caller's working memory per pixel (e.g. a texture's gray values),
  /// counted against max_bytes with the decoded samples; and more for
  /// colour images (3 or 4 channels).
  int64_t extra_bytes_per_pixel = 0;
  int64_t extra_bytes_per_color_pixel = 0;
};

/// Reads `path`. InvalidInput with a one-line message naming the file for:
/// a missing file, a folder, a FIFO or device (refused before anything is
/// opened for reading), an unreadable, corrupt or truncated image, zero or
/// absurd declared dimensions, a declared size whose samples (with the
/// caller's working memory) exceed the memory budget or that the file is
/// far too small to hold, more than 4 channels or an unsupported sample
/// type; all of these checked before pixel memory is allocated. Values are
/// not range-checked here.
Status ReadImageFile(const std::string& path, const ImageReadLimits& limits,
                     Image* image);

/// An image's stored values scaled to [0, 1] as doubles (8 bytes a sample:
/// for small images, tests and tools).
struct ImageData {
  int width = 0;
  int height = 0;
  int channels = 0;
  int alpha_channel = -1;  // index of the alpha channel, -1 if none
  SampleFormat format = SampleFormat::kUInt8;
  std::vector<double> values;
};

/// ReadImageFile, converted to ImageData. Returns false and the one-line
/// `error` on failure.
bool ReadImage(const std::string& path, const ImageReadLimits& limits,
               ImageData* image, std::string* error);

/// The first pixel of `image` whose colour samples (all channels but alpha)
/// are not finite or outside [0, 1]: false and "(x, y) has value V,
/// outside [0, 1]" in `where`. True when every value is in range.
bool ValuesInUnitRange(const Image& image, std::string* where);

// ---------------------------------------------------------------------------
// Writing.

/// The PNG compression levels of ImageWriteOptions::png_level: 0 (none,
/// largest, fastest) to 12 (smallest, slowest); libdeflate's scale.
inline constexpr int kMinPngLevel = 0;
inline constexpr int kMaxPngLevel = 12;
inline constexpr int kDefaultPngLevel = 1;

/// What WriteImageFile may keep between the images a thread writes: the
/// encoded file, the filtered rows and the compressor's state of a PNG
/// (their contents are WriteImageFile's). Not for concurrent calls.
struct ImageWriteBuffers {
  std::string file;
  std::vector<uint8_t> rows;
  std::vector<uint8_t> compressor;
};

struct ImageWriteOptions {
  int png_level = kDefaultPngLevel;
  /// kSync: the file (and its folder) are fsynced before WriteImageFile
  /// returns, so the image survives a crash.
  Durability durability = Durability::kSync;
  /// With kSync, also fsync the folder after the rename; false when the
  /// caller syncs the folder once for many files (SyncDirectory).
  bool sync_folder = true;
  /// The object mask (width x height, nonzero = object) to store with the
  /// image so that `relief stats` counts the object only; PNG only (other
  /// formats ignore it). Stored only when some pixel is background.
  const std::vector<uint8_t>* object_mask = nullptr;
  /// Where the file is written before it is renamed onto its path (same
  /// file system); empty = TemporaryPathFor(path).
  std::string temporary_path;
  /// The values' encoding for a display (relief/stimuli/image_encoding.h):
  /// null or kNone writes the values as given, untagged. Otherwise each
  /// value t is written as encoding->Encode(t) and the PNG tagged
  /// (encoding->PngChunks); only PNG files can be encoded (InvalidInput
  /// for other formats).
  const ImageEncoding* encoding = nullptr;
  /// Work buffers to reuse (not owned; null: fresh ones per call). A
  /// caller writing many images keeps one per thread, so that each image
  /// does not fault in fresh memory for its encoding.
  ImageWriteBuffers* buffers = nullptr;
};

/// What was written.
struct ImageWriteResult {
  int64_t bytes = 0;  // the file's size, checked against what was written
};

/// Writes `pixels` (width x height x channels floats, interleaved, values
/// in [0, 1]; clamped, NaN as 0) to `path` in the format of its extension,
/// keeping `format` where the file format allows: 8-bit as round(255 v),
/// 16-bit as round(65535 v), float as float (PNG and PGM/PPM get 16-bit for
/// float, JPEG and other 8-bit formats 8-bit; EXR stores 8-bit input as
/// half). The file is written in full to a temporary name beside it, every
/// write, flush and close checked, its size verified, fsynced per
/// `options.durability`, and renamed into place: on any failure no file is
/// left under `path` (an older one stays) and the temporary one is removed.
/// Errors name `path`: InvalidInput for a format that cannot be written, a
/// folder that does not exist or a `path` that is an existing folder,
/// device or FIFO (never replaced), IoError for a failed write (a full disk, a
/// read-only folder).
Status WriteImageFile(const std::string& path, int width, int height,
                      int channels, const float* pixels, SampleFormat format,
                      const ImageWriteOptions& options = {},
                      ImageWriteResult* result = nullptr);

/// WriteImageFile with the default options; false and a one-line `error`.
bool WriteImage(const std::string& path, int width, int height, int channels,
                const float* pixels, SampleFormat format, std::string* error);

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_IMAGE_IO_H_
