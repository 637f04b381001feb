#include "relief/stimuli/image_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>

#include "internal/image_headers.h"
#include "internal/image_module.h"
#include "internal/png_codec.h"
#include "relief/base/format.h"
#include "relief/base/text.h"
#include "relief/stimuli/image_encoding.h"

namespace relief::stimuli {

// ---------------------------------------------------------------------------
// The memory budget.

namespace {

std::atomic<int64_t> g_budget{0};  // 0 = not set by SetMemoryBudget

int64_t EnvironmentBudget() {
  static const int64_t budget = [] {
    const char* env = std::getenv("RELIEF_MAX_MEMORY");
    if (env == nullptr || *env == '\0') return kDefaultMemoryBudget;
    const Result<int64_t> parsed = ParseMemorySize(env);
    return parsed.ok() ? *parsed : kDefaultMemoryBudget;
  }();
  return budget;
}

}  // namespace

int64_t MemoryBudget() {
  const int64_t set = g_budget.load();
  return set > 0 ? set : EnvironmentBudget();
}

void SetMemoryBudget(int64_t bytes) { g_budget.store(bytes > 0 ? bytes : 0); }

Result<int64_t> ParseMemorySize(std::string_view text) {
  std::string bad = "'";
  bad += text;
  bad +=
      "' is not a memory size (bytes, or a number with K, M, G or T, e.g. "
      "512M, 4G)";
  std::string_view t = text;
  while (!t.empty() && t.back() == ' ') t.remove_suffix(1);
  size_t end = 0;
  while (end < t.size() &&
         (std::isdigit(static_cast<unsigned char>(t[end])) || t[end] == '.')) {
    ++end;
  }
  double number = 0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + end, number);
  if (end == 0 || ec != std::errc() || ptr != t.data() + end) {
    return Status::InvalidInput(bad);
  }
  std::string suffix(t.substr(end));
  while (!suffix.empty() && suffix.front() == ' ') suffix.erase(0, 1);
  for (char& c : suffix) c = static_cast<char>(std::toupper(c));
  double scale = 1;
  if (!suffix.empty() && suffix != "B") {
    static constexpr const char* kUnits = "KMGT";
    const char* unit = std::strchr(kUnits, suffix[0]);
    const std::string rest = suffix.substr(1);
    if (unit == nullptr || !(rest.empty() || rest == "B" || rest == "IB")) {
      return Status::InvalidInput(bad);
    }
    scale = std::pow(1024.0, double(unit - kUnits + 1));
  }
  const double bytes = number * scale;
  if (!(bytes >= 1) || bytes > 9.0e18) return Status::InvalidInput(bad);
  return static_cast<int64_t>(bytes);
}

std::string FormatBytes(int64_t bytes) {
  static constexpr const char* kUnits[] = {"KiB", "MiB", "GiB", "TiB", "PiB"};
  if (bytes < 1024) return std::to_string(bytes) + " bytes";
  double v = double(bytes);
  int u = -1;
  while (v >= 1024 && u < 4) {
    v /= 1024;
    ++u;
  }
  char buf[32];
  std::snprintf(buf, sizeof(buf), v < 10 ? "%.1f %s" : "%.0f %s", v, kUnits[u]);
  return buf;
}

// ---------------------------------------------------------------------------
// Reading.

int64_t ImageInfo::DecodedBytes() const {
  const int64_t bytes = format == SampleFormat::kUInt8    ? 1
                        : format == SampleFormat::kUInt16 ? 2
                                                          : 4;
  return int64_t{width} * height * channels * bytes;
}

namespace {

namespace in = ::relief::stimuli::internal;

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(c));
  return s;
}

