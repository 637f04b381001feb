#include "png_codec.h"

#include <isa-l/igzip_lib.h>
#include <libdeflate.h>
#include <spng.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <memory>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "kernels.h"
#include "relief/stimuli/image_io.h"

namespace relief::stimuli::internal {

namespace {

constexpr unsigned char kSignature[8] = {0x89, 'P',  'N',  'G',
                                         '\r', '\n', 0x1a, '\n'};

constexpr const char* kMaskChunk = kPngMaskChunk;
constexpr uint8_t kMaskVersion = 1;

// Ancillary chunks (text, ICC profiles, the mask) are kept in memory by
// libspng; a file cannot make it hold more than this.
constexpr size_t kChunkLimit = size_t{64} << 20;

std::string SpngError(int code) {
  const char* why = spng_strerror(code);
  return why ? why : "unknown error";
}

}  // namespace

bool IsPngSignature(const unsigned char* bytes, size_t size) {
  return size >= 8 && std::memcmp(bytes, kSignature, 8) == 0;
}

// ---------------------------------------------------------------------------
// Decoding.

struct PngReader::Impl {
  spng_ctx* ctx = nullptr;
  spng_ihdr ihdr{};
  PngInfo info;
  bool has_trns = false;
  spng_trns trns{};
  spng_plte plte{};
};

PngReader::PngReader() : impl_(new Impl) {}

PngReader::~PngReader() {
  if (impl_->ctx) spng_ctx_free(impl_->ctx);
  delete impl_;
}

Status PngReader::Open(std::FILE* file, PngInfo* info) {
  Impl& m = *impl_;
  m.ctx = spng_ctx_new(0);
  if (m.ctx == nullptr) return Status::Internal("out of memory");
  // As libpng (and so OpenImageIO) does: a bad checksum in a critical chunk
  // is an error, an ancillary chunk with one is dropped.
  spng_set_crc_action(m.ctx, SPNG_CRC_ERROR, SPNG_CRC_DISCARD);
  spng_set_chunk_limits(m.ctx, kChunkLimit, kChunkLimit);
  spng_set_option(m.ctx, SPNG_KEEP_UNKNOWN_CHUNKS, 1);
  int ret = spng_set_png_file(m.ctx, file);
  if (ret == 0) ret = spng_get_ihdr(m.ctx, &m.ihdr);
  if (ret != 0)
    return Status::InvalidInput("not a valid PNG: " + SpngError(ret));
  const int ct = m.ihdr.color_type;
  m.has_trns =
      (ct == SPNG_COLOR_TYPE_GRAYSCALE || ct == SPNG_COLOR_TYPE_TRUECOLOR ||
       ct == SPNG_COLOR_TYPE_INDEXED) &&
      spng_get_trns(m.ctx, &m.trns) == 0;
  if (ct == SPNG_COLOR_TYPE_INDEXED) {
    ret = spng_get_plte(m.ctx, &m.plte);
    if (ret != 0) {
      return Status::InvalidInput("not a valid PNG: " + SpngError(ret));
    }
  }
  m.info.width = m.ihdr.width;
  m.info.height = m.ihdr.height;
  m.info.bytes_per_sample = m.ihdr.bit_depth == 16 ? 2 : 1;
  switch (ct) {
    case SPNG_COLOR_TYPE_GRAYSCALE:
      m.info.channels = m.has_trns ? 2 : 1;
      break;
    case SPNG_COLOR_TYPE_TRUECOLOR:
      m.info.channels = m.has_trns ? 4 : 3;
      break;
    case SPNG_COLOR_TYPE_INDEXED:
      m.info.channels = m.has_trns ? 4 : 3;
      break;
    case SPNG_COLOR_TYPE_GRAYSCALE_ALPHA:
      m.info.channels = 2;
      break;
    default:
      m.info.channels = 4;
      break;
  }
  *info = m.info;
  return Status::Ok();
}

namespace {

// Sample `x` of a packed row of `bits`-bit samples (1, 2, 4 or 8).
inline unsigned PackedSample(const uint8_t* row, size_t x, int bits) {
  if (bits == 8) return row[x];
  const size_t bit = x * bits;
  const int shift = 8 - bits - int(bit % 8);
  return (row[bit / 8] >> shift) & ((1u << bits) - 1);
}

// The Expand functions widen the rows of a layout that libspng does not
// decode in place (`raw`, `row_bytes` apart) to Relief's `n` samples: 8 or
// 16 bits a sample, alpha from tRNS, palettes expanded.

// Gray or RGB with a tRNS colour: alpha 0 where the pixel equals it.
void Expand16WithTrns(const std::vector<uint8_t>& raw, size_t row_bytes,
                      size_t n, size_t w, size_t h, int nch, int ct,
                      const spng_trns& trns, std::vector<uint16_t>* u16) {
  u16->resize(n);
  const int color = nch - 1;
  const uint16_t key[3] = {
      ct == SPNG_COLOR_TYPE_GRAYSCALE ? trns.gray : trns.red, trns.green,
      trns.blue};
  for (size_t y = 0; y < h; ++y) {
    const uint16_t* in =
        reinterpret_cast<const uint16_t*>(raw.data() + y * row_bytes);
    uint16_t* out = u16->data() + y * w * nch;
    for (size_t x = 0; x < w; ++x) {
      bool transparent = true;
      for (int c = 0; c < color; ++c) {
        out[x * nch + c] = in[x * color + c];
        transparent &= in[x * color + c] == key[c];
      }
      out[x * nch + color] = transparent ? 0 : 65535;
    }
  }
}

// Palette to RGB(A). Indices past the palette are black and opaque,
// as libpng makes them.
void ExpandPalette(const std::vector<uint8_t>& raw, size_t row_bytes, size_t n,
                   size_t w, size_t h, int nch, int bits, const spng_plte& plte,
                   const spng_trns& trns, std::vector<uint8_t>* u8) {
  u8->resize(n);
  for (size_t y = 0; y < h; ++y) {
    const uint8_t* in = raw.data() + y * row_bytes;
    uint8_t* out = u8->data() + y * w * nch;
    for (size_t x = 0; x < w; ++x) {
      const unsigned index = PackedSample(in, x, bits);
      uint8_t* px = out + x * nch;
      if (index < plte.n_entries) {
        px[0] = plte.entries[index].red;
        px[1] = plte.entries[index].green;
        px[2] = plte.entries[index].blue;
      } else {
        px[0] = px[1] = px[2] = 0;
      }
      if (nch == 4) {
        px[3] = index < trns.n_type3_entries ? trns.type3_alpha[index] : 255;
      }
    }
  }
}

// 1/2/4/8-bit gray, scaled to 8 bits (v * 255 / (2^bits - 1), exact
// by bit replication); with tRNS, alpha 0 where the stored value is
// the tRNS one.
void ExpandGray(const std::vector<uint8_t>& raw, size_t row_bytes, size_t n,
                size_t w, size_t h, int nch, int bits, const spng_trns& trns,
                std::vector<uint8_t>* u8) {
  u8->resize(n);
  const unsigned scale = bits == 1   ? 255
                         : bits == 2 ? 0x55
                         : bits == 4 ? 0x11
                                     : 1;
  for (size_t y = 0; y < h; ++y) {
    const uint8_t* in = raw.data() + y * row_bytes;
    uint8_t* out = u8->data() + y * w * nch;
    for (size_t x = 0; x < w; ++x) {
      const unsigned v = PackedSample(in, x, bits);
      out[x * nch] = static_cast<uint8_t>(v * scale);
      if (nch == 2) out[x * nch + 1] = v == trns.gray ? 0 : 255;
    }
  }
}

// 8-bit RGB with a tRNS colour.
void ExpandRgb8WithTrns(const std::vector<uint8_t>& raw, size_t row_bytes,
                        size_t n, size_t w, size_t h, const spng_trns& trns,
                        std::vector<uint8_t>* u8) {
  u8->resize(n);
  for (size_t y = 0; y < h; ++y) {
    const uint8_t* in = raw.data() + y * row_bytes;
    uint8_t* out = u8->data() + y * w * 4;
    for (size_t x = 0; x < w; ++x) {
      const uint8_t* p = in + x * 3;
      std::memcpy(out + x * 4, p, 3);
      out[x * 4 + 3] =
          p[0] == trns.red && p[1] == trns.green && p[2] == trns.blue ? 0 : 255;
    }
  }
}

// The object mask of a Relief render (an rlMK chunk), if the file has one.
Status ReadObjectMask(spng_ctx* ctx, size_t w, size_t h,
                      std::vector<uint8_t>* mask) {
  mask->clear();
  uint32_t count = 0;
  if (spng_get_unknown_chunks(ctx, nullptr, &count) == 0 && count > 0) {
    std::vector<spng_unknown_chunk> chunks(count);
    if (spng_get_unknown_chunks(ctx, chunks.data(), &count) == 0) {
      for (const spng_unknown_chunk& c : chunks) {
        if (std::memcmp(c.type, kMaskChunk, 4) != 0) continue;
        return DecodeMaskChunk(static_cast<const uint8_t*>(c.data), c.length, w,
                               h, mask);
      }
    }
  }
  return Status::Ok();
}

}  // namespace

Status DecodeMaskChunk(const uint8_t* data, size_t length, size_t w, size_t h,
                       std::vector<uint8_t>* mask) {
  mask->clear();
  const size_t row = (w + 7) / 8;
  std::vector<uint8_t> bits_in(row * h);
  libdeflate_decompressor* d = libdeflate_alloc_decompressor();
  const bool ok =
      d != nullptr && length >= 1 && data[0] == kMaskVersion &&
      libdeflate_zlib_decompress(d, data + 1, length - 1, bits_in.data(),
                                 bits_in.size(), nullptr) == LIBDEFLATE_SUCCESS;
  if (d) libdeflate_free_decompressor(d);
  if (!ok)
    return Status::InvalidInput("its object mask (rlMK chunk) is corrupt");
  mask->resize(w * h);
  for (size_t y = 0; y < h; ++y) {
    for (size_t x = 0; x < w; ++x) {
      (*mask)[y * w + x] = (bits_in[y * row + x / 8] >> (7 - x % 8)) & 1;
    }
  }
  return Status::Ok();
}

Status PngReader::Decode(std::vector<uint8_t>* u8, std::vector<uint16_t>* u16,
                         std::vector<uint8_t>* mask) {
  Impl& m = *impl_;
  const size_t w = m.info.width, h = m.info.height;
  const int nch = m.info.channels;
  const int bits = m.ihdr.bit_depth;
  const int ct = m.ihdr.color_type;
  size_t raw_size = 0;
  int ret = spng_decoded_image_size(m.ctx, SPNG_FMT_PNG, &raw_size);
  if (ret != 0) return Status::InvalidInput(SpngError(ret));
  const size_t n = w * h * size_t(nch);
  u8->clear();
  u16->clear();

  // 8/16-bit gray, gray+alpha, RGB and RGBA without tRNS decode in place:
  // libspng's native layout (16-bit in host order) is the result.
  const bool in_place =
      !m.has_trns && ct != SPNG_COLOR_TYPE_INDEXED && bits >= 8;
  if (in_place) {
    if (bits == 16) {
      u16->resize(n);
      if (raw_size != n * 2) return Status::Internal("PNG row size mismatch");
      ret = spng_decode_image(m.ctx, u16->data(), raw_size, SPNG_FMT_PNG, 0);
    } else {
      u8->resize(n);
      if (raw_size != n) return Status::Internal("PNG row size mismatch");
      ret = spng_decode_image(m.ctx, u8->data(), raw_size, SPNG_FMT_PNG, 0);
    }
    if (ret != 0) {
      u8->clear();
      u16->clear();
      return Status::InvalidInput(SpngError(ret));
    }
  } else {
    std::vector<uint8_t> raw(raw_size);
    ret = spng_decode_image(m.ctx, raw.data(), raw.size(), SPNG_FMT_PNG, 0);
    if (ret != 0) return Status::InvalidInput(SpngError(ret));
    const size_t row_bytes = raw_size / h;
    if (bits == 16) {
      Expand16WithTrns(raw, row_bytes, n, w, h, nch, ct, m.trns, u16);
    } else if (ct == SPNG_COLOR_TYPE_INDEXED) {
      ExpandPalette(raw, row_bytes, n, w, h, nch, bits, m.plte, m.trns, u8);
    } else if (ct == SPNG_COLOR_TYPE_GRAYSCALE) {
      ExpandGray(raw, row_bytes, n, w, h, nch, bits, m.trns, u8);
    } else {
      ExpandRgb8WithTrns(raw, row_bytes, n, w, h, m.trns, u8);
    }
  }

  return ReadObjectMask(m.ctx, w, h, mask);
}

// ---------------------------------------------------------------------------
// Encoding.

// SSE2 (every x86-64 processor) where available: the clamp is maxps/minps,
// which return the second operand for NaN (so NaN becomes 0), and the
// product is formed in double, where it is exact.
size_t QuantizeTo8Avx512(const float* in, size_t n, uint8_t* out);
size_t QuantizeTo16Avx512(const float* in, size_t n, uint16_t* out);
size_t PaethFilterAvx512(const uint8_t* cur, const uint8_t* prev, size_t from,
                         size_t len, size_t bpp, uint8_t* out);

void QuantizeTo8(const float* in, size_t n, uint8_t* out) {
  size_t i = 0;
  if (ActiveIsa() == Isa::kAvx512) i = QuantizeTo8Avx512(in, n, out);
#if defined(__SSE2__)
  const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f);
  const __m128d scale = _mm_set1_pd(255.0), half = _mm_set1_pd(0.5);
  auto four = [&](const float* p) {
    const __m128 v = _mm_min_ps(_mm_max_ps(_mm_loadu_ps(p), zero), one);
    const __m128d lo = _mm_add_pd(_mm_mul_pd(_mm_cvtps_pd(v), scale), half);
    const __m128d hi =
        _mm_add_pd(_mm_mul_pd(_mm_cvtps_pd(_mm_movehl_ps(v, v)), scale), half);
    return _mm_unpacklo_epi64(_mm_cvttpd_epi32(lo), _mm_cvttpd_epi32(hi));
  };
  for (; i + 16 <= n; i += 16) {
    const __m128i a = _mm_packs_epi32(four(in + i), four(in + i + 4));
    const __m128i b = _mm_packs_epi32(four(in + i + 8), four(in + i + 12));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i),
                     _mm_packus_epi16(a, b));
  }
