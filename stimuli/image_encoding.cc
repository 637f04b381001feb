#include "relief/stimuli/image_encoding.h"

#include <libdeflate.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>

#include "internal/png_codec.h"
#include "relief/base/check.h"
#include "relief/base/file.h"
#include "relief/base/format.h"
#include "relief/base/text.h"

namespace relief::stimuli {

namespace {

constexpr double kMaxLuminance = 100000;  // cd/m², the protocol's bound

// Splits a line of a calibration file into its fields: on commas (CSV),
// else on runs of tabs and spaces.
std::vector<std::string> Fields(std::string_view line) {
  std::vector<std::string> fields;
  if (line.find(',') != std::string_view::npos) {
    for (const std::string& f : Split(line, ',')) {
      fields.emplace_back(Trim(f));
    }
    return fields;
  }
  std::string field;
  for (const char c : line) {
    if (c == ' ' || c == '\t') {
      if (!field.empty()) fields.push_back(field);
      field.clear();
    } else {
      field += c;
    }
  }
  if (!field.empty()) fields.push_back(field);
  return fields;
}

// CheckCalibrationTable, with the index of the pair that breaks a rule
// (table.size() when the rule is about the whole table).
Status CheckTable(const CalibrationTable& table, size_t* bad) {
  *bad = table.size();
  if (table.size() < 2 || table.size() > 256) {
    return Status::InvalidInput("a calibration table has 2 to 256 pairs, not " +
                                std::to_string(table.size()));
  }
  for (size_t i = 0; i < table.size(); ++i) {
    *bad = i;
    const auto& [d, l] = table[i];
    if (d < 0 || d > 255) {
      return Status::InvalidInput("digital value " + std::to_string(d) +
                                  " is outside 0..255");
    }
    if (!(l >= 0 && l <= kMaxLuminance)) {
      return Status::InvalidInput("luminance " + FormatNumber(l) +
                                  " is outside [0, 100000] cd/m2");
    }
    if (i > 0 && d <= table[i - 1].first) {
      return Status::InvalidInput(
          "the digital values must increase strictly (" +
          std::to_string(table[i - 1].first) + " then " + std::to_string(d) +
          ")");
    }
    if (i > 0 && l <= table[i - 1].second) {
      return Status::InvalidInput(
          "the luminances must increase strictly (" +
          FormatNumber(table[i - 1].second) + " then " + FormatNumber(l) +
          " cd/m2 at digital values " + std::to_string(table[i - 1].first) +
          " and " + std::to_string(d) + ")");
    }
  }
  *bad = table.size();
  if (table.front().first != 0 || table.back().first != 255) {
    return Status::InvalidInput(
        "a calibration table must start at digital value 0 and end at 255");
  }
  return Status::Ok();
}

// Big-endian writers for the ICC profile and the PNG chunks.
void Put16(std::string* s, uint32_t v) {
  s->push_back(static_cast<char>((v >> 8) & 0xff));
  s->push_back(static_cast<char>(v & 0xff));
}
void Put32(std::string* s, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) {
    s->push_back(static_cast<char>((v >> shift) & 0xff));
  }
}
// An ICC s15Fixed16Number.
void PutFixed(std::string* s, double v) {
  Put32(s,
        static_cast<uint32_t>(static_cast<int32_t>(std::lround(v * 65536.0))));
}
void Pad4(std::string* s) {
  while (s->size() % 4 != 0) s->push_back('\0');
}

// ICC tag types (ICC.1:2001-04, version 2).
std::string TextDescription(const std::string& text) {
  std::string t = "desc";
  Put32(&t, 0);
  Put32(&t, static_cast<uint32_t>(text.size() + 1));
  t += text;
  t.push_back('\0');
  Put32(&t, 0);        // Unicode language code
  Put32(&t, 0);        // Unicode count
  Put16(&t, 0);        // ScriptCode code
  t.push_back('\0');   // ScriptCode count
  t.append(67, '\0');  // Macintosh description
  return t;
}
std::string Text(const std::string& text) {
  std::string t = "text";
  Put32(&t, 0);
  t += text;
  t.push_back('\0');
  return t;
}
std::string Xyz(double x, double y, double z) {
  std::string t = "XYZ ";
  Put32(&t, 0);
  PutFixed(&t, x);
  PutFixed(&t, y);
  PutFixed(&t, z);
  return t;
}
std::string Curve(const std::vector<uint16_t>& entries) {
  std::string t = "curv";
  Put32(&t, 0);
  Put32(&t, static_cast<uint32_t>(entries.size()));
  for (const uint16_t e : entries) Put16(&t, e);
  return t;
}

// The D50 illuminant of the profile connection space.
constexpr double kD50[3] = {0.9642, 1.0, 0.8249};

std::string Chunk(const char type[4], const std::string& data) {
  std::string out;
  internal::AppendPngChunk(&out, type, data.data(), data.size());
  return out;
}

std::string GamaChunk(double gamma_of_file) {
  std::string data;
  Put32(&data, static_cast<uint32_t>(std::lround(100000.0 * gamma_of_file)));
  return Chunk("gAMA", data);
}

}  // namespace