// An open regular file, closed on destruction.
class File {
 public:
  ~File() {
    if (fd_ >= 0) ::close(fd_);
  }
  Status Open(const std::string& path) {
    RELIEF_RETURN_IF_ERROR(CheckRegularFile(path));
    // O_NONBLOCK: a path swapped for a FIFO since the check must not block.
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    struct stat st {};
    if (fd_ < 0 || ::fstat(fd_, &st) != 0) {
      return Status::InvalidInput(path +
                                  ": cannot read: " + std::strerror(errno));
    }
    if (!S_ISREG(st.st_mode)) {
      return Status::InvalidInput(
          path + ": not a regular file (a FIFO, device or socket)");
    }
    size_ = st.st_size;
    return Status::Ok();
  }
  // Up to `n` bytes from `offset` (fewer at the end of the file).
  std::string Read(int64_t offset, size_t n) const {
    std::string out(n, '\0');
    size_t done = 0;
    while (done < n) {
      const ssize_t r = ::pread(fd_, out.data() + done, n - done,
                                static_cast<off_t>(offset + done));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) break;
      done += static_cast<size_t>(r);
    }
    out.resize(done);
    return out;
  }
  bool ReadExactly(int64_t offset, void* out, size_t n) const {
    size_t done = 0;
    while (done < n) {
      const ssize_t r = ::pread(fd_, static_cast<char*>(out) + done, n - done,
                                static_cast<off_t>(offset + done));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) return false;
      done += static_cast<size_t>(r);
    }
    return true;
  }
  int fd() const { return fd_; }
  int64_t size() const { return size_; }

 private:
  int fd_ = -1;
  int64_t size_ = 0;
};

// The largest ratio of decoded bytes to file bytes a well-formed file of
// each codec reaches (deflate's limit is 1032:1; GIF's LZW codes stand for
// up to ~4000 pixels of 4 bytes). Declared images above kSmallImage bytes
// beyond it are refused as truncated or corrupt before anything is decoded.
constexpr int64_t kSmallImage = int64_t{64} << 20;
int64_t MaxRatio(const std::string& codec) {
  if (codec == "png") return 1100;
  if (codec == "pnm") return 1;
  if (codec == "gif") return 16384;
  return 4096;
}

const char* SampleName(SampleFormat f) {
  return f == SampleFormat::kUInt8    ? "8-bit"
         : f == SampleFormat::kUInt16 ? "16-bit"
                                      : "float";
}

// The layout of a decoded image as `info` declares it; the alpha channel
// last for gray+alpha and RGBA.
void SetLayout(const ImageInfo& info, Image* image) {
  image->width = info.width;
  image->height = info.height;
  image->channels = info.channels;
  image->format = info.format;
  image->alpha_channel =
      (info.channels == 2 || info.channels == 4) ? info.channels - 1 : -1;
}

// Every check on what a file declares, before pixel memory is allocated.
Status CheckDeclared(const std::string& path, const ImageInfo& info,
                     const ImageReadLimits& limits) {
  if (info.width <= 0 || info.height <= 0 || info.channels <= 0) {
    return Status::InvalidInput(path + ": image has zero size (" +
                                std::to_string(info.width) + "x" +
                                std::to_string(info.height) + ", " +
                                std::to_string(info.channels) + " channels)");
  }
  if (info.width > limits.max_dimension || info.height > limits.max_dimension ||
      int64_t{info.width} * info.height > limits.max_pixels) {
    return Status::InvalidInput(
        path + ": declared size " + std::to_string(info.width) + "x" +
        std::to_string(info.height) + " exceeds the limit of " +
        std::to_string(limits.max_dimension) + " per side and " +
        std::to_string(limits.max_pixels) + " pixels");
  }
  if (info.channels > 4) {
    return Status::InvalidInput(path + ": " + std::to_string(info.channels) +
                                " channels; expected gray, gray+alpha, RGB "
                                "or RGBA");
  }
  const int64_t decoded = info.DecodedBytes();
  const int64_t ratio = MaxRatio(info.codec);
  if (decoded > kSmallImage && decoded / ratio > info.file_bytes) {
    return Status::InvalidInput(
        path + ": declares " + std::to_string(info.width) + "x" +
        std::to_string(info.height) + " pixels (" + FormatBytes(decoded) +
        " of samples) but the file has only " +
        std::to_string(info.file_bytes) + " bytes: truncated or corrupt");
  }
  const int64_t pixels = int64_t{info.width} * info.height;
  const int64_t extra =
      limits.extra_bytes_per_pixel +
      (info.channels >= 3 ? limits.extra_bytes_per_color_pixel : 0);
  const int64_t need = decoded + pixels * extra;
  const int64_t budget =
      limits.max_bytes > 0 ? limits.max_bytes : MemoryBudget();
  if (need > budget) {
    return Status::InvalidInput(
        path + ": a " + std::to_string(info.width) + "x" +
        std::to_string(info.height) + " image of " +
        std::to_string(info.channels) + " " + SampleName(info.format) +
        " channels needs " + FormatBytes(need) +
        ", over the memory budget of " + FormatBytes(budget) +
        " (raise it with --max-memory or RELIEF_MAX_MEMORY)");
  }
  return Status::Ok();
}

