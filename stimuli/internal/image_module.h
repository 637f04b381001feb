// Finding and loading the image module (internal/image_module_abi.h).
#ifndef RELIEF_STIMULI_INTERNAL_IMAGE_MODULE_H_
#define RELIEF_STIMULI_INTERNAL_IMAGE_MODULE_H_

#include <string>
#include <vector>

#include "image_module_abi.h"

namespace relief::stimuli::internal {

/// The module's file name.
inline constexpr const char* kImageModuleName = "relief_image_oiio.so";

/// Where the module is looked for, in order (docs/STIMULI.md, "Image
/// files"):
///   1. $RELIEF_IMAGE_MODULE, the module file itself; when it is set,
///      nothing else is tried.
///   2. The build tree's module, when the running binary (the executable or
///      shared library holding relief::stimuli, found with dladdr) lies in
///      the build tree it was built in.
///   3. <dir>/relief/relief_image_oiio.so, <dir> being the running binary's
///      folder (a shared library installed in <libdir>).
///   4. <dir>/../<libdir>/relief/relief_image_oiio.so (an executable
///      installed in <prefix>/bin).
///   5. <libdir>/relief/relief_image_oiio.so of the configured install
///      prefix (absolute).
std::vector<std::string> ImageModuleCandidates();

/// The module's functions, resolved once per process.
struct ImageModule {
  relief_image_open_fn open = nullptr;
  relief_image_read_fn read = nullptr;
  relief_image_close_fn close = nullptr;
  relief_image_writer_fn writer = nullptr;
  relief_image_write_fn write = nullptr;
  std::string path;  // the file loaded
};

/// Loads the module on first use (thread-safe; never unloaded). Returns
/// nullptr and a one-line `error` (where it looked, how to point at it) when
/// it is absent, of another ABI version, or does not load.
const ImageModule* LoadImageModule(std::string* error);

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_IMAGE_MODULE_H_
