// relief_image_oiio: the image module (internal/image_module_abi.h). Reads
// and writes the formats relief::stimuli does not handle itself through
// OpenImageIO. Loaded with dlopen only when such a file is met, so that the
// rest of Relief starts without OpenImageIO's ~260 shared libraries.
#include <OpenImageIO/imageio.h>
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>

#include "internal/image_module_abi.h"

namespace {

void SetError(char* error, size_t size, std::string message) {
  if (error == nullptr || size == 0) return;
  // One line: the libraries' messages may span several.
  for (char& c : message) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  }
  while (!message.empty() && message.back() == ' ') message.pop_back();
  const size_t n = std::min(size - 1, message.size());
  std::memcpy(error, message.data(), n);
  error[n] = '\0';
}

void CopyName(char* out, size_t size, const std::string& name) {
  const size_t n = std::min(size - 1, name.size());
  std::memcpy(out, name.data(), n);
  out[n] = '\0';
}

// The real standard error while QuietStderr points fd 2 elsewhere, and the
// file this thread is reading (for the crash report below).
std::atomic<int> g_stderr{2};
thread_local const char* t_reading = nullptr;

// A reader of OpenImageIO's that crashes on a corrupt file (a null pointer,
// a wild read) would end relief with a signal. While a thread reads a file
// here, such a crash ends the process with one line naming the file and
// exit status 2 (bad input) instead; anywhere else the signal keeps its
// default action. Not installed under AddressSanitizer, which reports the
// crash itself.
extern "C" void OnReaderCrash(int sig) {
  const char* path = t_reading;
  if (path != nullptr) {
    const int fd = g_stderr.load();
    const char head[] = "relief: ";
    const char tail[] =
        ": the image library crashed reading it (a corrupt or hostile "
        "file)\n";
    [[maybe_unused]] ssize_t n = ::write(fd, head, sizeof(head) - 1);
    n = ::write(fd, path, std::strlen(path));
    n = ::write(fd, tail, sizeof(tail) - 1);
    ::_exit(2);
  }
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

void InstallCrashReport() {
#if defined(__SANITIZE_ADDRESS__)
  return;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
  return;
#endif
#endif
  struct sigaction action {};
  action.sa_handler = OnReaderCrash;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESETHAND | SA_NODEFER;
  for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) {
    struct sigaction old {};
    // Only where nobody else handles it.
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_DFL) {
      ::sigaction(sig, &action, nullptr);
    }
  }
}

// Marks this thread as reading `path` for its lifetime.
class Reading {
 public:
  explicit Reading(const char* path) { t_reading = path; }
  ~Reading() { t_reading = nullptr; }
  Reading(const Reading&) = delete;
  Reading& operator=(const Reading&) = delete;
};

// Points stderr at /dev/null for its lifetime, so that image libraries
// that print their own diagnostics (libpng, libtiff do) leave the one-line
// error to the caller. Process-wide, so it is held only around the calls
// into the image library and serialized.
//
// The fuzzing build (RELIEF_KEEP_STDERR) leaves stderr alone: there a crash
// or an allocation over the fuzzer's limit inside the image library is
// reported on stderr while this would be held, and must be seen.
class QuietStderr {
 public:
  QuietStderr() : lock_(Mutex()) {
#if !defined(RELIEF_KEEP_STDERR)
    std::fflush(stderr);
    saved_ = ::dup(2);
    const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
    if (saved_ >= 0 && null >= 0) {
      g_stderr.store(saved_);
      ::dup2(null, 2);
    }
    if (null >= 0) ::close(null);
#endif
  }
  ~QuietStderr() {
    std::fflush(stderr);
    if (saved_ >= 0) {
      g_stderr.store(2);
      ::dup2(saved_, 2);
      ::close(saved_);
    }
  }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  static std::mutex& Mutex() {
    static std::mutex mutex;
    return mutex;
  }
  std::lock_guard<std::mutex> lock_;
  int saved_ = -1;
};

OIIO::TypeDesc TypeOf(int sample) {
  switch (sample) {
    case RELIEF_IMAGE_SAMPLE_U8:
      return OIIO::TypeDesc::UINT8;
    case RELIEF_IMAGE_SAMPLE_U16:
      return OIIO::TypeDesc::UINT16;
    case RELIEF_IMAGE_SAMPLE_F32:
      return OIIO::TypeDesc::FLOAT;
    case RELIEF_IMAGE_SAMPLE_F16:
      return OIIO::TypeDesc::HALF;
    default:
      return OIIO::TypeDesc::UNKNOWN;
  }
}

size_t BytesOf(int sample) {
  switch (sample) {
    case RELIEF_IMAGE_SAMPLE_U8:
      return 1;
    case RELIEF_IMAGE_SAMPLE_U16:
    case RELIEF_IMAGE_SAMPLE_F16:
      return 2;
    case RELIEF_IMAGE_SAMPLE_F32:
      return 4;
    default:
      return 0;
  }
}