Status CannotRead(const std::string& path, const std::string& why) {
  return Status::InvalidInput(path + ": cannot read image: " + why);
}

// The PNG files DecodeSimplePng handles, decoded by it; false (nothing
// decoded) for every other file.
bool ReadSimplePng(const std::string& path, const File& file,
                   const ImageReadLimits& limits, Image* image) {
  const std::string head = file.Read(0, in::kSimplePngHeaderBytes);
  in::PngInfo png;
  if (!in::ParseSimplePngHeader(
          reinterpret_cast<const unsigned char*>(head.data()), head.size(),
          &png)) {
    return false;
  }
  ImageInfo info;
  info.width = static_cast<int>(png.width);
  info.height = static_cast<int>(png.height);
  info.channels = png.channels;
  info.format =
      png.bytes_per_sample == 2 ? SampleFormat::kUInt16 : SampleFormat::kUInt8;
  info.file_bytes = file.size();
  info.codec = "png";
  // Refusals, and files much larger than their pixels, take the general
  // path (which reads chunk by chunk and says what is wrong).
  if (!CheckDeclared(path, info, limits).ok() ||
      file.size() > 2 * info.DecodedBytes() + (int64_t{1} << 20)) {
    return false;
  }
  std::vector<uint8_t> bytes(static_cast<size_t>(file.size()));
  if (!file.ReadExactly(0, bytes.data(), bytes.size())) return false;
  if (!in::DecodeSimplePng(&bytes, png, &image->u8, &image->u16,
                           &image->object_mask)) {
    return false;
  }
  SetLayout(info, image);
  return true;
}

Status ReadPng(const std::string& path, const File& file,
               const ImageReadLimits& limits, Image* image) {
  if (ReadSimplePng(path, file, limits, image)) return Status::Ok();
  *image = Image{};
  const int fd = ::dup(file.fd());
  std::FILE* stream = fd >= 0 ? ::fdopen(fd, "rb") : nullptr;
  if (stream == nullptr) {
    if (fd >= 0) ::close(fd);
    return CannotRead(path, std::strerror(errno));
  }
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> closer(stream, std::fclose);
  in::PngReader reader;
  in::PngInfo png;
  if (Status s = reader.Open(stream, &png); !s.ok()) {
    return CannotRead(path, s.message());
  }
  ImageInfo info;
  info.width = static_cast<int>(std::min<uint32_t>(png.width, INT32_MAX));
  info.height = static_cast<int>(std::min<uint32_t>(png.height, INT32_MAX));
  info.channels = png.channels;
  info.format =
      png.bytes_per_sample == 2 ? SampleFormat::kUInt16 : SampleFormat::kUInt8;
  info.file_bytes = file.size();
  info.codec = "png";
  RELIEF_RETURN_IF_ERROR(CheckDeclared(path, info, limits));
  SetLayout(info, image);
  if (Status s = reader.Decode(&image->u8, &image->u16, &image->object_mask);
      !s.ok()) {
    return Status::InvalidInput(path + ": cannot read pixels: " + s.message());
  }
  return Status::Ok();
}

