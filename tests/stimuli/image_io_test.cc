// Image files: Relief's own PNG and PGM/PPM decoders give exactly the
// samples OpenImageIO gives (which read every image before), over every PNG
// colour type, bit depth, palette, tRNS and interlacing; the encoder's
// rounding, levels and stored mask; the memory budget and the file-size
// checks before decoding; hostile GIF and OpenEXR headers; the module's
// search order; the fast path of simple PNG files against libspng.
#include "relief/stimuli/image_io.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <libdeflate.h>
#include <spng.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>

#include "stimuli/internal/image_module.h"
#include "stimuli/internal/png_codec.h"
#include "tests/stimuli/test_util.h"

namespace relief::stimuli {
namespace {

using relief::testing::ReadBytes;
using relief::testing::TempDir;
using relief::testing::WriteBytes;

// What OpenImageIO decodes, read as ReadImage read every file before
// (stored values, unassociated alpha, its own sample type).
struct Reference {
  int width = 0, height = 0, channels = 0, alpha_channel = -1;
  std::vector<double> values;
};

Reference ReadWithOiio(const std::string& path) {
  Reference r;
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path, &config);
  EXPECT_TRUE(in) << path << ": " << OIIO::geterror();
  if (!in) return r;
  const OIIO::ImageSpec spec = in->spec();
  r.width = spec.width;
  r.height = spec.height;
  r.channels = spec.nchannels;
  r.alpha_channel = spec.alpha_channel;
  if (r.alpha_channel < 0 && (r.channels == 2 || r.channels == 4)) {
    r.alpha_channel = r.channels - 1;
  }
  const size_t n = size_t(r.width) * r.height * r.channels;
  r.values.resize(n);
  if (spec.format == OIIO::TypeDesc::UINT16) {
    std::vector<uint16_t> buf(n);
    EXPECT_TRUE(in->read_image(0, 0, 0, r.channels, OIIO::TypeDesc::UINT16,
                               buf.data()));
    for (size_t i = 0; i < n; ++i) r.values[i] = buf[i] / 65535.0;
  } else if (spec.format == OIIO::TypeDesc::UINT8) {
    std::vector<uint8_t> buf(n);
    EXPECT_TRUE(
        in->read_image(0, 0, 0, r.channels, OIIO::TypeDesc::UINT8, buf.data()));
    for (size_t i = 0; i < n; ++i) r.values[i] = buf[i] / 255.0;
  } else {
    std::vector<float> buf(n);
    EXPECT_TRUE(
        in->read_image(0, 0, 0, r.channels, OIIO::TypeDesc::FLOAT, buf.data()));
    for (size_t i = 0; i < n; ++i) r.values[i] = buf[i];
  }
  return r;
}

void ExpectSameAsOiio(const std::string& path, const std::string& what) {
  Image image;
  const Status s = ReadImageFile(path, {}, &image);
  ASSERT_TRUE(s.ok()) << what << ": " << s.message();
  const Reference r = ReadWithOiio(path);
  ASSERT_EQ(image.width, r.width) << what;
  ASSERT_EQ(image.height, r.height) << what;
  ASSERT_EQ(image.channels, r.channels) << what;
  EXPECT_EQ(image.alpha_channel, r.alpha_channel) << what;
  ASSERT_EQ(image.sample_count(), r.values.size()) << what;
  size_t differ = 0;
  for (size_t i = 0; i < r.values.size(); ++i) {
    differ += image.Value(i) != r.values[i];
  }
  EXPECT_EQ(differ, 0u) << what;
}

// A PNG written by libspng from raw big-endian rows (any colour type, bit
// depth, palette, tRNS, interlacing).
std::string EncodeVariant(int width, int height, int color_type, int bits,
                          bool trns, bool interlace, std::mt19937& rng) {
  spng_ctx* ctx = spng_ctx_new(SPNG_CTX_ENCODER);
  spng_set_option(ctx, SPNG_ENCODE_TO_BUFFER, 1);
  spng_ihdr ihdr{};
  ihdr.width = uint32_t(width);
  ihdr.height = uint32_t(height);
  ihdr.bit_depth = uint8_t(bits);
  ihdr.color_type = uint8_t(color_type);
  ihdr.interlace_method = interlace ? 1 : 0;
  EXPECT_EQ(spng_set_ihdr(ctx, &ihdr), 0);
  const int samples = color_type == 2   ? 3
                      : color_type == 4 ? 2
                      : color_type == 6 ? 4
                                        : 1;
  std::uniform_int_distribution<int> byte(0, 255);
  const int max = (1 << bits) - 1;
  if (color_type == 3) {
    // A palette shorter than the indices reach: those are black, opaque.
    spng_plte plte{};
    plte.n_entries = uint32_t(std::min(max + 1, 200) - (bits == 1 ? 0 : 1));
    for (uint32_t i = 0; i < plte.n_entries; ++i) {
      plte.entries[i] = {uint8_t(byte(rng)), uint8_t(byte(rng)),
                         uint8_t(byte(rng)), 255};
    }
    EXPECT_EQ(spng_set_plte(ctx, &plte), 0);
  }
  // Pixel values drawn from a few levels, so that tRNS colours occur.
  std::uniform_int_distribution<int> level(0, 3);
  auto value = [&] { return std::min(max, level(rng) * (max / 3 + 1)); };
  if (trns) {
    spng_trns t{};
    if (color_type == 0) t.gray = uint16_t(std::min(max, max / 3 + 1));
    if (color_type == 2) t.red = t.green = t.blue = 0;
    if (color_type == 3) {
      t.n_type3_entries = uint32_t(std::min(max, 100));
      for (uint32_t i = 0; i < t.n_type3_entries; ++i) {
        t.type3_alpha[i] = uint8_t(byte(rng));
      }
    }
    EXPECT_EQ(spng_set_trns(ctx, &t), 0);
  }
  const size_t row = (size_t(width) * samples * bits + 7) / 8;
  std::vector<uint8_t> raw(row * height, 0);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width * samples; ++x) {
      const unsigned v = color_type == 3 ? unsigned(byte(rng)) & unsigned(max)
                                         : unsigned(value());
      if (bits == 16) {
        raw[y * row + 2 * x] = uint8_t(v >> 8);
        raw[y * row + 2 * x + 1] = uint8_t(v);
      } else {
        const size_t bit = size_t(x) * bits;
        raw[y * row + bit / 8] |= uint8_t(v << (8 - bits - bit % 8));
      }
    }
  }
  EXPECT_EQ(spng_encode_image(ctx, raw.data(), raw.size(), SPNG_FMT_RAW,
                              SPNG_ENCODE_FINALIZE),
            0);
  size_t size = 0;
  int error = 0;
  void* png = spng_get_png_buffer(ctx, &size, &error);
  std::string out(static_cast<const char*>(png), size);
  std::free(png);
  spng_ctx_free(ctx);
  return out;
}