#endif
  // 255 v is exact in double for every float v, and adding 0.5 is exact
  // below 2^16, so truncating x + 0.5 is lround(x): halves away from zero.
  for (; i < n; ++i) {
    const float v = in[i];
    const float c = v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;  // NaN -> 0
    out[i] = static_cast<uint8_t>(static_cast<int>(255.0 * c + 0.5));
  }
}

void QuantizeTo16(const float* in, size_t n, uint16_t* out) {
  size_t i = 0;
  if (ActiveIsa() == Isa::kAvx512) i = QuantizeTo16Avx512(in, n, out);
#if defined(__SSE2__)
  const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f);
  const __m128d scale = _mm_set1_pd(65535.0), half = _mm_set1_pd(0.5);
  const __m128i bias = _mm_set1_epi32(32768);
  const __m128i flip = _mm_set1_epi16(static_cast<int16_t>(0x8000));
  auto four = [&](const float* p) {
    const __m128 v = _mm_min_ps(_mm_max_ps(_mm_loadu_ps(p), zero), one);
    const __m128d lo = _mm_add_pd(_mm_mul_pd(_mm_cvtps_pd(v), scale), half);
    const __m128d hi =
        _mm_add_pd(_mm_mul_pd(_mm_cvtps_pd(_mm_movehl_ps(v, v)), scale), half);
    // Shifted into the signed range, so that a signed pack keeps it.
    return _mm_sub_epi32(
        _mm_unpacklo_epi64(_mm_cvttpd_epi32(lo), _mm_cvttpd_epi32(hi)), bias);
  };
  for (; i + 8 <= n; i += 8) {
    const __m128i w = _mm_packs_epi32(four(in + i), four(in + i + 4));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i),
                     _mm_xor_si128(w, flip));
  }