std::string Collapse(std::string s) {
  std::string out;
  bool space = false;
  for (char c : s) {
    if (c == '\n' || c == '\r' || c == '\t' || c == ' ') {
      space = !out.empty();
      continue;
    }
    if (space) out += ' ';
    space = false;
    out += c;
  }
  return out;
}

struct Reader {
  std::unique_ptr<OIIO::ImageInput> input;
  OIIO::ImageSpec spec;
  std::string path;
};

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(c));
  return s;
}

// The reader of a file by its first bytes (OpenImageIO's format names), or
// "" when they say nothing: then the reader of its extension, and no other.
// OpenImageIO would otherwise try each of its ~28 readers on a file that its
// extension's reader refuses (raw camera files, video, DICOM, ...), which
// makes every one of them reachable from any hostile file.
std::string FormatOfContent(const std::string& path) {
  unsigned char b[16] = {0};
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return "";
  const size_t n = std::fread(b, 1, sizeof(b), f);
  std::fclose(f);
  auto is = [&](size_t at, const char* magic, size_t len) {
    return n >= at + len && std::memcmp(b + at, magic, len) == 0;
  };
  if (is(0, "\x76\x2f\x31\x01", 4)) return "openexr";
  if (is(0, "II*\0", 4) || is(0, "MM\0*", 4) || is(0, "II+\0", 4) ||
      is(0, "MM\0+", 4)) {
    return "tiff";
  }
  if (is(0, "\xff\xd8\xff", 3)) return "jpeg";
  if (is(0, "GIF", 3)) return "gif";
  if (is(0, "BM", 2)) return "bmp";
  if (is(0, "#?RADIANCE", 10) || is(0, "#?RGBE", 6)) return "hdr";
  if (is(0, "8BPS", 4)) return "psd";
  if (is(0, "RIFF", 4) && is(8, "WEBP", 4)) return "webp";
  if (is(0, "\0\0\0\x0cjP  ", 8) || is(0, "\xff\x4f\xff\x51", 4)) {
    return "jpeg2000";
  }
  if (is(0, "DDS ", 4)) return "dds";
  if (is(0, "SIMPLE", 6)) return "fits";
  if (is(0, "SDPX", 4) || is(0, "XPDS", 4)) return "dpx";
  if (is(0, "\x80\x2a\x5f\xd7", 4) || is(0, "\xd7\x5f\x2a\x80", 4)) {
    return "cineon";
  }
  if (is(0, "\x01\xda", 2)) return "sgi";
  if (is(0, "FOR4", 4)) return "iff";
  if (is(0, "\x53\x80\xf6\x34", 4)) return "softimage";
  if (n >= 2 && b[0] == 'P' && std::strchr("1234fF", b[1]) != nullptr &&
      b[1] != '\0') {
    return "pnm";
  }
  if (is(4, "ftyp", 4)) return "heif";
  return "";
}

}  // namespace