// Binary PGM (P5) and PPM (P6), maxval 1 to 65535, read as OpenImageIO
// reads them: samples above maxval clamp to it, and min(v, maxval) *
// 255 / maxval (65535 for maxval > 255) in integers.
Status ReadPnm(const std::string& path, const File& file,
               const ImageReadLimits& limits, Image* image) {
  const std::string head = file.Read(0, 4096);
  const in::PnmHeader h = in::ParsePnmHeader(head);
  if (!h.ok) return CannotRead(path, h.error);
  ImageInfo info;
  info.width = h.width;
  info.height = h.height;
  info.channels = h.channels;
  info.format = h.maxval > 255 ? SampleFormat::kUInt16 : SampleFormat::kUInt8;
  info.file_bytes = file.size();
  info.codec = "pnm";
  RELIEF_RETURN_IF_ERROR(CheckDeclared(path, info, limits));
  const size_t n = size_t(h.width) * h.height * h.channels;
  const size_t bytes = n * (h.maxval > 255 ? 2 : 1);
  if (int64_t(h.data_offset + bytes) > file.size()) {
    return Status::InvalidInput(path +
                                ": cannot read pixels: the pixel data is "
                                "truncated");
  }
  image->width = h.width;
  image->height = h.height;
  image->channels = h.channels;
  image->format = info.format;
  image->alpha_channel = -1;
  if (h.maxval > 255) {
    image->u16.resize(n);
    if (!file.ReadExactly(int64_t(h.data_offset), image->u16.data(), bytes)) {
      return Status::InvalidInput(
          path + ": cannot read pixels: " + std::strerror(errno));
    }
    const unsigned max = unsigned(h.maxval);
    for (uint16_t& v : image->u16) {
      const unsigned be = unsigned(v >> 8) | unsigned((v & 0xff) << 8);
      v = static_cast<uint16_t>(std::min(max, be) * 65535u / max);
    }
  } else {
    image->u8.resize(n);
    if (!file.ReadExactly(int64_t(h.data_offset), image->u8.data(), bytes)) {
      return Status::InvalidInput(
          path + ": cannot read pixels: " + std::strerror(errno));
    }
    const unsigned max = unsigned(h.maxval);
    if (max != 255) {
      for (uint8_t& v : image->u8) {
        v = static_cast<uint8_t>(std::min(max, unsigned(v)) * 255u / max);
      }
    }
  }
  return Status::Ok();
}

// Everything else, through the image module (with the reader named
// `format`, or the one the file's content or name says when it is empty).
Status ReadWithModule(const std::string& path, const File& file,
                      const ImageReadLimits& limits, Image* image,
                      const std::string& format = "") {
  std::string why;
  const in::ImageModule* module = in::LoadImageModule(&why);
  if (module == nullptr) return CannotRead(path, why);
  relief_image_header header{};
  char error[512] = "";
  void* reader =
      module->open(path.c_str(), format.c_str(), &header, error, sizeof(error));
  if (reader == nullptr) {
    return CannotRead(path, *error ? error : "not a readable image");
  }
  std::unique_ptr<void, relief_image_close_fn> closer(reader, module->close);
  ImageInfo info;
  info.width = header.width;
  info.height = header.height;
  info.channels = header.channels;
  info.file_bytes = file.size();
  info.codec = header.format;
  if (header.depth > 1) {
    return Status::InvalidInput(path + ": volume images are not supported");
  }
  int sample = header.sample;
  switch (sample) {
    case RELIEF_IMAGE_SAMPLE_U8:
      info.format = SampleFormat::kUInt8;
      break;
    case RELIEF_IMAGE_SAMPLE_U16:
      info.format = SampleFormat::kUInt16;
      break;
    case RELIEF_IMAGE_SAMPLE_F32:
      info.format = SampleFormat::kFloat;
      break;
    default:
      // Checked after the size, as before: a zero-size file says so first.
      info.format = SampleFormat::kUInt8;
      break;
  }
  RELIEF_RETURN_IF_ERROR(CheckDeclared(path, info, limits));
  if (sample == RELIEF_IMAGE_SAMPLE_UNSUPPORTED) {
    return Status::InvalidInput(path + ": unsupported sample type " +
                                header.sample_name +
                                " (expected 8-bit, 16-bit or float)");
  }
  image->width = info.width;
  image->height = info.height;
  image->channels = info.channels;
  image->format = info.format;
  // Some readers name no alpha channel, or one past the last (GIF).
  image->alpha_channel =
      header.alpha_channel >= 0 && header.alpha_channel < info.channels
          ? header.alpha_channel
          : ((info.channels == 2 || info.channels == 4) ? info.channels - 1
                                                        : -1);
  const size_t n = image->sample_count();
  void* data = nullptr;
  size_t bytes = 0;
  if (info.format == SampleFormat::kUInt8) {
    image->u8.resize(n);
    data = image->u8.data();
    bytes = n;
  } else if (info.format == SampleFormat::kUInt16) {
    image->u16.resize(n);
    data = image->u16.data();
    bytes = 2 * n;
  } else {
    image->f32.resize(n);
    data = image->f32.data();
    bytes = 4 * n;
  }
  if (!module->read(reader, sample, data, bytes, error, sizeof(error))) {
    image->u8 = {};
    image->u16 = {};
    image->f32 = {};
    return Status::InvalidInput(
        path + ": cannot read pixels: " +
        (*error ? error : "the pixel data is truncated or corrupt"));
  }
  return Status::Ok();
}

}  // namespace