#endif
  for (; i < n; ++i) {
    const float v = in[i];
    const float c = v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;
    out[i] = static_cast<uint16_t>(static_cast<int>(65535.0 * c + 0.5));
  }
}

namespace {

void Put32(std::string* s, uint32_t v) {
  const char b[4] = {char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
  s->append(b, 4);
}

}  // namespace

void AppendPngChunk(std::string* out, const char type[4], const void* data,
                    size_t size) {
  Put32(out, static_cast<uint32_t>(size));
  const size_t start = out->size();
  out->append(type, 4);
  if (size > 0) out->append(static_cast<const char*>(data), size);
  Put32(out, libdeflate_crc32(0, out->data() + start, size + 4));
}

namespace {

void AppendChunk(std::string* out, const char type[4], const void* data,
                 size_t size) {
  AppendPngChunk(out, type, data, size);
}

enum Filter : uint8_t {
  kNone = 0,
  kSub = 1,
  kUp = 2,
  kAverage = 3,
  kPaeth = 4
};

// Filters `cur` (with `prev` the row above, zeros for the first row) into
// `out`; bpp = bytes per pixel.
void ApplyFilter(Filter f, const uint8_t* __restrict cur,
                 const uint8_t* __restrict prev, size_t len, size_t bpp,
                 uint8_t* __restrict out) {
  switch (f) {
    case kNone:
      std::memcpy(out, cur, len);
      break;
    case kSub:
      for (size_t i = 0; i < bpp && i < len; ++i) out[i] = cur[i];
      for (size_t i = bpp; i < len; ++i) {
        out[i] = static_cast<uint8_t>(cur[i] - cur[i - bpp]);
      }
      break;
    case kUp:
      for (size_t i = 0; i < len; ++i) {
        out[i] = static_cast<uint8_t>(cur[i] - prev[i]);
      }
      break;
    case kAverage:
      for (size_t i = 0; i < bpp && i < len; ++i) {
        out[i] = static_cast<uint8_t>(cur[i] - (prev[i] >> 1));
      }
      for (size_t i = bpp; i < len; ++i) {
        out[i] = static_cast<uint8_t>(cur[i] - ((cur[i - bpp] + prev[i]) >> 1));
      }
      break;
    case kPaeth:
      for (size_t i = 0; i < bpp && i < len; ++i) {
        out[i] = static_cast<uint8_t>(cur[i] - prev[i]);
      }
      // Branch-free, so that the compiler vectorizes it (every input is
      // known when encoding): with p = a + b - c, |p - a| = |b - c|,
      // |p - b| = |a - c| and |p - c| = |a + b - 2c|.
      size_t i = bpp;
      if (ActiveIsa() == Isa::kAvx512) {
        i += PaethFilterAvx512(cur, prev, i, len, bpp, out);
      }
#if defined(__SSE2__)
      for (; i + 8 <= len; i += 8) {
        const __m128i zero = _mm_setzero_si128();
        auto load8 = [&](const uint8_t* p) {
          return _mm_unpacklo_epi8(
              _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p)), zero);
        };
        const __m128i a = load8(cur + i - bpp), b = load8(prev + i),
                      c = load8(prev + i - bpp), x = load8(cur + i);
        auto abs16 = [&](__m128i v) {
          return _mm_max_epi16(v, _mm_sub_epi16(zero, v));
        };
        const __m128i pa = abs16(_mm_sub_epi16(b, c));
        const __m128i pb = abs16(_mm_sub_epi16(a, c));
        const __m128i pc =
            abs16(_mm_sub_epi16(_mm_add_epi16(a, b), _mm_add_epi16(c, c)));
        // a where pa <= pb and pa <= pc; else b where pb <= pc; else c.
        const __m128i use_a = _mm_andnot_si128(
            _mm_or_si128(_mm_cmpgt_epi16(pa, pb), _mm_cmpgt_epi16(pa, pc)),
            _mm_set1_epi16(-1));
        const __m128i use_b =
            _mm_andnot_si128(_mm_cmpgt_epi16(pb, pc), _mm_set1_epi16(-1));
        const __m128i bc =
            _mm_or_si128(_mm_and_si128(use_b, b), _mm_andnot_si128(use_b, c));
        const __m128i pred =
            _mm_or_si128(_mm_and_si128(use_a, a), _mm_andnot_si128(use_a, bc));
        const __m128i d =
            _mm_and_si128(_mm_sub_epi16(x, pred), _mm_set1_epi16(0xff));
        _mm_storel_epi64(reinterpret_cast<__m128i*>(out + i),
                         _mm_packus_epi16(d, zero));
      }
#endif
      for (; i < len; ++i) {
        const int a = cur[i - bpp], b = prev[i], c = prev[i - bpp];
        const int pa = std::abs(b - c), pb = std::abs(a - c),
                  pc = std::abs(a + b - 2 * c);
        const int predictor = (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
        out[i] = static_cast<uint8_t>(cur[i] - predictor);
      }
      break;
  }
}

// libpng's heuristic: the filter whose output, read as signed bytes, has
// the smallest sum of magnitudes.
uint64_t Cost(const uint8_t* row, size_t len) {
  uint64_t sum = 0;
  for (size_t i = 0; i < len; ++i) {
    sum += static_cast<uint64_t>(std::abs(static_cast<int8_t>(row[i])));
  }
  return sum;
}

// Level 1 (the default) compresses with ISA-L's igzip level 1: on rendered
// photographs about six times as fast as libdeflate's level 1 at the same
// size (docs/PERFORMANCE.md "Whole jobs"). Other levels use libdeflate.
bool UseIsal(int level, size_t size) {
  return level == 1 && size <= (size_t{1} << 31);
}

// Appends the zlib stream of `data` to `out`; its size, or 0 where ISA-L
// failed (out restored). `level_buf` holds the compressor's state.
size_t IsalCompress(const uint8_t* data, size_t size,
                    std::vector<uint8_t>* level_buf, std::string* out) {
  const size_t at = out->size();
  // Room for stored blocks should the data not compress.
  const size_t room = size + size / 16 + 4096;
  out->resize(at + room);
  if (level_buf->size() < ISAL_DEF_LVL1_DEFAULT) {
    level_buf->resize(ISAL_DEF_LVL1_DEFAULT);
  }
  isal_zstream z;
  isal_deflate_stateless_init(&z);
  z.level = 1;
  z.level_buf = level_buf->data();
  z.level_buf_size = ISAL_DEF_LVL1_DEFAULT;
  z.gzip_flag = IGZIP_ZLIB;
  z.end_of_stream = 1;
  z.flush = NO_FLUSH;
  z.next_in = const_cast<uint8_t*>(data);
  z.avail_in = static_cast<uint32_t>(size);
  z.next_out = reinterpret_cast<uint8_t*>(out->data() + at);
  z.avail_out = static_cast<uint32_t>(std::min<size_t>(room, UINT32_MAX));
  const int rc = isal_deflate_stateless(&z);
  if (rc != COMP_OK || z.avail_in != 0) {
    out->resize(at);
    return 0;
  }
  return z.total_out;
}

// The filter of each level: none where nothing is compressed (level 0),
// Paeth (the best single filter on rendered textures, measured in
// docs/PERFORMANCE.md) for levels 1 to 9, and libpng's per-row choice for
// the slow levels 10 to 12.
bool AdaptiveFilter(int level) { return level >= 10; }
Filter FixedFilter(int level) { return level == 0 ? kNone : kPaeth; }

// The quantized rows of the image, each behind its filter byte: PNG's
// uncompressed image data, into `filtered` (every byte written).
void FilteredRows(size_t w, size_t h, int channels, int bit_depth,
                  const float* pixels, int level,
                  std::vector<uint8_t>* filtered_rows) {
  const size_t samples = w * channels;
  const size_t bpp = size_t(channels) * (bit_depth / 8);
  const size_t row_bytes = w * bpp;
  std::vector<uint8_t>& filtered = *filtered_rows;
  // Kept at its size where it is reused: no byte need be cleared.
  if (filtered.size() != (row_bytes + 1) * h) {
    filtered.resize((row_bytes + 1) * h);
  }
  std::vector<uint8_t> cur(row_bytes), prev(row_bytes, 0);
  std::vector<uint16_t> words(bit_depth == 16 ? samples : 0);
  std::vector<uint8_t> trial(AdaptiveFilter(level) ? row_bytes : 0);
  std::vector<uint8_t> best(AdaptiveFilter(level) ? row_bytes : 0);
  for (size_t y = 0; y < h; ++y) {
    const float* src = pixels + y * samples;
    if (bit_depth == 8) {
      QuantizeTo8(src, samples, cur.data());
    } else {
      QuantizeTo16(src, samples, words.data());
      for (size_t i = 0; i < samples; ++i) {
        cur[2 * i] = static_cast<uint8_t>(words[i] >> 8);
        cur[2 * i + 1] = static_cast<uint8_t>(words[i]);
      }
    }
    uint8_t* dst = filtered.data() + y * (row_bytes + 1);
    if (AdaptiveFilter(level)) {
      uint64_t best_cost = UINT64_MAX;
      Filter best_filter = kNone;
      for (Filter f : {kNone, kSub, kUp, kAverage, kPaeth}) {
        ApplyFilter(f, cur.data(), prev.data(), row_bytes, bpp, trial.data());
        const uint64_t cost = Cost(trial.data(), row_bytes);
        if (cost < best_cost) {
          best_cost = cost;
          best_filter = f;
          best.swap(trial);
        }
      }
      dst[0] = best_filter;
      std::memcpy(dst + 1, best.data(), row_bytes);
    } else {
      const Filter f = FixedFilter(level);
      dst[0] = f;
      ApplyFilter(f, cur.data(), prev.data(), row_bytes, bpp, dst + 1);
    }
    cur.swap(prev);
  }
}

// The mask chunk's data (docs/STIMULI.md, "Image files"): its version byte
// and the bit-packed mask, compressed; empty where no pixel is masked out.
Status MaskChunk(size_t w, size_t h, const std::vector<uint8_t>* mask,
                 libdeflate_compressor* compressor, std::string* chunk) {
  chunk->clear();
  if (mask == nullptr || mask->size() != w * h ||
      std::memchr(mask->data(), 0, mask->size()) == nullptr) {
    return Status::Ok();
  }
  const size_t row = (w + 7) / 8;
  std::vector<uint8_t> bits(row * h, 0);
  for (size_t y = 0; y < h; ++y) {
    for (size_t x = 0; x < w; ++x) {
      if ((*mask)[y * w + x]) bits[y * row + x / 8] |= 0x80 >> (x % 8);
    }
  }
  chunk->resize(1 + libdeflate_zlib_compress_bound(compressor, bits.size()));
  (*chunk)[0] = static_cast<char>(kMaskVersion);
  const size_t size =
      libdeflate_zlib_compress(compressor, bits.data(), bits.size(),
                               chunk->data() + 1, chunk->size() - 1);
  if (size == 0) return Status::Internal("PNG compression failed");
  chunk->resize(1 + size);
  return Status::Ok();
}

void AppendHeader(int width, int height, int channels, int bit_depth,
                  std::string* out) {
  uint8_t ihdr[13];
  const uint32_t wh[2] = {uint32_t(width), uint32_t(height)};
  for (int k = 0; k < 2; ++k) {
    for (int b = 0; b < 4; ++b)
      ihdr[4 * k + b] = uint8_t(wh[k] >> (24 - 8 * b));
  }
  static constexpr uint8_t kColorType[5] = {0, 0, 4, 2, 6};
  ihdr[8] = static_cast<uint8_t>(bit_depth);
  ihdr[9] = kColorType[channels];
  ihdr[10] = ihdr[11] = ihdr[12] = 0;  // deflate, adaptive filtering, no
                                       // interlace
  AppendChunk(out, "IHDR", ihdr, sizeof(ihdr));
}

// The image data compressed straight into its IDAT chunk (length and CRC
// filled in after), or into several where it passes PNG's chunk limit.
// Frees `filtered` once compressed unless `keep` (a reused buffer).
Status AppendImageData(int level, libdeflate_compressor* compressor,
                       std::vector<uint8_t>* level_buf,
                       std::vector<uint8_t>* filtered, bool keep,
                       std::string* out) {
  const size_t filtered_size = filtered->size();
  const size_t idat_at = out->size();
  Put32(out, 0);
  out->append("IDAT", 4);
  const size_t data_at = out->size();
  size_t idat_size = 0;
  if (UseIsal(level, filtered_size)) {
    idat_size = IsalCompress(filtered->data(), filtered_size, level_buf, out);
  }
  if (idat_size == 0) {  // other levels, or ISA-L could not
    out->resize(data_at +
                libdeflate_zlib_compress_bound(compressor, filtered_size));
    idat_size =
        libdeflate_zlib_compress(compressor, filtered->data(), filtered_size,
                                 out->data() + data_at, out->size() - data_at);
  }
  if (idat_size == 0) return Status::Internal("PNG compression failed");
  if (!keep) *filtered = {};
  out->resize(data_at + idat_size);
  constexpr size_t kMaxChunk = size_t{1} << 30;
  if (idat_size <= kMaxChunk) {
    for (int b = 0; b < 4; ++b) {
      (*out)[idat_at + b] = char(uint32_t(idat_size) >> (24 - 8 * b));
    }
    Put32(out, libdeflate_crc32(0, out->data() + idat_at + 4, idat_size + 4));
  } else {  // split into chunks PNG's 2^31 - 1 bytes allow
    const std::string idat = out->substr(data_at);
    out->resize(idat_at);
    for (size_t at = 0; at < idat_size; at += kMaxChunk) {
      AppendChunk(out, "IDAT", idat.data() + at,
                  std::min(kMaxChunk, idat_size - at));
    }
  }
  return Status::Ok();
}

}  // namespace