TEST(ImageReadTest, PngVariantsDecodeAsOpenImageIODoes) {
  TempDir dir;
  std::mt19937 rng(7);
  struct Type {
    int color_type;
    std::vector<int> bits;
  };
  const std::vector<Type> types = {{0, {1, 2, 4, 8, 16}},
                                   {2, {8, 16}},
                                   {3, {1, 2, 4, 8}},
                                   {4, {8, 16}},
                                   {6, {8, 16}}};
  int count = 0;
  for (const Type& t : types) {
    for (int bits : t.bits) {
      for (bool trns : {false, true}) {
        if (trns && (t.color_type == 4 || t.color_type == 6)) continue;
        for (bool interlace : {false, true}) {
          std::string what = "ct";
          what += std::to_string(t.color_type);
          what += " bits";
          what += std::to_string(bits);
          if (trns) what += " trns";
          if (interlace) what += " adam7";
          std::string name = std::to_string(count++);
          name += ".png";
          const std::string path = dir.File(name);
          WriteBytes(path, EncodeVariant(13, 7, t.color_type, bits, trns,
                                         interlace, rng));
          ExpectSameAsOiio(path, what);
        }
      }
    }
  }
  EXPECT_EQ(count, 52);
}

// PNG files built by hand for the fast path (internal::DecodeSimplePng):
// `filters` cycled over the rows, the image data split into IDAT chunks of
// `idat_piece` bytes, an optional rlMK chunk and extra chunks before IDAT.
struct HandPng {
  int width = 0, height = 0, channels = 1, bits = 8;
  std::vector<uint8_t> rows;  // big-endian samples, no filter bytes
  std::vector<int> filters = {0, 1, 2, 3, 4};
  size_t idat_piece = 1 << 20;
  std::string before_idat;  // whole chunks
  std::string after_iend;
  bool mask = false;
};

uint8_t Paeth(int a, int b, int c) {
  const int pa = std::abs(b - c), pb = std::abs(a - c),
            pc = std::abs(a + b - 2 * c);
  return uint8_t((pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c));
}

std::string Chunk(const char* type, const std::string& data) {
  std::string out;
  internal::AppendPngChunk(&out, type, data.data(), data.size());
  return out;
}

std::string Zlib(const std::vector<uint8_t>& data) {
  libdeflate_compressor* c = libdeflate_alloc_compressor(6);
  std::string out(libdeflate_zlib_compress_bound(c, data.size()), '\0');
  out.resize(libdeflate_zlib_compress(c, data.data(), data.size(), out.data(),
                                      out.size()));
  libdeflate_free_compressor(c);
  return out;
}