namespace {

Status ReadImageFileAs(const std::string& path, const ImageReadLimits& limits,
                       Image* image, const std::string& format) {
  *image = Image{};
  File file;
  RELIEF_RETURN_IF_ERROR(file.Open(path));
  const std::string magic = file.Read(0, 16);
  const auto* bytes = reinterpret_cast<const unsigned char*>(magic.data());
  if (in::IsPngSignature(bytes, magic.size())) {
    return ReadPng(path, file, limits, image);
  }
  if (in::IsBinaryPnm(magic)) return ReadPnm(path, file, limits, image);
  // Formats whose reader allocates from the header before it can be asked
  // for the size (GIF's canvas, OpenEXR's chunk buffers, a TIFF strip of
  // RowsPerStrip rows), or trusts lengths in it (JPEG's IPTC metadata):
  // their headers are checked here first.
  in::DeclaredSize declared;
  if (!in::PrecheckHeader(file.fd(), file.size(), magic, &declared)) {
    return CannotRead(path, declared.error);
  }
  if (declared.known) {
    ImageInfo info;
    info.width = declared.width;
    info.height = declared.height;
    info.channels = declared.channels;
    info.format = declared.bytes_per_sample == 1   ? SampleFormat::kUInt8
                  : declared.bytes_per_sample == 2 ? SampleFormat::kUInt16
                                                   : SampleFormat::kFloat;
    info.file_bytes = file.size();
    info.codec = declared.codec;
    RELIEF_RETURN_IF_ERROR(CheckDeclared(path, info, limits));
  }
  return ReadWithModule(path, file, limits, image, format);
}

}  // namespace

Status ReadImageFile(const std::string& path, const ImageReadLimits& limits,
                     Image* image) {
  return ReadImageFileAs(path, limits, image, "");
}

bool ReadImage(const std::string& path, const ImageReadLimits& limits,
               ImageData* image, std::string* error) {
  Image decoded;
  const Status status = ReadImageFile(path, limits, &decoded);
  if (!status.ok()) {
    *error = status.message();
    return false;
  }
  image->width = decoded.width;
  image->height = decoded.height;
  image->channels = decoded.channels;
  image->alpha_channel = decoded.alpha_channel;
  image->format = decoded.format;
  const size_t n = decoded.sample_count();
  image->values.resize(n);
  for (size_t i = 0; i < n; ++i) image->values[i] = decoded.Value(i);
  return true;
}