double SrgbEncode(double t) {
  if (!(t >= 0)) return 0;
  t = std::min(t, 1.0);
  return t <= 0.0031308 ? 12.92 * t : 1.055 * std::pow(t, 1 / 2.4) - 0.055;
}

double SrgbDecode(double v) {
  if (!(v >= 0)) return 0;
  v = std::min(v, 1.0);
  return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

Status CheckCalibrationTable(const CalibrationTable& table) {
  size_t bad = 0;
  const Status s = CheckTable(table, &bad);
  if (s.ok() || bad >= table.size()) return s;
  return Status::InvalidInput("pair " + std::to_string(bad + 1) + ": " +
                              s.message());
}

Result<CalibrationTable> ReadCalibrationTable(const std::string& path) {
  const Result<std::string> text = ReadFile(path, int64_t{1} << 20);
  if (!text.ok()) return text.status();
  CalibrationTable table;
  std::vector<int> lines;  // the line of each pair
  bool first = true;
  const std::vector<std::string> rows = Split(*text, '\n');
  for (size_t n = 0; n < rows.size(); ++n) {
    std::string_view line = Trim(rows[n]);
    if (n == 0 && line.substr(0, 3) == "\xEF\xBB\xBF") {  // a BOM
      line = Trim(line.substr(3));
    }
    if (line.empty() || line.front() == '#') continue;
    const std::string where = path + ":" + std::to_string(n + 1) + ": ";
    const std::vector<std::string> fields = Fields(line);
    // A header: a first line that does not begin with a number.
    const bool header = first && !ParseDouble(fields.empty() ? "" : fields[0]);
    first = false;
    if (header) continue;
    if (fields.size() != 2) {
      return Status::InvalidInput(
          where +
          "expected two numbers, a digital value 0..255 and its "
          "luminance in cd/m2; got '" +
          EscapeOneLine(line) + "'");
    }
    const std::optional<long long> d = ParseInteger(fields[0]);
    if (!d || *d < 0 || *d > 255) {
      return Status::InvalidInput(where + "digital value '" +
                                  EscapeOneLine(fields[0]) +
                                  "' is not a whole number in 0..255");
    }
    const std::optional<double> l = ParseDouble(fields[1]);
    if (!l) {
      return Status::InvalidInput(where + "luminance '" +
                                  EscapeOneLine(fields[1]) +
                                  "' is not a number (cd/m2)");
    }
    table.emplace_back(static_cast<int>(*d), *l);
    lines.push_back(static_cast<int>(n + 1));
    if (table.size() > 256) {
      return Status::InvalidInput(where +
                                  "more than 256 pairs (one per digital "
                                  "value at most)");
    }
  }
  size_t bad = 0;
  const Status checked = CheckTable(table, &bad);
  if (!checked.ok()) {
    // Name the line of the pair that breaks a rule, where there is one.
    const std::string line =
        bad < lines.size() ? ":" + std::to_string(lines[bad]) : "";
    return Status::InvalidInput(path + line + ": " + checked.message());
  }
  return table;
}

ImageEncoding ImageEncoding::Linear() {
  ImageEncoding e;
  e.kind_ = Kind::kLinear;
  return e;
}

ImageEncoding ImageEncoding::Gamma(double gamma) {
  RELIEF_CHECK(gamma >= 0.5 && gamma <= 5.0, "the gamma must be in [0.5, 5]");
  ImageEncoding e;
  e.kind_ = Kind::kGamma;
  e.gamma_ = gamma;
  e.formula_.relief_transfer.kind = 1;
  e.formula_.relief_transfer.gamma = gamma;
  return e;
}

ImageEncoding ImageEncoding::Srgb() {
  ImageEncoding e;
  e.kind_ = Kind::kSrgb;
  return e;
}

ImageEncoding ImageEncoding::Calibration(CalibrationTable table,
                                         std::string source) {
  RELIEF_CHECK(CheckCalibrationTable(table).ok(),
               "an invalid calibration table");
  ImageEncoding e;
  e.kind_ = Kind::kCalibration;
  e.table_ = std::move(table);
  e.source_ = std::move(source);
  // As relief run's DisplayTransfer sets them (app/presentation.cc).
  auto& p = e.formula_.relief_transfer;
  p.kind = 2;
  p.table_n = static_cast<int>(e.table_.size());
  for (size_t i = 0; i < e.table_.size(); ++i) {
    p.table_d[i] = e.table_[i].first;
    p.table_l[i] = e.table_[i].second;
  }
  return e;
}

Result<ImageEncoding> ImageEncoding::Parse(std::string_view spec) {
  const std::string text(spec);
  if (text == "linear") return Linear();
  if (text == "srgb") return Srgb();
  if (text.rfind("gamma:", 0) == 0) {
    const std::optional<double> g = ParseDouble(text.substr(6));
    if (!g) {
      std::string message = "'";
      message += EscapeOneLine(text);
      message += "': the gamma is not a number";
      return Status::InvalidInput(message);
    }
    if (!(*g >= 0.5 && *g <= 5.0)) {
      std::string message = "'";
      message += text;
      message += "': the gamma must be in [0.5, 5]";
      return Status::InvalidInput(message);
    }
    return Gamma(*g);
  }
  if (text.rfind("calibration:", 0) == 0) {
    const std::string path = text.substr(12);
    if (path.empty()) {
      return Status::InvalidInput(
          "'calibration:' needs a file: calibration:FILE");
    }
    Result<CalibrationTable> table = ReadCalibrationTable(path);
    if (!table.ok()) {
      return Status::InvalidInput("calibration:" + table.status().message());
    }
    return Calibration(std::move(*table), path);
  }
  // (Built by append: GCC 12 warns falsely (-Wrestrict) on "'" + string.)
  std::string message = "'";
  message += EscapeOneLine(text);
  message += "' is not linear, gamma:G, srgb or calibration:FILE";
  return Status::InvalidInput(message);
}

double ImageEncoding::Encode(double t) const {
  switch (kind_) {
    case Kind::kNone:
    case Kind::kLinear:
      return t >= 0 ? std::min(t, 1.0) : 0.0;
    case Kind::kSrgb:
      return SrgbEncode(t);
    case Kind::kGamma:
    case Kind::kCalibration:
      return formula_.ReliefDisplayMap(t);
  }
  return 0;
}

double ImageEncoding::Decode(double v) const {
  switch (kind_) {
    case Kind::kNone:
    case Kind::kLinear:
      return v >= 0 ? std::min(v, 1.0) : 0.0;
    case Kind::kSrgb:
      return SrgbDecode(v);
    case Kind::kGamma:
      return formula_.ReliefDisplayLuminance(v);
    case Kind::kCalibration:
      return formula_.ReliefDisplayLuminance(v) / table_.back().second;
  }
  return 0;
}

std::string ImageEncoding::Name() const {
  switch (kind_) {
    case Kind::kNone:
      return "none";
    case Kind::kLinear:
      return "linear";
    case Kind::kGamma:
      return "gamma:" + FormatShortest(gamma_);
    case Kind::kSrgb:
      return "srgb";
    case Kind::kCalibration:
      return "calibration:" + source_;
  }
  return "none";
}

std::string ImageEncoding::TableText() const {
  std::string text;
  for (const auto& [d, l] : table_) {
    if (!text.empty()) text += ",";
    text += std::to_string(d) + "=" + FormatShortest(l);
  }
  return text;
}

std::string ImageEncoding::Key() const {
  if (kind_ == Kind::kCalibration) return "calibration:" + TableText();
  return Name();
}

std::string ImageEncoding::Description() const {
  switch (kind_) {
    case Kind::kNone:
      return "values proportional to the intended luminance (linear), with "
             "no gamma, sRGB or ICC tag; relief run shows them through the "
             "display's gamma or calibration table, a presenter that sends "
             "them to the screen unchanged shows other luminances";
    case Kind::kLinear:
      return "values proportional to the intended luminance (linear), "
             "tagged gAMA 1.0";
    case Kind::kGamma:
      return "values encoded for a display of gamma " + FormatShortest(gamma_) +
             ": v = t^(1/" + FormatShortest(gamma_) +
             ") for linear luminance t, tagged gAMA 1/" +
             FormatShortest(gamma_) + "; show them unchanged";
    case Kind::kSrgb:
      return "values sRGB-encoded from linear luminance, tagged sRGB "
             "(perceptual) with gAMA and cHRM; show them unchanged on an sRGB "
             "display, or colour-managed";
    case Kind::kCalibration:
      return "values encoded for the display measured in " + source_ + " (" +
             std::to_string(table_.size()) + " points, " +
             FormatShortest(table_.front().second) + "-" +
             FormatShortest(table_.back().second) +
             " cd/m2): the calibration table's inverse at the intended "
             "luminance, as relief run applies it, tagged with an ICC "
             "profile of the table; show them unchanged on that display";
  }
  return "";
}

std::string ImageEncoding::IccProfile(bool rgb) const {
  if (kind_ != Kind::kCalibration) return "";
  std::vector<uint16_t> curve(256);
  const double white = table_.back().second;
  for (int d = 0; d < 256; ++d) {
    const double y = formula_.ReliefDisplayLuminance(d / 255.0) / white;
    curve[size_t(d)] =
        static_cast<uint16_t>(std::lround(std::clamp(y, 0.0, 1.0) * 65535.0));
  }
  std::vector<std::pair<std::string, std::string>> tags = {
      {"desc", TextDescription("Relief display calibration (" +
                               std::to_string(table_.size()) + " points, " +
                               FormatShortest(table_.front().second) + "-" +
                               FormatShortest(white) + " cd/m2)")},
      {"wtpt", Xyz(kD50[0], kD50[1], kD50[2])}};
  const std::string trc = Curve(curve);
  if (rgb) {
    // The sRGB primaries, adapted to D50 (as in the sRGB profiles).
    tags.push_back({"rXYZ", Xyz(0.436066, 0.222488, 0.013916)});
    tags.push_back({"gXYZ", Xyz(0.385147, 0.716873, 0.097076)});
    tags.push_back({"bXYZ", Xyz(0.143066, 0.060608, 0.714096)});
    tags.push_back({"rTRC", trc});
    tags.push_back({"gTRC", trc});
    tags.push_back({"bTRC", trc});
  } else {
    tags.push_back({"kTRC", trc});
  }
  tags.push_back({"cprt", Text("No copyright, use freely")});

  // The tag table, then the tags, each at a multiple of 4.
  const size_t table_end = 128 + 4 + 12 * tags.size();
  std::string data;
  std::string table;
  Put32(&table, static_cast<uint32_t>(tags.size()));
  for (const auto& [signature, bytes] : tags) {
    Pad4(&data);
    table += signature;
    Put32(&table, static_cast<uint32_t>(table_end + data.size()));
    Put32(&table, static_cast<uint32_t>(bytes.size()));
    data += bytes;
  }
  Pad4(&data);
  std::string header;
  Put32(&header, static_cast<uint32_t>(table_end + data.size()));
  Put32(&header, 0);           // preferred CMM
  Put32(&header, 0x02100000);  // version 2.1.0
  header += "mntr";
  header += rgb ? "RGB " : "GRAY";
  header += "XYZ ";
  for (const int v : {2000, 1, 1, 0, 0, 0}) Put16(&header, uint32_t(v));
  header += "acsp";
  Put32(&header, 0);  // platform
  Put32(&header, 0);  // flags
  Put32(&header, 0);  // device manufacturer
  Put32(&header, 0);  // device model
  Put32(&header, 0);  // device attributes (8 bytes)
  Put32(&header, 0);
  Put32(&header, 0);  // rendering intent: perceptual
  for (const double v : kD50) PutFixed(&header, v);
  Put32(&header, 0);  // creator
  header.resize(128, '\0');
  return header + table + data;
}

std::string ImageEncoding::PngChunks(int channels) const {
  switch (kind_) {
    case Kind::kNone:
      return "";
    case Kind::kLinear:
      return GamaChunk(1.0);
    case Kind::kGamma:
      return GamaChunk(1.0 / gamma_);
    case Kind::kSrgb: {
      std::string chrm;
      for (const uint32_t v :
           {31270u, 32900u, 64000u, 33000u, 30000u, 60000u, 15000u, 6000u}) {
        Put32(&chrm, v);
      }
      return Chunk("sRGB", std::string(1, '\0')) + GamaChunk(0.45455) +
             Chunk("cHRM", chrm);
    }
    case Kind::kCalibration: {
      const std::string profile = IccProfile(channels >= 3);
      std::unique_ptr<libdeflate_compressor, void (*)(libdeflate_compressor*)>
          compressor(libdeflate_alloc_compressor(9),
                     libdeflate_free_compressor);
      RELIEF_CHECK(compressor != nullptr, "out of memory (ICC profile)");
      std::string data = "Relief display calibration";
      data.push_back('\0');  // the keyword's end
      data.push_back('\0');  // compression method: zlib
      const size_t at = data.size();
      data.resize(at + libdeflate_zlib_compress_bound(compressor.get(),
                                                      profile.size()));
      const size_t size = libdeflate_zlib_compress(
          compressor.get(), profile.data(), profile.size(), data.data() + at,
          data.size() - at);
      RELIEF_CHECK(size > 0, "ICC profile compression failed");
      data.resize(at + size);
      return Chunk("iCCP", data);
    }
  }
  return "";
}

}  // namespace relief::stimuli