std::string Build(const HandPng& p, std::string* stream_out = nullptr) {
  const size_t bpp = size_t(p.channels) * (p.bits / 8);
  const size_t row = size_t(p.width) * bpp;
  std::vector<uint8_t> filtered;
  for (int y = 0; y < p.height; ++y) {
    const uint8_t* cur = p.rows.data() + y * row;
    const uint8_t* prev = y > 0 ? cur - row : nullptr;
    const int f = p.filters[size_t(y) % p.filters.size()];
    filtered.push_back(uint8_t(f));
    for (size_t i = 0; i < row; ++i) {
      const int a = i >= bpp ? cur[i - bpp] : 0, b = prev ? prev[i] : 0,
                c = prev && i >= bpp ? prev[i - bpp] : 0;
      const int pred = f == 0   ? 0
                       : f == 1 ? a
                       : f == 2 ? b
                       : f == 3 ? (a + b) / 2
                                : Paeth(a, b, c);
      filtered.push_back(uint8_t(cur[i] - pred));
    }
  }
  const std::string stream =
      stream_out && !stream_out->empty() ? *stream_out : Zlib(filtered);
  if (stream_out) *stream_out = stream;
  std::string out("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr(13, '\0');
  const uint32_t wh[2] = {uint32_t(p.width), uint32_t(p.height)};
  for (int k = 0; k < 8; ++k) ihdr[k] = char(wh[k / 4] >> (24 - 8 * (k % 4)));
  static constexpr int kColorType[5] = {0, 0, 4, 2, 6};
  ihdr[8] = char(p.bits);
  ihdr[9] = char(kColorType[p.channels]);
  out += Chunk("IHDR", ihdr);
  out += p.before_idat;
  if (p.mask) {
    // Every third pixel background, as EncodePng stores it.
    std::vector<float> px(size_t(p.width) * p.height, 0.5f);
    std::vector<uint8_t> m(px.size(), 1);
    for (size_t i = 0; i < m.size(); i += 3) m[i] = 0;
    std::string png;
    EXPECT_TRUE(
        internal::EncodePng(p.width, p.height, 1, 8, px.data(), 6, &m, &png)
            .ok());
    const size_t at = png.find("rlMK") - 4;
    const uint32_t len = uint32_t(uint8_t(png[at])) << 24 |
                         uint32_t(uint8_t(png[at + 1])) << 16 |
                         uint32_t(uint8_t(png[at + 2])) << 8 |
                         uint32_t(uint8_t(png[at + 3]));
    out += png.substr(at, 12 + len);
  }
  for (size_t at = 0; at < stream.size(); at += p.idat_piece) {
    out += Chunk("IDAT", stream.substr(at, p.idat_piece));
  }
  out += Chunk("IEND", "");
  return out + p.after_iend;
}

struct Decoded {
  bool ok = false;
  std::vector<uint8_t> u8, mask;
  std::vector<uint16_t> u16;
};

// The fast path, on the bytes of a file.
Decoded Fast(const std::string& png) {
  Decoded d;
  internal::PngInfo info;
  const auto* bytes = reinterpret_cast<const unsigned char*>(png.data());
  if (!internal::ParseSimplePngHeader(bytes, png.size(), &info)) return d;
  std::vector<uint8_t> file(png.begin(), png.end());
  d.ok = internal::DecodeSimplePng(&file, info, &d.u8, &d.u16, &d.mask);
  return d;
}

// libspng, through PngReader.
Decoded Spng(const std::string& png) {
  Decoded d;
  std::FILE* f = fmemopen(const_cast<char*>(png.data()), png.size(), "rb");
  if (f == nullptr) return d;
  internal::PngReader reader;
  internal::PngInfo info;
  d.ok =
      reader.Open(f, &info).ok() && reader.Decode(&d.u8, &d.u16, &d.mask).ok();
  std::fclose(f);
  return d;
}

HandPng Random(int width, int height, int channels, int bits,
               std::mt19937& rng) {
  HandPng p;
  p.width = width;
  p.height = height;
  p.channels = channels;
  p.bits = bits;
  p.rows.resize(size_t(width) * height * channels * (bits / 8));
  // Smooth and noisy stretches, so that every filter meets both.
  std::uniform_int_distribution<int> byte(0, 255);
  for (size_t i = 0; i < p.rows.size(); ++i) {
    p.rows[i] = (i / 7) % 3 == 0 ? uint8_t(i / 5) : uint8_t(byte(rng));
  }
  return p;
}

TEST(ImageReadTest, SimplePngFastPathDecodesAsLibspng) {
  std::mt19937 rng(11);
  int decoded = 0;
  for (int bits : {8, 16}) {
    for (int channels = 1; channels <= 4; ++channels) {
      for (int width : {1, 2, 5, 33}) {
        for (bool mask : {false, true}) {
          HandPng p = Random(width, 23, channels, bits, rng);
          p.mask = mask;
          p.idat_piece = mask ? 7 : 1 << 20;  // many IDAT chunks, or one
          const std::string png = Build(p);
          const Decoded fast = Fast(png), spng = Spng(png);
          const std::string what = std::to_string(bits) + " bits, " +
                                   std::to_string(channels) + " channels, " +
                                   std::to_string(width) + " wide";
          ASSERT_TRUE(fast.ok) << what;
          ASSERT_TRUE(spng.ok) << what;
          EXPECT_EQ(fast.u8, spng.u8) << what;
          EXPECT_EQ(fast.u16, spng.u16) << what;
          EXPECT_EQ(fast.mask, spng.mask) << what;
          EXPECT_EQ(fast.mask.empty(), !mask) << what;
          if (bits == 8) {
            EXPECT_EQ(fast.u8, p.rows) << what;
          } else {
            ASSERT_EQ(fast.u16.size() * 2, p.rows.size()) << what;
            for (size_t i = 0; i < fast.u16.size(); ++i) {
              ASSERT_EQ(fast.u16[i], p.rows[2 * i] << 8 | p.rows[2 * i + 1])
                  << what;
            }
          }
          ++decoded;
        }
      }
    }
  }
  EXPECT_EQ(decoded, 64);
}

TEST(ImageReadTest, SimplePngFastPathLeavesEveryOtherFileToLibspng) {
  std::mt19937 rng(12);
  const HandPng base = Random(9, 6, 1, 8, rng);
  std::string stream;
  const std::string good = Build(base, &stream);
  ASSERT_TRUE(Fast(good).ok);
  struct Case {
    std::string what, png;
  };
  std::vector<Case> cases;
  {
    std::string png = good;
    png[png.find("IDAT") + 6] ^= 1;  // a data byte: the CRC no longer fits
    cases.push_back({"bad CRC", png});
  }
  {
    HandPng p = base;
    p.after_iend = "x";
    cases.push_back({"data after IEND", Build(p)});
  }
  {
    HandPng p = base;
    p.before_idat = Chunk("tEXt", std::string("Comment\0hi", 10));
    cases.push_back({"a tEXt chunk", Build(p)});
  }
  {
    HandPng p = base;
    p.before_idat = Chunk("tRNS", std::string("\0\1", 2));
    cases.push_back({"tRNS", Build(p)});
  }
  {
    HandPng p = base;
    p.filters = {0, 5};
    std::string s;
    cases.push_back({"filter 5", Build(p, &s)});
  }
  {
    // A 4 KiB window declared (CMF 0x48, FLG 0x0d): zlib's to judge.
    std::string s = stream;
    s[0] = char(0x48);
    s[1] = char(0x0d);
    cases.push_back({"small window", Build(base, &s)});
  }
  {
    std::string s = stream + "zz";
    cases.push_back({"bytes after the zlib stream", Build(base, &s)});
  }
  {
    std::string s = stream.substr(0, stream.size() - 5);
    cases.push_back({"truncated stream", Build(base, &s)});
  }
  {
    std::string png = good;
    png.erase(png.size() - 12);
    cases.push_back({"no IEND", png});
  }
  {
    std::string png = good;
    png[8 + 8 + 12] = 1;  // interlaced (IHDR's CRC now wrong too)
    cases.push_back({"interlaced", png});
  }
  for (const Case& c : cases) {
    EXPECT_FALSE(Fast(c.png).ok) << c.what;
    // ReadImageFile then answers as libspng does.
    TempDir dir;
    WriteBytes(dir.File("c.png"), c.png);
    Image image;
    const Decoded spng = Spng(c.png);
    const Status s = ReadImageFile(dir.File("c.png"), {}, &image);
    EXPECT_EQ(s.ok(), spng.ok) << c.what << ": " << s.message();
    if (s.ok() && spng.ok) {
      EXPECT_EQ(image.u8, spng.u8) << c.what;
    }
  }
}

TEST(ImageReadTest, BinaryPgmPpmDecodeAsOpenImageIODoes) {
  TempDir dir;
  std::mt19937 rng(3);
  int count = 0;
  for (const char* magic : {"P5", "P6"}) {
    for (int maxval : {1, 100, 255, 256, 1000, 65535}) {
      const int w = 5, h = 3, c = magic[1] == '5' ? 1 : 3;
      std::string file = std::string(magic) + "\n# a comment\n" +
                         std::to_string(w) + " " + std::to_string(h) +
                         " #another\n" + std::to_string(maxval) + "\n";
      std::uniform_int_distribution<int> v(0, maxval > 255 ? 65535 : 255);
      for (int i = 0; i < w * h * c; ++i) {
        const int x = v(rng);  // samples above maxval clamp to it
        if (maxval > 255) file += char(x >> 8);
        file += char(x & 0xff);
      }
      std::string name = std::to_string(count++);
      name += ".pnm";
      const std::string path = dir.File(name);
      WriteBytes(path, file);
      if (maxval < 32768) {
        ExpectSameAsOiio(
            path, std::string(magic) + " maxval " + std::to_string(maxval));
      } else {
        // OpenImageIO 2.4 scales v * 65535 / maxval in int, which overflows
        // above 32767: such a file reads as its values here.
        Image image;
        ASSERT_TRUE(ReadImageFile(path, {}, &image).ok());
        const size_t header = file.size() - 2 * image.sample_count();
        for (size_t i = 0; i < image.sample_count(); ++i) {
          const unsigned x = unsigned(uint8_t(file[header + 2 * i])) << 8 |
                             uint8_t(file[header + 2 * i + 1]);
          EXPECT_EQ(image.u16[i],
                    std::min(x, unsigned(maxval)) * 65535u / unsigned(maxval));
        }
      }
    }
  }
  // Truncated pixel data: one line, no crash.
  WriteBytes(dir.File("t.pgm"), "P5 4 4 255\n" + std::string(10, 'x'));
  Image image;
  const Status s = ReadImageFile(dir.File("t.pgm"), {}, &image);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("truncated"), std::string::npos) << s.message();
}