bool ValuesInUnitRange(const Image& image, std::string* where) {
  if (image.format != SampleFormat::kFloat) return true;  // integers are
  const int nch = image.channels;
  const size_t n = image.pixel_count();
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < nch; ++c) {
      if (c == image.alpha_channel) continue;
      const double v = image.f32[i * nch + c];
      if (!(v >= 0.0 && v <= 1.0)) {
        *where = std::string("(") + std::to_string(i % size_t(image.width)) +
                 ", " + std::to_string(i / size_t(image.width)) +
                 ") has value " + ::relief::FormatShortest(v) +
                 ", outside [0, 1]";
        return false;
      }
    }
  }
  return true;
}

// ---------------------------------------------------------------------------
// Writing.

namespace {

// Removes a temporary file; never anything but a regular file (a device
// given as the temporary path stays).
void RemoveTemporary(const std::string& temp) {
  struct stat st {};
  if (::lstat(temp.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
    ::unlink(temp.c_str());
  }
}

// Writes `bytes` to `temp` (created; an existing file is replaced),
// checking every write, the size on disk and the close; fsyncs with kSync.
Status WriteTemporary(const std::string& path, const std::string& temp,
                      const std::string& bytes, Durability durability) {
  const int fd =
      ::open(temp.c_str(),
             O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd < 0) {
    return Status::IoError(path + ": cannot write: " + std::strerror(errno));
  }
  auto fail = [&](const char* what) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    RemoveTemporary(temp);
    return Status::IoError(path + ": " + what + ": " + why);
  };
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return fail("cannot write");
    }
    if (n == 0) {
      errno = EIO;
      return fail("cannot write");
    }
    done += static_cast<size_t>(n);
  }
  if (durability == Durability::kSync && ::fsync(fd) != 0) {
    return fail("cannot write (sync)");
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) return fail("cannot write");
  if (st.st_size != static_cast<off_t>(bytes.size())) {
    errno = EIO;
    return fail("cannot write (short file)");
  }
  if (::close(fd) != 0) {
    const std::string why = std::strerror(errno);
    RemoveTemporary(temp);
    return Status::IoError(path + ": cannot write: " + why);
  }
  return Status::Ok();
}

Status Commit(const std::string& temp, const std::string& path,
              Durability durability, bool sync_folder) {
  // CommitTemporary's fsync of the file was done while it was open.
  const Status s = CommitTemporary(temp, path, Durability::kNoSync);
  if (!s.ok()) return Status::IoError(path + ": cannot write: " + s.message());
  if (durability == Durability::kSync && sync_folder) {
    const size_t slash = path.find_last_of('/');
    const std::string dir = slash == std::string::npos ? "."
                            : slash == 0               ? "/"
                                                       : path.substr(0, slash);
    const Status synced = SyncDirectory(dir);
    if (!synced.ok()) {
      return Status::IoError(path + ": cannot write: " + synced.message());
    }
  }
  return Status::Ok();
}

std::string PnmBytes(int width, int height, int channels, bool sixteen,
                     const float* pixels) {
  const size_t n = size_t(width) * height * channels;
  char head[64];
  std::snprintf(head, sizeof(head), "P%c\n%d %d\n%d\n",
                channels == 1 ? '5' : '6', width, height,
                sixteen ? 65535 : 255);
  std::string out = head;
  const size_t header = out.size();
  if (sixteen) {
    std::vector<uint16_t> words(n);
    in::QuantizeTo16(pixels, n, words.data());
    out.resize(header + 2 * n);
    for (size_t i = 0; i < n; ++i) {
      out[header + 2 * i] = static_cast<char>(words[i] >> 8);
      out[header + 2 * i + 1] = static_cast<char>(words[i] & 0xff);
    }
  } else {
    out.resize(header + n);
    in::QuantizeTo8(pixels, n, reinterpret_cast<uint8_t*>(out.data() + header));
  }
  return out;
}

