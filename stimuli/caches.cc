#include "relief/stimuli/caches.h"

#include <sys/stat.h>

namespace relief::stimuli {

Caches::Caches(const CacheCapacities& capacities)
    : textures_(capacities.textures),
      tables_(capacities.tables),
      meshes_(capacities.meshes),
      surfaces_(capacities.surfaces),
      references_(capacities.references) {}

Caches& Caches::Default() {
  static Caches* const caches = new Caches();  // never destroyed
  return *caches;
}

void Caches::Clear() {
  textures_.Clear();
  tables_.Clear();
  meshes_.Clear();
  surfaces_.Clear();
  references_.Clear();
}

std::optional<std::string> FileStamp(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return std::nullopt;
  return std::to_string(st.st_size) + ':' + std::to_string(st.st_mtim.tv_sec) +
         '.' + std::to_string(st.st_mtim.tv_nsec) + ':' +
         std::to_string(st.st_ino);
}

}  // namespace relief::stimuli