TEST(ImageReadTest, ModuleFormatsDecodeAsOpenImageIODoes) {
  TempDir dir;
  const std::vector<double> v = {0.0, 0.25, 0.5, 1.0, 0.125, 0.75};
  testing::WriteTestImage(dir.File("a.tif"), 3, 2, 1, v, "uint16");
  testing::WriteTestImage(dir.File("b.exr"), 3, 2, 1, v, "half");
  testing::WriteTestImage(dir.File("c.tif"), 1, 2, 3, v, "float");
  testing::WriteTestImage(dir.File("d.jpg"), 3, 2, 1, v, "uint8");
  for (const char* f : {"a.tif", "b.exr", "c.tif", "d.jpg"}) {
    ExpectSameAsOiio(dir.File(f), f);
  }
}

// Every GIF decodes to RGBA; an opaque one is opaque everywhere (its
// reader names alpha channel 4 of 4, which once read past the pixels and
// made a mask depend on the file read before).
TEST(ImageReadTest, OpaqueGifIsOpaqueWhateverWasReadBefore) {
  TempDir dir;
  testing::WriteTestImage(dir.File("a.gif"), 4, 3, 3,
                          std::vector<double>(36, 0.5), "uint8");
  testing::WriteTestImage(dir.File("t.png"), 4, 3, 2,
                          std::vector<double>(24, 0.0), "uint8");
  for (int round = 0; round < 2; ++round) {
    Image transparent, gif;
    ASSERT_TRUE(ReadImageFile(dir.File("t.png"), {}, &transparent).ok());
    const Status s = ReadImageFile(dir.File("a.gif"), {}, &gif);
    ASSERT_TRUE(s.ok()) << s.message();
    ASSERT_EQ(gif.channels, 4);
    ASSERT_EQ(gif.alpha_channel, 3);
    for (size_t i = 0; i < gif.pixel_count(); ++i) {
      EXPECT_EQ(gif.Value(i * 4 + 3), 1.0) << i;
    }
  }
}

std::string GifWithScreen(int width, int height) {
  std::string g = "GIF89a";
  g += char(width & 0xff);
  g += char(width >> 8);
  g += char(height & 0xff);
  g += char(height >> 8);
  g += std::string("\x80\x00\x00", 3);  // a 2-colour global table
  g += std::string("\x00\x00\x00\xff\xff\xff", 6);
  g += std::string(",\x00\x00\x00\x00", 5);  // an image at 0, 0
  g += char(width & 0xff);
  g += char(width >> 8);
  g += char(height & 0xff);
  g += char(height >> 8);
  g += std::string("\x00\x02\x02\x4c\x01\x00;", 7);  // one pixel of data
  return g;
}

TEST(ImageReadTest, HostileHeadersAreRefusedBeforeDecoding) {
  TempDir dir;
  auto expect_refused = [](const std::string& path, const std::string& needle,
                           const ImageReadLimits& limits = {}) {
    Image image;
    const Status s = ReadImageFile(path, limits, &image);
    EXPECT_FALSE(s.ok()) << path;
    EXPECT_EQ(s.code(), StatusCode::kInvalidInput);
    EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
    EXPECT_NE(s.message().find(needle), std::string::npos) << s.message();
    EXPECT_TRUE(image.u8.empty() && image.u16.empty() && image.f32.empty());
  };
  // A 69-byte-like PNG that declares 16384 x 16384: far more than the file
  // can hold, refused before a sample is allocated.
  WriteBytes(dir.File("big.png"), testing::PngHeader(16384, 16384));
  ImageReadLimits wide;
  wide.max_pixels = int64_t{1} << 30;
  expect_refused(dir.File("big.png"), "truncated or corrupt", wide);
  // The crafted GIF: 65535 x 65535 declared in a file of a few bytes.
  WriteBytes(dir.File("huge.gif"), GifWithScreen(65535, 65535));
  ImageReadLimits any;
  any.max_pixels = int64_t{1} << 40;
  any.max_dimension = 1 << 20;
  expect_refused(dir.File("huge.gif"), "truncated or corrupt", any);
  expect_refused(dir.File("huge.gif"), "exceeds the limit");
  // Special files, refused before anything blocks.
  ASSERT_EQ(::mkfifo(dir.File("fifo.png").c_str(), 0644), 0);
  expect_refused(dir.File("fifo.png"), "not a regular file");
  expect_refused("/dev/zero", "not a regular file");
  expect_refused(dir.path().string(), "folder");
}

