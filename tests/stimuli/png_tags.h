// For tests: a PNG file's colour tags read from its chunk bytes (not through
// the library that wrote them), and the luminance a stored value stands for
// under those tags: the gAMA power, the sRGB decoding (IEC 61966-2-1), or an
// ICC profile's tone curve (a curv table, interpolated linearly).
#ifndef RELIEF_TESTS_STIMULI_PNG_TAGS_H_
#define RELIEF_TESTS_STIMULI_PNG_TAGS_H_

#include <gtest/gtest.h>
#include <libdeflate.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

namespace relief::testing {

inline uint32_t Be32(const std::string& s, size_t at) {
  return uint32_t(uint8_t(s[at])) << 24 | uint32_t(uint8_t(s[at + 1])) << 16 |
         uint32_t(uint8_t(s[at + 2])) << 8 | uint32_t(uint8_t(s[at + 3]));
}
inline uint16_t Be16(const std::string& s, size_t at) {
  return uint16_t(uint8_t(s[at]) << 8 | uint8_t(s[at + 1]));
}

struct PngTags {
  std::vector<std::string> chunks;  // types in file order
  std::optional<uint32_t> gama;     // gAMA x 100000
  std::optional<int> srgb_intent;
  std::optional<std::array<uint32_t, 8>> chrm;
  std::string icc_name;
  std::string icc;  // the decompressed profile
  int bit_depth = 0;
  bool crc_ok = true;
};

// The chunks of the PNG file `path` (ADD_FAILURE for a malformed one).
inline PngTags ReadPngTags(const std::string& path) {
  PngTags tags;
  std::ifstream in(path, std::ios::binary);
  const std::string b((std::istreambuf_iterator<char>(in)),
                      std::istreambuf_iterator<char>());
  if (b.size() < 8 || b.compare(1, 3, "PNG") != 0) {
    ADD_FAILURE() << path << ": not a PNG";
    return tags;
  }
  for (size_t i = 8; i + 12 <= b.size();) {
    const uint32_t n = Be32(b, i);
    const std::string type = b.substr(i + 4, 4);
    const std::string data = b.substr(i + 8, n);
    const uint32_t crc = Be32(b, i + 8 + n);
    tags.crc_ok &= libdeflate_crc32(0, b.data() + i + 4, n + 4) == crc;
    tags.chunks.push_back(type);
    if (type == "IHDR") tags.bit_depth = uint8_t(data[8]);
    if (type == "gAMA") tags.gama = Be32(data, 0);
    if (type == "sRGB") tags.srgb_intent = uint8_t(data[0]);
    if (type == "cHRM") {
      std::array<uint32_t, 8> c{};
      for (size_t k = 0; k < 8; ++k) c[k] = Be32(data, 4 * k);
      tags.chrm = c;
    }
    if (type == "iCCP") {
      const size_t end = data.find('\0');
      tags.icc_name = data.substr(0, end);
      EXPECT_EQ(data[end + 1], '\0') << "compression method";
      std::string profile(1 << 20, '\0');
      size_t size = 0;
      libdeflate_decompressor* d = libdeflate_alloc_decompressor();
      const libdeflate_result r = libdeflate_zlib_decompress(
          d, data.data() + end + 2, data.size() - end - 2, profile.data(),
          profile.size(), &size);
      libdeflate_free_decompressor(d);
      EXPECT_EQ(r, LIBDEFLATE_SUCCESS) << path << ": iCCP does not inflate";
      profile.resize(size);
      tags.icc = profile;
    }
    i += 12 + n;
  }
  return tags;
}

// An ICC profile's header fields and its gray (kTRC) or red, green and blue
// (rTRC, gTRC, bTRC) tone curves.
struct IccProfile {
  uint32_t size = 0;
  uint32_t version = 0;
  std::string device_class, color_space, pcs, signature;
  std::vector<std::string> tags;
  std::vector<uint16_t> curve;  // kTRC, or rTRC when gTRC and bTRC equal it
  bool rgb_curves_equal = true;
  std::string description;
};

inline std::vector<uint16_t> CurveAt(const std::string& p, size_t at) {
  std::vector<uint16_t> c;
  if (p.compare(at, 4, "curv") != 0) {
    ADD_FAILURE() << "not a curv tag";
    return c;
  }
  const uint32_t n = Be32(p, at + 8);
  for (uint32_t k = 0; k < n; ++k) c.push_back(Be16(p, at + 12 + 2 * k));
  return c;
}

inline IccProfile ParseIcc(const std::string& p) {
  IccProfile icc;
  if (p.size() < 132) {
    ADD_FAILURE() << "ICC profile of " << p.size() << " bytes";
    return icc;
  }
  icc.size = Be32(p, 0);
  icc.version = Be32(p, 8);
  icc.device_class = p.substr(12, 4);
  icc.color_space = p.substr(16, 4);
  icc.pcs = p.substr(20, 4);
  icc.signature = p.substr(36, 4);
  const uint32_t count = Be32(p, 128);
  std::vector<uint16_t> r, g, b;
  for (uint32_t k = 0; k < count; ++k) {
    const size_t e = 132 + 12 * size_t(k);
    const std::string sig = p.substr(e, 4);
    const uint32_t offset = Be32(p, e + 4);
    const uint32_t size = Be32(p, e + 8);
    EXPECT_LE(size_t(offset) + size, p.size()) << sig;
    EXPECT_EQ(offset % 4, 0u) << sig;
    icc.tags.push_back(sig);
    if (sig == "kTRC") icc.curve = CurveAt(p, offset);
    if (sig == "rTRC") r = CurveAt(p, offset);
    if (sig == "gTRC") g = CurveAt(p, offset);
    if (sig == "bTRC") b = CurveAt(p, offset);
    if (sig == "desc") {
      const uint32_t n = Be32(p, offset + 8);
      icc.description = p.substr(offset + 12, n > 0 ? n - 1 : 0);
    }
  }
  if (!r.empty()) {
    icc.curve = r;
    icc.rgb_curves_equal = r == g && r == b;
  }
  return icc;
}

// The relative luminance (white = 1) that stored value `v` in [0, 1] stands
// for under `tags`: the ICC curve if there is one, else sRGB, else gAMA,
// else the value itself (an untagged file read as linear).
inline double DecodeTagged(const PngTags& tags, const IccProfile* icc,
                           double v) {
  if (icc != nullptr && !icc->curve.empty()) {
    const size_t n = icc->curve.size();
    const double x = v * double(n - 1);
    const size_t i = std::min(size_t(x), n - 2);
    const double f = x - double(i);
    return ((1 - f) * icc->curve[i] + f * icc->curve[i + 1]) / 65535.0;
  }
  if (tags.srgb_intent) {
    return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
  }
  if (tags.gama) return std::pow(v, 100000.0 / double(*tags.gama));
  return v;
}

}  // namespace relief::testing

#endif  // RELIEF_TESTS_STIMULI_PNG_TAGS_H_
