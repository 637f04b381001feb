// PNG files without OpenImageIO: decoding with libspng (expanded as
// OpenImageIO's reader expands them: palette to RGB, 1/2/4-bit gray to
// 8-bit, tRNS to an alpha channel, no gamma or colour conversion), and a
// fast encoder of its own on libdeflate (one cheap filter per level, the
// whole image compressed in one call).
#ifndef RELIEF_STIMULI_INTERNAL_PNG_CODEC_H_
#define RELIEF_STIMULI_INTERNAL_PNG_CODEC_H_

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "relief/base/status.h"

namespace relief::stimuli::internal {

/// The 8-byte PNG signature.
bool IsPngSignature(const unsigned char* bytes, size_t size);

/// What a PNG file declares, as it will be decoded.
struct PngInfo {
  uint32_t width = 0;
  uint32_t height = 0;
  int channels = 0;          // after expansion: 1 gray, 2 gray+alpha, 3, 4
  int bytes_per_sample = 1;  // 1 or 2
};

/// A PNG decoder over an open file (read from its current position).
class PngReader {
 public:
  PngReader();
  ~PngReader();
  PngReader(const PngReader&) = delete;
  PngReader& operator=(const PngReader&) = delete;

  /// Reads the signature and the chunks up to the image data. Errors are
  /// one line without the file name.
  Status Open(std::FILE* file, PngInfo* info);
  /// Decodes the pixels into `samples` (width x height x channels, 8-bit
  /// into `u8` or 16-bit into `u16`, the other left empty), and the object
  /// mask of a Relief render (an rlMK chunk) into `mask` (1 object, 0
  /// background; empty when the file has none).
  Status Decode(std::vector<uint8_t>* u8, std::vector<uint16_t>* u16,
                std::vector<uint8_t>* mask);

 private:
  struct Impl;
  Impl* impl_;
};

/// The fast path for the PNG files most encoders write (Relief's own,
/// Pillow's, libpng's defaults): IHDR, IDAT and IEND chunks only, besides
/// Relief's object mask (rlMK, before the image data), every CRC right,
/// IEND the end of the file, non-interlaced 8- or 16-bit gray, gray+alpha,
/// RGB or RGBA. The image data is inflated in one call (libdeflate, the
/// exact size known from the header) and unfiltered in place.
///
/// ParseSimplePngHeader reads what such a file declares from its first
/// kSimplePngHeaderBytes bytes (false where the signature or IHDR is not
/// of that kind). DecodeSimplePng decodes the whole file `file` (whose
/// bytes it overwrites) as PngReader::Decode does; it returns false, with
/// nothing decoded, for every file it does not handle exactly, which the
/// caller then gives to PngReader: for every file it decodes, PngReader
/// gives the same samples and mask.
inline constexpr size_t kSimplePngHeaderBytes = 33;
bool ParseSimplePngHeader(const unsigned char* bytes, size_t size,
                          PngInfo* info);
bool DecodeSimplePng(std::vector<uint8_t>* file, const PngInfo& info,
                     std::vector<uint8_t>* u8, std::vector<uint16_t>* u16,
                     std::vector<uint8_t>* mask);

/// The object mask stored in an rlMK chunk's `data` (`length` bytes) for a
/// w x h image (1 object, 0 background).
Status DecodeMaskChunk(const uint8_t* data, size_t length, size_t w, size_t h,
                       std::vector<uint8_t>* mask);

/// The private ancillary chunk that carries a render's object mask: "rl" =
/// ancillary, private; "M" = reserved bit clear; "K" = unsafe to copy (an
/// editor that changes the pixels drops it).
inline constexpr char kPngMaskChunk[4] = {'r', 'l', 'M', 'K'};

/// Buffers EncodePng may reuse from call to call (null: its own, freed on
/// return): the filtered rows and ISA-L's level buffer.
struct PngWorkBuffers {
  std::vector<uint8_t>* rows = nullptr;
  std::vector<uint8_t>* compressor = nullptr;
};

/// Encodes `pixels` (width x height x channels floats, interleaved, rows
/// top to bottom; clamped to [0, 1], NaN as 0) as a PNG of `bit_depth` 8
/// (round(255 v)) or 16 (round(65535 v)) into `out`. With `mask` (width x
/// height, nonzero = object) that is not all object, the mask is stored in
/// an rlMK chunk (docs/STIMULI.md) for relief stats. `color_chunks`
/// (whole chunks, e.g. ImageEncoding::PngChunks) go right after IHDR.
Status EncodePng(int width, int height, int channels, int bit_depth,
                 const float* pixels, int level,
                 const std::vector<uint8_t>* mask, std::string* out,
                 std::string_view color_chunks = {},
                 PngWorkBuffers* buffers = nullptr);
// `level`: 0 (stored, no compression) to 12 (smallest, slowest), as
// ImageWriteOptions::png_level.

/// Appends a PNG chunk: its length, `type`, `data` and CRC.
void AppendPngChunk(std::string* out, const char type[4], const void* data,
                    size_t size);

/// Rounds floats to 8 or 16 bits as EncodePng does (clamped, NaN as 0,
/// halves away from zero): round(255 v) or round(65535 v).
void QuantizeTo8(const float* in, size_t n, uint8_t* out);
void QuantizeTo16(const float* in, size_t n, uint16_t* out);

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_PNG_CODEC_H_
