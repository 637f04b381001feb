// The fast path of PNG decoding (png_codec.h, DecodeSimplePng): the files
// most encoders write, inflated in one libdeflate call and unfiltered in
// place. Anything it does not handle exactly goes to libspng (PngReader),
// so for every file it accepts it must give what PngReader gives.
#include <libdeflate.h>

#include <bit>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "huge_pages.h"
#include "png_codec.h"

namespace relief::stimuli::internal {

namespace {

constexpr uint32_t kMaxChunkLength = 0x7fffffff;  // PNG's limit
// As PngReader's limit on ancillary chunks.
constexpr size_t kMaxMaskChunk = size_t{64} << 20;

uint32_t Get32(const uint8_t* p) {
  return uint32_t{p[0]} << 24 | uint32_t{p[1]} << 16 | uint32_t{p[2]} << 8 |
         uint32_t{p[3]};
}

bool IsType(const uint8_t* p, const char type[4]) {
  return std::memcmp(p, type, 4) == 0;
}

// The layout IHDR declares: bits per sample and channels (IHDR's colour
// type 0, 4, 2, 6 -> 1, 2, 3, 4).
struct Layout {
  int bits = 0;
  int channels = 0;
};

bool ParseHeader(const uint8_t* p, size_t size, PngInfo* info, Layout* layout) {
  if (size < kSimplePngHeaderBytes || !IsPngSignature(p, size)) return false;
  const uint8_t* c = p + 8;
  if (Get32(c) != 13 || !IsType(c + 4, "IHDR")) return false;
  if (libdeflate_crc32(0, c + 4, 17) != Get32(c + 21)) return false;
  const uint32_t w = Get32(c + 8), h = Get32(c + 12);
  const int bits = c[16], color_type = c[17];
  if (w == 0 || h == 0 || w > kMaxChunkLength || h > kMaxChunkLength) {
    return false;
  }
  if (bits != 8 && bits != 16) return false;
  int channels = 0;
  switch (color_type) {
    case 0:
      channels = 1;
      break;
    case 4:
      channels = 2;
      break;
    case 2:
      channels = 3;
      break;
    case 6:
      channels = 4;
      break;
    default:
      return false;  // palettes
  }
  // Compression, filter method, no interlacing.
  if (c[18] != 0 || c[19] != 0 || c[20] != 0) return false;
  info->width = w;
  info->height = h;
  info->channels = channels;
  info->bytes_per_sample = bits / 8;
  layout->bits = bits;
  layout->channels = channels;
  return true;
}

// Unfilters one row (PNG filter `filter`, `bpp` bytes a pixel) from `in`
// into `out`, with `prev` the row above unfiltered (zeros for the first).
// `out` may lie below `in` in the same buffer (in place with the filter
// bytes removed): every out[i] is written after in[i] and every in[j < i]
// was read, and out never reaches `in + len`.
void Unfilter(int filter, const uint8_t* in, const uint8_t* prev, size_t len,
              size_t bpp, uint8_t* out) {
  const size_t head = std::min(bpp, len);
  switch (filter) {
    case 0:
      std::memmove(out, in, len);
      break;
    case 1:  // Sub
      for (size_t i = 0; i < head; ++i) out[i] = in[i];
      for (size_t i = bpp; i < len; ++i) {
        out[i] = static_cast<uint8_t>(in[i] + out[i - bpp]);
      }
      break;
    case 2:  // Up
      for (size_t i = 0; i < len; ++i) {
        out[i] = static_cast<uint8_t>(in[i] + prev[i]);
      }
      break;
    case 3:  // Average
      for (size_t i = 0; i < head; ++i) {
        out[i] = static_cast<uint8_t>(in[i] + (prev[i] >> 1));
      }
      for (size_t i = bpp; i < len; ++i) {
        out[i] = static_cast<uint8_t>(in[i] + ((out[i - bpp] + prev[i]) >> 1));
      }
      break;
    default: {  // Paeth
      for (size_t i = 0; i < head; ++i) {
        out[i] = static_cast<uint8_t>(in[i] + prev[i]);
      }
      for (size_t i = bpp; i < len; ++i) {
        const int a = out[i - bpp], b = prev[i], c = prev[i - bpp];
        const int pa = std::abs(b - c), pb = std::abs(a - c),
                  pc = std::abs(a + b - 2 * c);
        const int predictor = (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
        out[i] = static_cast<uint8_t>(in[i] + predictor);
      }
      break;
    }
  }
}

// Inflates the zlib stream `in` into exactly `out_size` bytes at `out`;
// false unless the stream is whole, ends where `in` ends and has the
// 32 KiB window every encoder writes (a smaller declared window is a
// stream zlib may refuse; those go to libspng).
bool Inflate(const uint8_t* in, size_t in_size, uint8_t* out, size_t out_size) {
  if (in_size < 2 || in[0] != 0x78) return false;
  std::unique_ptr<libdeflate_decompressor, void (*)(libdeflate_decompressor*)>
      d(libdeflate_alloc_decompressor(), libdeflate_free_decompressor);
  if (!d) return false;
  size_t used = 0;
  return libdeflate_zlib_decompress_ex(d.get(), in, in_size, out, out_size,
                                       &used, nullptr) == LIBDEFLATE_SUCCESS &&
         used == in_size;
}

// Unfilters the h rows of `stride` bytes (a filter byte, then row_bytes)
// at `data` in place into h rows of row_bytes at `data`.
bool UnfilterRows(uint8_t* data, size_t h, size_t row_bytes, size_t bpp) {
  const size_t stride = row_bytes + 1;
  const std::vector<uint8_t> zeros(row_bytes, 0);
  const uint8_t* prev = zeros.data();
  for (size_t y = 0; y < h; ++y) {
    const int filter = data[y * stride];
    if (filter > 4) return false;
    uint8_t* out = data + y * row_bytes;
    Unfilter(filter, data + y * stride + 1, prev, row_bytes, bpp, out);
    prev = out;
  }
  return true;
}

}  // namespace

bool ParseSimplePngHeader(const unsigned char* bytes, size_t size,
                          PngInfo* info) {
  Layout layout;
  return ParseHeader(bytes, size, info, &layout);
}

bool DecodeSimplePng(std::vector<uint8_t>* file, const PngInfo& info,
                     std::vector<uint8_t>* u8, std::vector<uint16_t>* u16,
                     std::vector<uint8_t>* mask) {
  u8->clear();
  u16->clear();
  mask->clear();
  uint8_t* p = file->data();
  const size_t size = file->size();
  PngInfo declared;
  Layout layout;
  if (!ParseHeader(p, size, &declared, &layout) ||
      declared.width != info.width || declared.height != info.height ||
      declared.channels != info.channels) {
    return false;
  }

  // The chunks: every CRC right, one run of IDAT, IEND last in the file.
  struct Piece {
    size_t offset, length;
  };
  std::vector<Piece> idat;
  const uint8_t* mask_data = nullptr;
  size_t mask_length = 0;
  bool idat_done = false, iend = false;
  for (size_t pos = kSimplePngHeaderBytes; !iend;) {
    if (size - pos < 12) return false;
    const uint32_t length = Get32(p + pos);
    if (length > kMaxChunkLength || length > size - pos - 12) return false;
    const uint8_t* type = p + pos + 4;
    if (libdeflate_crc32(0, type, length + 4) != Get32(type + 4 + length)) {
      return false;
    }
    if (IsType(type, "IDAT")) {
      if (idat_done || length == 0) return false;
      idat.push_back({pos + 8, length});
    } else {
      idat_done = !idat.empty();
      if (IsType(type, "IEND")) {
        if (length != 0 || pos + 12 != size || !idat_done) return false;
        iend = true;
      } else if (IsType(type, kPngMaskChunk)) {
        if (idat_done || mask_data != nullptr || length > kMaxMaskChunk) {
          return false;
        }
        mask_data = type + 4;
        mask_length = length;
      } else {
        return false;
      }
    }
    pos += 12 + size_t{length};
  }
  // The mask first: the image data is gathered over it.
  if (mask_data != nullptr &&
      !DecodeMaskChunk(mask_data, mask_length, info.width, info.height, mask)
           .ok()) {
    mask->clear();
    return false;
  }
  // The image data, gathered to the start of the buffer.
  size_t stream = 0;
  for (const Piece& piece : idat) {
    std::memmove(p + stream, p + piece.offset, piece.length);
    stream += piece.length;
  }

  const size_t w = info.width, h = info.height;
  const size_t bytes = size_t(layout.bits / 8);
  const size_t bpp = size_t(layout.channels) * bytes;
  const size_t row_bytes = w * bpp;
  const size_t raw = (row_bytes + 1) * h;
  const size_t n = w * h * size_t(layout.channels);
  bool ok = false;
  if (bytes == 1) {
    ReserveHuge(u8, raw);
    u8->resize(raw);
    ok = Inflate(p, stream, u8->data(), raw) &&
         UnfilterRows(u8->data(), h, row_bytes, bpp);
    if (ok) u8->resize(n);
  } else {
    ReserveHuge(u16, (raw + 1) / 2);
    u16->resize((raw + 1) / 2);
    uint8_t* data = reinterpret_cast<uint8_t*>(u16->data());
    ok = Inflate(p, stream, data, raw) && UnfilterRows(data, h, row_bytes, bpp);
    if (ok) {
      u16->resize(n);
      if constexpr (std::endian::native == std::endian::little) {
        for (uint16_t& v : *u16) {  // big-endian samples to host order
          v = static_cast<uint16_t>(v << 8 | v >> 8);
        }
      }
    }
  }
  if (!ok) {
    *u8 = {};
    *u16 = {};
    mask->clear();
  }
  return ok;
}

}  // namespace relief::stimuli::internal