TEST(ImageReadTest, MemoryBudgetRefusesWithAHint) {
  TempDir dir;
  testing::WriteTestImage(dir.File("m.png"), 512, 512, 3,
                          std::vector<double>(512 * 512 * 3, 0.5), "uint8");
  ImageReadLimits limits;
  limits.max_bytes = 512 * 512 * 3 - 1;
  Image image;
  Status s = ReadImageFile(dir.File("m.png"), limits, &image);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("memory budget"), std::string::npos);
  EXPECT_NE(s.message().find("--max-memory"), std::string::npos);
  // The caller's working memory counts too.
  limits.max_bytes = 512 * 512 * 3 + 512 * 512 * 8;
  EXPECT_TRUE(ReadImageFile(dir.File("m.png"), limits, &image).ok());
  limits.extra_bytes_per_color_pixel = 9;
  EXPECT_FALSE(ReadImageFile(dir.File("m.png"), limits, &image).ok());
  // The process-wide budget (--max-memory).
  SetMemoryBudget(512 * 512);
  EXPECT_FALSE(ReadImageFile(dir.File("m.png"), {}, &image).ok());
  SetMemoryBudget(0);  // back to RELIEF_MAX_MEMORY or the default
  EXPECT_TRUE(ReadImageFile(dir.File("m.png"), {}, &image).ok());
}

TEST(ImageReadTest, ParseMemorySize) {
  EXPECT_EQ(*ParseMemorySize("512M"), int64_t{512} << 20);
  EXPECT_EQ(*ParseMemorySize("4G"), int64_t{4} << 30);
  EXPECT_EQ(*ParseMemorySize("1.5GiB"), int64_t{3} << 29);
  EXPECT_EQ(*ParseMemorySize("100000"), 100000);
  EXPECT_EQ(*ParseMemorySize("2 kb"), 2048);
  for (const char* bad : {"", "G", "-1G", "0", "1X", "1e9", "nan"}) {
    EXPECT_FALSE(ParseMemorySize(bad).ok()) << bad;
  }
  EXPECT_EQ(FormatBytes(int64_t{3} << 29), "1.5 GiB");
  EXPECT_EQ(FormatBytes(12), "12 bytes");
}

// A small EXR whose first chunk claims 2 GB of data: OpenEXR would allocate
// it; the chunk table is checked against the file first.
TEST(ImageReadTest, ExrChunkPastTheEndIsRefused) {
  TempDir dir;
  const std::string path = dir.File("c.exr");
  testing::WriteTestImage(path, 2, 4, 1, std::vector<double>(8, 0.5), "half");
  std::string bytes = ReadBytes(path);
  // The header ends with an empty attribute name; the offset table follows.
  // Find the first chunk from the first offset.
  size_t at = 8;
  while (bytes[at] != '\0') {
    at = bytes.find('\0', at) + 1;  // name
    at = bytes.find('\0', at) + 1;  // type
    int32_t size;
    std::memcpy(&size, &bytes[at], 4);
    at += 4 + size_t(size);
  }
  ++at;
  uint64_t first;
  std::memcpy(&first, &bytes[at], 8);
  ASSERT_LT(first + 8, bytes.size());
  const int32_t huge = std::numeric_limits<int32_t>::max();
  std::memcpy(&bytes[first + 4], &huge, 4);  // after the chunk's y
  WriteBytes(dir.File("bad.exr"), bytes);
  Image image;
  const Status s = ReadImageFile(dir.File("bad.exr"), {}, &image);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("past the end"), std::string::npos) << s.message();
  EXPECT_TRUE(ReadImageFile(path, {}, &image).ok());  // the original reads
}

// A JPEG's Photoshop APP13 segment: IPTC records whose lengths run past
// their block (or a block past its segment) are refused before the image
// library reads them (its IPTC reader trusts them); well-formed ones read.
TEST(ImageReadTest, JpegIptcPastItsSegmentIsRefused) {
  TempDir dir;
  const std::string path = dir.File("d.jpg");
  testing::WriteTestImage(path, 3, 2, 1, {0.0, 0.25, 0.5, 1.0, 0.125, 0.75},
                          "uint8");
  const std::string jpeg = ReadBytes(path);
  ASSERT_EQ(jpeg.substr(0, 2), "\xff\xd8");
  // An APP13 segment after the start of image: one IPTC record of `text`
  // claiming `claimed` bytes, in a resource of `resource` bytes.
  auto with_iptc = [&](size_t claimed, size_t resource) {
    const std::string text = "caption";
    std::string rec = "\x1c\x02\x78";
    rec += char(claimed >> 8);
    rec += char(claimed & 0xff);
    rec += text;
    std::string p = std::string("Photoshop 3.0") + '\0' + "8BIM\x04\x04";
    p += std::string(2, '\0');  // empty name
    for (int b = 3; b >= 0; --b) p += char((resource >> (8 * b)) & 0xff);
    p += rec;
    if (rec.size() % 2) p += '\0';
    const size_t len = p.size() + 2;
    std::string seg = "\xff\xed";
    seg += char(len >> 8);
    seg += char(len & 0xff);
    return jpeg.substr(0, 2) + seg + p + jpeg.substr(2);
  };
  Image image;
  WriteBytes(dir.File("ok.jpg"), with_iptc(7, 12));
  EXPECT_TRUE(ReadImageFile(dir.File("ok.jpg"), {}, &image).ok());
  WriteBytes(dir.File("record.jpg"), with_iptc(3000, 12));
  Status s = ReadImageFile(dir.File("record.jpg"), {}, &image);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("IPTC record"), std::string::npos) << s.message();
  WriteBytes(dir.File("block.jpg"), with_iptc(7, 4000));
  s = ReadImageFile(dir.File("block.jpg"), {}, &image);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("runs past its segment"), std::string::npos)
      << s.message();
  // Bytes that are no marker right after the start of image: the decoder
  // skips them, and the check still sees the segment.
  std::string junk = with_iptc(7, 4000);
  junk.insert(2, std::string("\xbf\xe0\x00\x10", 4));
  WriteBytes(dir.File("junk.jpg"), junk);
  s = ReadImageFile(dir.File("junk.jpg"), {}, &image);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("runs past its segment"), std::string::npos)
      << s.message();
}