// Through the image module: format decisions as OpenImageIO's writers allow.
Status WriteWithModule(const std::string& path, const std::string& temp,
                       int width, int height, int channels, const float* pixels,
                       SampleFormat format, const std::string& ext,
                       Durability durability) {
  std::string why;
  const in::ImageModule* module = in::LoadImageModule(&why);
  if (module == nullptr) return Status::InvalidInput(path + ": " + why);
  char writer[64] = "";
  char error[512] = "";
  if (!module->writer(path.c_str(), writer, sizeof(writer), error,
                      sizeof(error))) {
    return Status::InvalidInput(path + ": cannot write images of type '" + ext +
                                "'");
  }
  const std::string fmt = writer;
  const bool float_ok = fmt == "openexr" || fmt == "tiff" || fmt == "hdr" ||
                        fmt == "fits" || fmt == "pnm";
  const bool u16_ok = fmt != "jpeg" && fmt != "bmp" && fmt != "gif";
  int file_sample = RELIEF_IMAGE_SAMPLE_U8;
  if (format == SampleFormat::kFloat) {
    file_sample =
        float_ok ? RELIEF_IMAGE_SAMPLE_F32
                 : (u16_ok ? RELIEF_IMAGE_SAMPLE_U16 : RELIEF_IMAGE_SAMPLE_U8);
  } else if (format == SampleFormat::kUInt16) {
    file_sample = u16_ok ? RELIEF_IMAGE_SAMPLE_U16 : RELIEF_IMAGE_SAMPLE_U8;
  } else if (fmt == "openexr") {
    file_sample = RELIEF_IMAGE_SAMPLE_F16;  // EXR has no 8-bit samples
  }
  const size_t n = size_t(width) * height * channels;
  std::vector<uint8_t> bytes;
  std::vector<uint16_t> words;
  std::vector<float> floats;
  const void* data = nullptr;
  int data_sample = file_sample;
  if (file_sample == RELIEF_IMAGE_SAMPLE_U8) {
    bytes.resize(n);
    in::QuantizeTo8(pixels, n, bytes.data());
    data = bytes.data();
  } else if (file_sample == RELIEF_IMAGE_SAMPLE_U16) {
    words.resize(n);
    in::QuantizeTo16(pixels, n, words.data());
    data = words.data();
  } else {
    floats.resize(n);
    for (size_t i = 0; i < n; ++i) {
      const float v = pixels[i];
      floats[i] = v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;
    }
    data = floats.data();
    data_sample = RELIEF_IMAGE_SAMPLE_F32;
  }
  if (!module->write(temp.c_str(), writer, width, height, channels, file_sample,
                     data_sample, data, error, sizeof(error))) {
    RemoveTemporary(temp);
    return Status::IoError(path +
                           ": cannot write: " + (*error ? error : "I/O error"));
  }
  // The library's writers may not report a short write: the file must
  // read back whole, at the size written.
  Image back;
  const Status read = ReadImageFileAs(temp, ImageReadLimits{}, &back, fmt);
  if (!read.ok() || back.width != width || back.height != height ||
      back.channels != channels) {
    RemoveTemporary(temp);
    return Status::IoError(path +
                           ": cannot write: the file written does not read "
                           "back (a full disk?)");
  }
  if (durability == Durability::kSync) {
    const int fd = ::open(temp.c_str(), O_RDONLY | O_CLOEXEC);
    const bool synced = fd >= 0 && ::fsync(fd) == 0;
    const std::string sync_error = std::strerror(errno);
    if (fd >= 0) ::close(fd);
    if (!synced) {
      RemoveTemporary(temp);
      return Status::IoError(path + ": cannot write (sync): " + sync_error);
    }
  }
  return Status::Ok();
}

}  // namespace