Status EncodePng(int width, int height, int channels, int bit_depth,
                 const float* pixels, int level,
                 const std::vector<uint8_t>* mask, std::string* out,
                 std::string_view color_chunks, PngWorkBuffers* buffers) {
  if (width <= 0 || height <= 0 || channels < 1 || channels > 4 ||
      (bit_depth != 8 && bit_depth != 16) || level < kMinPngLevel ||
      level > kMaxPngLevel) {
    return Status::Internal("bad PNG encoding parameters");
  }
  const size_t w = size_t(width), h = size_t(height);
  std::vector<uint8_t> own_rows, own_level_buf;
  const bool reuse = buffers != nullptr && buffers->rows != nullptr &&
                     buffers->compressor != nullptr;
  std::vector<uint8_t>& filtered = reuse ? *buffers->rows : own_rows;
  std::vector<uint8_t>& level_buf =
      reuse ? *buffers->compressor : own_level_buf;
  FilteredRows(w, h, channels, bit_depth, pixels, level, &filtered);
  std::unique_ptr<libdeflate_compressor, void (*)(libdeflate_compressor*)>
      compressor(libdeflate_alloc_compressor(level),
                 libdeflate_free_compressor);
  if (!compressor) return Status::Internal("out of memory (PNG encoder)");
  std::string mask_chunk;
  if (Status s = MaskChunk(w, h, mask, compressor.get(), &mask_chunk);
      !s.ok()) {
    return s;
  }
  out->clear();
  out->append(reinterpret_cast<const char*>(kSignature), 8);
  AppendHeader(width, height, channels, bit_depth, out);
  out->append(color_chunks);
  if (!mask_chunk.empty()) {
    AppendChunk(out, kMaskChunk, mask_chunk.data(), mask_chunk.size());
  }
  if (Status s = AppendImageData(level, compressor.get(), &level_buf, &filtered,
                                 reuse, out);
      !s.ok()) {
    return s;
  }
  AppendChunk(out, "IEND", nullptr, 0);
  return Status::Ok();
}

}  // namespace relief::stimuli::internal