// A TIFF whose RowsPerStrip is far beyond its rows is refused before the
// image library allocates a strip of that many rows; the same file with
// RowsPerStrip = its rows, or the format's "one strip" default, reads.
TEST(ImageReadTest, TiffStripFarBeyondTheImageIsRefused) {
  TempDir dir;
  // A 5 x 3 float gray TIFF, uncompressed, one strip of 60 bytes of 0.5.
  auto tiff = [](uint32_t rps) {
    std::string b = "II*";
    b += '\0';
    auto u16 = [&b](uint32_t v) {
      b += char(v & 0xff);
      b += char(v >> 8);
    };
    auto u32 = [&](uint32_t v) {
      u16(v & 0xffff);
      u16(v >> 16);
    };
    u32(8);
    const uint32_t tags[][3] = {
        {256, 3, 5}, {257, 3, 3}, {258, 3, 32},  {259, 3, 1},  {262, 3, 1},
        {273, 4, 0}, {277, 3, 1}, {278, 4, rps}, {279, 4, 60}, {339, 3, 3}};
    const uint32_t n = sizeof(tags) / sizeof(tags[0]);
    const uint32_t data = 8 + 2 + 12 * n + 4;
    u16(n);
    for (const auto& t : tags) {
      u16(t[0]);
      u16(t[1]);
      u32(1);
      const uint32_t v = t[0] == 273 ? data : t[2];
      if (t[1] == 3) {
        u16(v);
        u16(0);
      } else {
        u32(v);
      }
    }
    u32(0);  // no next IFD
    const float half = 0.5f;
    for (int i = 0; i < 15; ++i) {
      b.append(reinterpret_cast<const char*>(&half), 4);
    }
    return b;
  };
  Image image;
  WriteBytes(dir.File("big.tif"), tiff(134217760));
  const Status s = ReadImageFile(dir.File("big.tif"), {}, &image);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("RowsPerStrip 134217760"), std::string::npos)
      << s.message();
  for (uint32_t rps : {3u, 0xffffffffu}) {
    WriteBytes(dir.File("ok.tif"), tiff(rps));
    const Status ok = ReadImageFile(dir.File("ok.tif"), {}, &image);
    EXPECT_TRUE(ok.ok()) << rps << ": " << ok.message();
  }
}

// A DPX header's size is checked before OpenImageIO opens the file (its
// reader allocates from the header on open); a real DPX file reads.
TEST(ImageReadTest, DpxSizeIsCheckedBeforeOpening) {
  TempDir dir;
  const std::string path = dir.File("a.dpx");
  testing::WriteTestImage(path, 3, 2, 1, {0.0, 0.25, 0.5, 1.0, 0.125, 0.75},
                          "uint16");
  Image image;
  const Status ok = ReadImageFile(path, {}, &image);
  ASSERT_TRUE(ok.ok()) << ok.message();
  EXPECT_EQ(image.width, 3);
  std::string bytes = ReadBytes(path);
  ASSERT_GE(bytes.size(), 780u);
  const bool be = bytes.substr(0, 4) == "SDPX";
  // 60,000 pixels per line and 60,000 lines, in a file of a few KB.
  for (size_t at : {size_t{772}, size_t{776}}) {
    const uint32_t v = 60000;
    for (int i = 0; i < 4; ++i) {
      bytes[at + i] =
          char(be ? (v >> (24 - 8 * i)) & 0xff : (v >> (8 * i)) & 0xff);
    }
  }
  WriteBytes(dir.File("wide.dpx"), bytes);
  const Status s = ReadImageFile(dir.File("wide.dpx"), {}, &image);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("declared size 60000x60000"), std::string::npos)
      << s.message();

  // 2.2 GB of user data declared by a file of a few KB.
  bytes = ReadBytes(path);
  for (int i = 0; i < 4; ++i) bytes[32 + i] = char(0x82);
  WriteBytes(dir.File("user.dpx"), bytes);
  const Status u = ReadImageFile(dir.File("user.dpx"), {}, &image);
  ASSERT_FALSE(u.ok());
  EXPECT_NE(u.message().find("2189591170 bytes of user data"),
            std::string::npos)
      << u.message();
}

// ---------------------------------------------------------------------------
// Writing.

TEST(QuantizeTest, MatchesLroundEverywhere) {
  std::vector<float> v = {-1.0f,
                          -0.0f,
                          0.0f,
                          1.0f,
                          2.0f,
                          std::nanf(""),
                          std::numeric_limits<float>::infinity(),
                          -std::numeric_limits<float>::infinity()};
  // Around every half-way point and at random.
  for (int k = 0; k < 256; ++k) {
    const float half = (k + 0.5f) / 255.0f;
    v.push_back(half);
    v.push_back(std::nextafter(half, 0.0f));
    v.push_back(std::nextafter(half, 1.0f));
  }
  for (int k = 0; k < 65536; k += 97) {
    const float half = (k + 0.5f) / 65535.0f;
    v.push_back(half);
    v.push_back(std::nextafter(half, 0.0f));
    v.push_back(std::nextafter(half, 1.0f));
  }
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int i = 0; i < 100000; ++i) v.push_back(u(rng));
  std::vector<uint8_t> b(v.size());
  std::vector<uint16_t> w(v.size());
  internal::QuantizeTo8(v.data(), v.size(), b.data());
  internal::QuantizeTo16(v.data(), v.size(), w.data());
  for (size_t i = 0; i < v.size(); ++i) {
    const float c = std::isnan(v[i]) ? 0.0f : std::clamp(v[i], 0.0f, 1.0f);
    ASSERT_EQ(b[i], std::lround(255.0 * c)) << v[i];
    ASSERT_EQ(w[i], std::lround(65535.0 * c)) << v[i];
  }
}