Status WriteImageFile(const std::string& path, int width, int height,
                      int channels, const float* pixels, SampleFormat format,
                      const ImageWriteOptions& options,
                      ImageWriteResult* result) {
  if (width <= 0 || height <= 0 || channels <= 0 || channels > 4) {
    return Status::InvalidInput(path + ": nothing to write (" +
                                std::to_string(width) + "x" +
                                std::to_string(height) + ", " +
                                std::to_string(channels) + " channels)");
  }
  if (options.png_level < kMinPngLevel || options.png_level > kMaxPngLevel) {
    return Status::InvalidInput("PNG level " +
                                std::to_string(options.png_level) +
                                " is not in [0, 12]");
  }
  const size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "."
                          : slash == 0               ? "/"
                                                     : path.substr(0, slash);
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
    return Status::InvalidInput(path + ": folder " + dir + " does not exist");
  }
  // The rename would replace a device or FIFO (/dev/null) with the file.
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    return Status::InvalidInput(path +
                                ": exists and is not a regular file (a "
                                "folder, device or FIFO); not replaced");
  }
  const std::string name =
      slash == std::string::npos ? path : path.substr(slash + 1);
  const size_t dot = name.find_last_of('.');
  const std::string ext =
      dot == std::string::npos || dot == 0 ? "" : Lower(name.substr(dot + 1));
  const std::string temp = options.temporary_path.empty()
                               ? TemporaryPathFor(path)
                               : options.temporary_path;
  const Durability durability = options.durability;

  const ImageEncoding* encoding =
      options.encoding != nullptr && !options.encoding->is_none()
          ? options.encoding
          : nullptr;
  if (encoding != nullptr && ext != "png") {
    return Status::InvalidInput(path + ": images encoded for a display (" +
                                encoding->Name() +
                                ") are written as PNG only, whose tags "
                                "declare the encoding");
  }
  if (ext == "png" || ext == "pgm" || ext == "ppm" || ext == "pnm") {
    std::string own_bytes;
    std::string& bytes =
        options.buffers != nullptr ? options.buffers->file : own_bytes;
    if (ext == "png") {
      const int bits = format == SampleFormat::kUInt8 ? 8 : 16;
      in::PngWorkBuffers png_buffers;
      if (options.buffers != nullptr) {
        png_buffers.rows = &options.buffers->rows;
        png_buffers.compressor = &options.buffers->compressor;
      }
      std::vector<float> encoded;
      if (encoding != nullptr) {
        const size_t n = size_t(width) * size_t(height) * size_t(channels);
        encoded.resize(n);
        // Alpha (the last channel of 2 or 4) is coverage, not luminance.
        const bool alpha = channels == 2 || channels == 4;
        for (size_t i = 0; i < n; ++i) {
          const bool is_alpha =
              alpha && i % size_t(channels) == size_t(channels) - 1;
          encoded[i] = is_alpha
                           ? pixels[i]
                           : static_cast<float>(encoding->Encode(pixels[i]));
        }
      }
      const Status s = in::EncodePng(
          width, height, channels, bits,
          encoding != nullptr ? encoded.data() : pixels, options.png_level,
          options.object_mask, &bytes,
          encoding != nullptr ? encoding->PngChunks(channels) : std::string(),
          options.buffers != nullptr ? &png_buffers : nullptr);
      if (!s.ok()) return Status::Internal(path + ": " + s.message());
    } else {
      if (channels != 1 && channels != 3) {
        return Status::InvalidInput(
            path + ": PGM/PPM files hold 1 or 3 channels, not " +
            std::to_string(channels));
      }
      bytes = PnmBytes(width, height, channels, format != SampleFormat::kUInt8,
                       pixels);
    }
    RELIEF_RETURN_IF_ERROR(WriteTemporary(path, temp, bytes, durability));
    RELIEF_RETURN_IF_ERROR(Commit(temp, path, durability, options.sync_folder));
    if (result) result->bytes = static_cast<int64_t>(bytes.size());
    return Status::Ok();
  }
  RELIEF_RETURN_IF_ERROR(WriteWithModule(path, temp, width, height, channels,
                                         pixels, format, ext, durability));
  struct stat written {};
  const int64_t size =
      ::stat(temp.c_str(), &written) == 0 ? int64_t(written.st_size) : -1;
  RELIEF_RETURN_IF_ERROR(Commit(temp, path, durability, options.sync_folder));
  if (result) result->bytes = size;
  return Status::Ok();
}

bool WriteImage(const std::string& path, int width, int height, int channels,
                const float* pixels, SampleFormat format, std::string* error) {
  const Status s =
      WriteImageFile(path, width, height, channels, pixels, format);
  if (!s.ok()) *error = s.message();
  return s.ok();
}

}  // namespace relief::stimuli
