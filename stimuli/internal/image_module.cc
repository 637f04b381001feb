#include "image_module.h"

#include <dlfcn.h>
#include <sys/stat.h>

#include <cstdlib>
#include <mutex>

// Set by stimuli/CMakeLists.txt for this file only.
#ifndef RELIEF_IMAGE_MODULE_BUILD_PATH
#define RELIEF_IMAGE_MODULE_BUILD_PATH ""
#endif
#ifndef RELIEF_BUILD_TREE
#define RELIEF_BUILD_TREE ""
#endif
#ifndef RELIEF_INSTALL_LIBDIR
#define RELIEF_INSTALL_LIBDIR "lib"
#endif
#ifndef RELIEF_INSTALL_FULL_LIBDIR
#define RELIEF_INSTALL_FULL_LIBDIR ""
#endif

namespace relief::stimuli::internal {

namespace {

// The folder of the executable or shared library this code is part of.
std::string SelfFolder() {
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&ImageModuleCandidates), &info) == 0 ||
      info.dli_fname == nullptr) {
    return "";
  }
  std::string self = info.dli_fname;
  // dladdr names the main executable as it was started; resolve it.
  if (char* real = ::realpath(self.c_str(), nullptr)) {
    self = real;
    std::free(real);
  }
  const size_t slash = self.find_last_of('/');
  return slash == std::string::npos ? "." : self.substr(0, slash);
}

bool IsFile(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

}  // namespace

std::vector<std::string> ImageModuleCandidates() {
  if (const char* env = std::getenv("RELIEF_IMAGE_MODULE");
      env != nullptr && *env != '\0') {
    return {env};
  }
  std::vector<std::string> candidates;
  const std::string self = SelfFolder();
  const std::string build_tree = RELIEF_BUILD_TREE;
  if (!self.empty() && !build_tree.empty() &&
      (self == build_tree || self.rfind(build_tree + "/", 0) == 0)) {
    candidates.push_back(RELIEF_IMAGE_MODULE_BUILD_PATH);
  }
  if (!self.empty()) {
    candidates.push_back(self + "/relief/" + kImageModuleName);
    candidates.push_back(self + "/../" + RELIEF_INSTALL_LIBDIR + "/relief/" +
                         kImageModuleName);
  }
  const std::string installed = RELIEF_INSTALL_FULL_LIBDIR;
  if (!installed.empty()) {
    candidates.push_back(installed + "/relief/" + kImageModuleName);
  }
  return candidates;
}

const ImageModule* LoadImageModule(std::string* error) {
  static std::once_flag once;
  static ImageModule module;
  static bool loaded = false;
  static std::string failure;
  std::call_once(once, [] {
    const std::vector<std::string> candidates = ImageModuleCandidates();
    std::string looked;
    for (const std::string& path : candidates) {
      looked += (looked.empty() ? "" : ", ") + path;
      if (!IsFile(path)) continue;
      void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (handle == nullptr) {
        const char* why = ::dlerror();
        failure = "cannot load the image module " + path + ": " +
                  (why ? why : "unknown error");
        return;
      }
      auto abi = reinterpret_cast<relief_image_abi_fn>(
          ::dlsym(handle, RELIEF_IMAGE_ABI_SYMBOL));
      if (abi == nullptr || abi() != RELIEF_IMAGE_MODULE_ABI_VERSION) {
        failure = "the image module " + path +
                  " is of another version than this relief (reinstall it)";
        return;
      }
      module.open = reinterpret_cast<relief_image_open_fn>(
          ::dlsym(handle, RELIEF_IMAGE_OPEN_SYMBOL));
      module.read = reinterpret_cast<relief_image_read_fn>(
          ::dlsym(handle, RELIEF_IMAGE_READ_SYMBOL));
      module.close = reinterpret_cast<relief_image_close_fn>(
          ::dlsym(handle, RELIEF_IMAGE_CLOSE_SYMBOL));
      module.writer = reinterpret_cast<relief_image_writer_fn>(
          ::dlsym(handle, RELIEF_IMAGE_WRITER_SYMBOL));
      module.write = reinterpret_cast<relief_image_write_fn>(
          ::dlsym(handle, RELIEF_IMAGE_WRITE_SYMBOL));
      if (!module.open || !module.read || !module.close || !module.writer ||
          !module.write) {
        failure = "the image module " + path + " lacks a function";
        return;
      }
      module.path = path;
      loaded = true;
      return;
    }
    failure = std::string("this format needs the image module ") +
              kImageModuleName + " (OpenImageIO), which is not installed " +
              "(looked for " + looked +
              "; set RELIEF_IMAGE_MODULE to its path)";
  });
  if (!loaded) {
    *error = failure;
    return nullptr;
  }
  return &module;
}

}  // namespace relief::stimuli::internal