TEST(ImageWriteTest, PngEveryLevelSamePixelsReadableByOpenImageIO) {
  TempDir dir;
  const int w = 37, h = 11;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-0.1f, 1.1f);
  for (int channels = 1; channels <= 4; ++channels) {
    std::vector<float> pixels(size_t(w) * h * channels);
    for (float& p : pixels) p = u(rng);
    pixels[0] = std::nanf("");
    for (SampleFormat format :
         {SampleFormat::kUInt8, SampleFormat::kUInt16, SampleFormat::kFloat}) {
      const double scale = format == SampleFormat::kUInt8 ? 255 : 65535;
      for (int level = kMinPngLevel; level <= kMaxPngLevel; ++level) {
        const std::string path = dir.File("w.png");
        ImageWriteOptions options;
        options.png_level = level;
        options.durability = Durability::kNoSync;  // (fast)
        ImageWriteResult result;
        const Status s = WriteImageFile(path, w, h, channels, pixels.data(),
                                        format, options, &result);
        ASSERT_TRUE(s.ok()) << s.message();
        EXPECT_EQ(result.bytes, int64_t(ReadBytes(path).size()));
        const Reference r = ReadWithOiio(path);
        ASSERT_EQ(r.channels, channels);
        for (size_t i = 0; i < pixels.size(); ++i) {
          const float p =
              std::isnan(pixels[i]) ? 0.0f : std::clamp(pixels[i], 0.0f, 1.0f);
          ASSERT_EQ(r.values[i], std::lround(scale * p) / scale)
              << "level " << level << " sample " << i;
        }
        Image back;
        ASSERT_TRUE(ReadImageFile(path, {}, &back).ok());
        EXPECT_EQ(back.format, format == SampleFormat::kUInt8
                                   ? SampleFormat::kUInt8
                                   : SampleFormat::kUInt16);
        EXPECT_TRUE(back.object_mask.empty());
      }
    }
  }
  // No partial or temporary file is left.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

// Buffers kept from image to image (relief stimuli keeps one set per
// worker) write the bytes fresh ones write, whatever the images before
// them were: sizes, channels, bit depths, levels, masks.
TEST(ImageWriteTest, ReusedBuffersWriteTheSameFiles) {
  TempDir dir;
  struct Case {
    int w, h, channels, level;
    SampleFormat format;
    bool mask;
  };
  const Case cases[] = {{96, 40, 1, 1, SampleFormat::kUInt8, true},
                        {33, 17, 1, 1, SampleFormat::kUInt8, false},
                        {96, 40, 3, 6, SampleFormat::kUInt16, false},
                        {120, 64, 1, 1, SampleFormat::kUInt16, true},
                        {33, 17, 2, 0, SampleFormat::kUInt8, false},
                        {96, 40, 1, 1, SampleFormat::kUInt8, true}};
  ImageWriteBuffers buffers;
  int k = 0;
  for (const Case& c : cases) {
    std::vector<float> pixels(size_t(c.w) * c.h * c.channels);
    for (size_t i = 0; i < pixels.size(); ++i) {
      pixels[i] = float(0.5 + 0.45 * std::sin(double(i) * 0.37 + k));
    }
    std::vector<uint8_t> mask(size_t(c.w) * c.h, 1);
    for (size_t i = 0; i < mask.size(); i += 7) mask[i] = 0;
    ImageWriteOptions fresh;
    fresh.png_level = c.level;
    fresh.durability = Durability::kNoSync;
    if (c.mask) fresh.object_mask = &mask;
    ImageWriteOptions reused = fresh;
    reused.buffers = &buffers;
    const std::string a = dir.File("fresh" + std::to_string(k) + ".png");
    const std::string b = dir.File("reused" + std::to_string(k) + ".png");
    ASSERT_TRUE(
        WriteImageFile(a, c.w, c.h, c.channels, pixels.data(), c.format, fresh)
            .ok());
    ASSERT_TRUE(
        WriteImageFile(b, c.w, c.h, c.channels, pixels.data(), c.format, reused)
            .ok());
    EXPECT_EQ(ReadBytes(a), ReadBytes(b)) << "case " << k;
    ++k;
  }
}

TEST(ImageWriteTest, HigherLevelsMakeSmallerFiles) {
  TempDir dir;
  const int w = 256, h = 64;
  std::vector<float> pixels(size_t(w) * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      pixels[size_t(y) * w + x] =
          float(0.5 + 0.3 * std::sin(x * 0.05) * std::cos(y * 0.11) +
                0.02 * ((x * 7 + y * 13) % 5));
    }
  }
  std::vector<int64_t> size(kMaxPngLevel + 1);
  for (int level = kMinPngLevel; level <= kMaxPngLevel; ++level) {
    ImageWriteOptions options;
    options.png_level = level;
    options.durability = Durability::kNoSync;
    ImageWriteResult result;
    ASSERT_TRUE(WriteImageFile(dir.File("s.png"), w, h, 1, pixels.data(),
                               SampleFormat::kUInt8, options, &result)
                    .ok());
    size[size_t(level)] = result.bytes;
  }
  EXPECT_GT(size[0], int64_t(w) * h);  // stored
  EXPECT_LT(size[1], size[0] / 2);
  EXPECT_LT(size[kMaxPngLevel], size[1]);
}