extern "C" {

__attribute__((visibility("default"))) int relief_image_abi(void) {
  return RELIEF_IMAGE_MODULE_ABI_VERSION;
}

__attribute__((visibility("default"))) void* relief_image_open(
    const char* path, const char* format_hint, relief_image_header* header,
    char* error, size_t error_size) {
  try {
    // Stored values, not premultiplied by alpha.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    static std::once_flag once;
    std::call_once(once, [] {
      OIIO::attribute("try_all_readers", 0);
      InstallCrashReport();
    });
    Reading reading(path);
    QuietStderr quiet;
    auto reader = std::make_unique<Reader>();
    reader->path = path;
    const std::string format = format_hint != nullptr && *format_hint != '\0'
                                   ? std::string(format_hint)
                                   : FormatOfContent(path);
    if (format == "softimage" ||
        (format.empty() && Lower(path).ends_with(".pic"))) {
      // OpenImageIO 2.4's Softimage reader crashes on corrupt files.
      SetError(error, error_size,
               "Softimage PIC files are not read (OpenImageIO's reader of "
               "them is unsafe on corrupt files)");
      return nullptr;
    }
    if (!format.empty()) {
      reader->input = OIIO::ImageInput::create(format, false, &config);
      OIIO::ImageSpec spec;
      if (reader->input && !reader->input->open(path, spec, config)) {
        std::string why = Collapse(reader->input->geterror());
        SetError(error, error_size,
                 "not a readable " + format + " file" +
                     (why.empty() ? std::string() : ": " + why));
        return nullptr;
      }
    } else {
      reader->input = OIIO::ImageInput::open(path, &config);
    }
    if (!reader->input) {
      std::string why = Collapse(OIIO::geterror());
      SetError(error, error_size, why.empty() ? "not a readable image" : why);
      return nullptr;
    }
    reader->spec = reader->input->spec();
    const OIIO::ImageSpec& spec = reader->spec;
    std::memset(header, 0, sizeof(*header));
    header->width = spec.width;
    header->height = spec.height;
    header->depth = spec.depth;
    header->channels = spec.nchannels;
    header->alpha_channel = spec.alpha_channel;
    switch (spec.format.basetype) {
      case OIIO::TypeDesc::UINT8:
        header->sample = RELIEF_IMAGE_SAMPLE_U8;
        break;
      case OIIO::TypeDesc::UINT16:
        header->sample = RELIEF_IMAGE_SAMPLE_U16;
        break;
      case OIIO::TypeDesc::HALF:
      case OIIO::TypeDesc::FLOAT:
      case OIIO::TypeDesc::DOUBLE:
        header->sample = RELIEF_IMAGE_SAMPLE_F32;
        break;
      default:
        header->sample = RELIEF_IMAGE_SAMPLE_UNSUPPORTED;
        break;
    }
    CopyName(header->format, sizeof(header->format),
             reader->input->format_name());
    CopyName(header->sample_name, sizeof(header->sample_name),
             spec.format.c_str());
    return reader.release();
  } catch (const std::exception& e) {
    SetError(error, error_size, e.what());
    return nullptr;
  } catch (...) {
    SetError(error, error_size, "the image library failed");
    return nullptr;
  }
}

__attribute__((visibility("default"))) int relief_image_read(
    void* handle, int sample, void* pixels, size_t size, char* error,
    size_t error_size) {
  try {
    Reader* reader = static_cast<Reader*>(handle);
    const OIIO::ImageSpec& spec = reader->spec;
    const size_t expected = size_t(spec.width) * size_t(spec.height) *
                            size_t(spec.nchannels) * BytesOf(sample);
    if (sample == RELIEF_IMAGE_SAMPLE_F16 || BytesOf(sample) == 0 ||
        size != expected) {
      SetError(error, error_size, "wrong buffer for the image");
      return 0;
    }
    Reading reading(reader->path.c_str());
    QuietStderr quiet;
    if (!reader->input->read_image(0, 0, 0, spec.nchannels, TypeOf(sample),
                                   pixels)) {
      std::string why = Collapse(reader->input->geterror());
      SetError(error, error_size,
               why.empty() ? "the pixel data is truncated or corrupt" : why);
      return 0;
    }
    return 1;
  } catch (const std::exception& e) {
    SetError(error, error_size, e.what());
    return 0;
  } catch (...) {
    SetError(error, error_size, "the image library failed");
    return 0;
  }
}

__attribute__((visibility("default"))) void relief_image_close(void* handle) {
  Reader* reader = static_cast<Reader*>(handle);
  if (reader == nullptr) return;
  try {
    Reading reading(reader->path.c_str());
    QuietStderr quiet;
    reader->input->close();
  } catch (...) {
  }
  delete reader;
}

__attribute__((visibility("default"))) int relief_image_writer(
    const char* path, char* format, size_t format_size, char* error,
    size_t error_size) {
  try {
    auto probe = OIIO::ImageOutput::create(path);
    if (!probe) {
      SetError(error, error_size, "no image writer for this file type");
      return 0;
    }
    CopyName(format, format_size, probe->format_name());
    return 1;
  } catch (const std::exception& e) {
    SetError(error, error_size, e.what());
    return 0;
  } catch (...) {
    SetError(error, error_size, "the image library failed");
    return 0;
  }
}

__attribute__((visibility("default"))) int relief_image_write(
    const char* path, const char* format, int width, int height, int channels,
    int file_sample, int data_sample, const void* pixels, char* error,
    size_t error_size) {
  try {
    if (TypeOf(file_sample) == OIIO::TypeDesc::UNKNOWN ||
        TypeOf(data_sample) == OIIO::TypeDesc::UNKNOWN ||
        data_sample == RELIEF_IMAGE_SAMPLE_F16) {
      SetError(error, error_size, "unsupported sample type");
      return 0;
    }
    QuietStderr quiet;
    auto out = OIIO::ImageOutput::create(format);
    OIIO::ImageSpec spec(width, height, channels, TypeOf(file_sample));
    bool ok = out && out->open(path, spec) &&
              out->write_image(TypeOf(data_sample), pixels);
    if (out) ok = out->close() && ok;
    if (!ok) {
      std::string why =
          out ? Collapse(out->geterror()) : Collapse(OIIO::geterror());
      SetError(error, error_size, why.empty() ? "I/O error" : why);
      return 0;
    }
    return 1;
  } catch (const std::exception& e) {
    SetError(error, error_size, e.what());
    return 0;
  } catch (...) {
    SetError(error, error_size, "the image library failed");
    return 0;
  }
}

}  // extern "C"