TEST(ImageWriteTest, ObjectMaskTravelsInThePng) {
  TempDir dir;
  const int w = 19, h = 5;
  std::vector<float> pixels(size_t(w) * h, 0.5f);
  std::vector<uint8_t> mask(size_t(w) * h, 1);
  for (size_t i = 0; i < mask.size(); i += 3) mask[i] = 0;
  ImageWriteOptions options;
  options.object_mask = &mask;
  ASSERT_TRUE(WriteImageFile(dir.File("m.png"), w, h, 1, pixels.data(),
                             SampleFormat::kUInt8, options)
                  .ok());
  Image back;
  ASSERT_TRUE(ReadImageFile(dir.File("m.png"), {}, &back).ok());
  EXPECT_EQ(back.object_mask, mask);
  EXPECT_EQ(back.channels, 1);  // no alpha: other tools see the pixels only
  ExpectSameAsOiio(dir.File("m.png"), "masked");
  // A mask that is all object is not stored.
  std::fill(mask.begin(), mask.end(), 1);
  ASSERT_TRUE(WriteImageFile(dir.File("all.png"), w, h, 1, pixels.data(),
                             SampleFormat::kUInt8, options)
                  .ok());
  ASSERT_TRUE(ReadImageFile(dir.File("all.png"), {}, &back).ok());
  EXPECT_TRUE(back.object_mask.empty());
}

TEST(ImageWriteTest, PgmPpmAndModuleFormatsRoundTrip) {
  TempDir dir;
  const std::vector<float> gray = {0.0f, 0.2f, 0.5f, 1.0f};
  const std::vector<float> rgb = {0.0f, 0.1f, 0.2f, 0.3f, 0.4f, 0.5f,
                                  0.6f, 0.7f, 0.8f, 0.9f, 1.0f, 0.25f};
  struct Case {
    std::string file;
    int channels;
    SampleFormat format;
    SampleFormat stored;
  };
  for (const Case& c :
       {Case{"a.pgm", 1, SampleFormat::kUInt8, SampleFormat::kUInt8},
        Case{"b.pgm", 1, SampleFormat::kUInt16, SampleFormat::kUInt16},
        Case{"c.ppm", 3, SampleFormat::kFloat, SampleFormat::kUInt16},
        Case{"d.tif", 1, SampleFormat::kFloat, SampleFormat::kFloat},
        Case{"e.exr", 3, SampleFormat::kUInt8, SampleFormat::kFloat},
        Case{"f.tif", 1, SampleFormat::kUInt16, SampleFormat::kUInt16},
        // No signature: verified under its temporary name by its writer's
        // reader.
        Case{"g.tga", 1, SampleFormat::kUInt8, SampleFormat::kUInt8}}) {
    const std::vector<float>& v = c.channels == 1 ? gray : rgb;
    std::string error;
    ASSERT_TRUE(WriteImage(dir.File(c.file), 2, 2, c.channels, v.data(),
                           c.format, &error))
        << error;
    Image back;
    const Status s = ReadImageFile(dir.File(c.file), {}, &back);
    ASSERT_TRUE(s.ok()) << s.message();
    EXPECT_EQ(back.format, c.stored) << c.file;
    EXPECT_EQ(back.channels, c.channels) << c.file;
    const double tol = c.stored == SampleFormat::kUInt8    ? 0.5 / 255
                       : c.stored == SampleFormat::kUInt16 ? 0.5 / 65535
                       : c.file == "e.exr"                 ? 1e-3
                                                           : 0;
    for (size_t i = 0; i < v.size(); ++i) {
      EXPECT_NEAR(back.Value(i), v[i], tol) << c.file << " " << i;
    }
    // (16-bit PGM/PPM: OpenImageIO 2.4 misreads values above 32767.)
    if (c.file[2] != 'p' || c.stored == SampleFormat::kUInt8) {
      ExpectSameAsOiio(dir.File(c.file), c.file);
    }
  }
  std::string error;
  EXPECT_FALSE(WriteImage(dir.File("x.unknownext"), 2, 2, 1, gray.data(),
                          SampleFormat::kUInt8, &error));
  EXPECT_FALSE(WriteImage(dir.File("no/such/x.png"), 2, 2, 1, gray.data(),
                          SampleFormat::kUInt8, &error));
  EXPECT_NE(error.find("does not exist"), std::string::npos) << error;
  // A FIFO (or a device such as /dev/null) is never replaced by the file.
  ASSERT_EQ(::mkfifo(dir.File("fifo.png").c_str(), 0644), 0);
  EXPECT_FALSE(WriteImage(dir.File("fifo.png"), 2, 2, 1, gray.data(),
                          SampleFormat::kUInt8, &error));
  EXPECT_NE(error.find("not a regular file"), std::string::npos) << error;
  struct stat st {};
  ASSERT_EQ(::stat(dir.File("fifo.png").c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
}

// A full device: every failure is an I/O error naming the file, and nothing
// is left under the final name or as a temporary.
TEST(ImageWriteTest, FailedWriteLeavesNothing) {
  TempDir dir;
  std::vector<float> pixels(64 * 64, 0.5f);
  const std::string path = dir.File("o.png");
  ImageWriteOptions options;
  options.temporary_path = "/dev/full";
  const Status s = WriteImageFile(path, 64, 64, 1, pixels.data(),
                                  SampleFormat::kUInt8, options);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kIoError);
  EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_TRUE(std::filesystem::exists("/dev/full"));  // not removed
}

TEST(ImageModuleTest, SearchOrder) {
  const char* saved = std::getenv("RELIEF_IMAGE_MODULE");
  ::setenv("RELIEF_IMAGE_MODULE", "/some/where/m.so", 1);
  EXPECT_EQ(internal::ImageModuleCandidates(),
            std::vector<std::string>{"/some/where/m.so"});
  ::unsetenv("RELIEF_IMAGE_MODULE");
  const std::vector<std::string> c = internal::ImageModuleCandidates();
  ASSERT_GE(c.size(), 3u);
  // This test runs in the build tree: the tree's module comes first.
  EXPECT_EQ(c[0].rfind(RELIEF_BINARY_DIR, 0), 0u) << c[0];
  EXPECT_NE(c[1].find("/relief/relief_image_oiio.so"), std::string::npos);
  if (saved) ::setenv("RELIEF_IMAGE_MODULE", saved, 1);
  std::string error;
  const internal::ImageModule* module = internal::LoadImageModule(&error);
  ASSERT_NE(module, nullptr) << error;
  EXPECT_EQ(module->path, c[0]);
}

}  // namespace
}  // namespace relief::stimuli
