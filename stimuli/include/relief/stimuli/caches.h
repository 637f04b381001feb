// The caches of loaded and derived data, as objects a caller owns.
//
// Loading a texture or a mesh, building shading tables and rendering the
// rough-surface reference are costly and their results are reused across
// renders. Each kind is kept in a BoundedCache: thread-safe, at most
// `capacity` entries, the least recently used evicted first, emptied by
// Clear(). A Caches object holds one of each. Caches::Default() is the
// process-wide instance that every function uses unless the caller passes
// its own (TextureLoadOptions::cache, GetShadingTables' `cache`,
// LoadObjMesh's `cache`, Renderer's constructor, the protocols'
// StimulusRendererOptions::caches); two Caches never share entries.
//
// Files are keyed by path plus size and modification time (and inode), so
// a file rewritten under the same path is read again.
#ifndef RELIEF_STIMULI_CACHES_H_
#define RELIEF_STIMULI_CACHES_H_

#include <cstddef>
#include <cstdint>
#include <future>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <tuple>
#include <utility>

namespace relief::stimuli {

class Texture;
struct ShadingTables;
struct Mesh;
class HeightField;
struct ReferenceResult;

/// A thread-safe map of at most capacity() entries; inserting beyond it
/// evicts the least recently used entry (found or inserted). Capacity 0
/// keeps nothing. Values are copied out (use shared pointers).
template <typename Key, typename Value>
class BoundedCache {
 public:
  explicit BoundedCache(size_t capacity) : capacity_(capacity) {}
  BoundedCache(const BoundedCache&) = delete;
  BoundedCache& operator=(const BoundedCache&) = delete;

  /// The value of `key`, now the most recently used; nullopt if absent.
  std::optional<Value> Find(const Key& key) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = index_.find(key);
    if (it == index_.end()) return std::nullopt;
    order_.splice(order_.begin(), order_, it->second);
    return it->second->second;
  }

  /// The value kept for `key`: the existing one, or `value` now inserted
  /// (evicting as needed). `inserted` (optional) says which.
  Value Insert(const Key& key, Value value, bool* inserted = nullptr) {
    std::lock_guard<std::mutex> lock(mutex_);
    return InsertLocked(
        key, [&] { return std::move(value); }, inserted);
  }

  /// As Insert, with the value made by `make()` (under the cache's lock, so
  /// keep it cheap) only when `key` is absent: one caller of many
  /// concurrent ones makes it.
  template <typename Make>
  Value FindOrInsert(const Key& key, Make make, bool* inserted) {
    std::lock_guard<std::mutex> lock(mutex_);
    return InsertLocked(key, make, inserted);
  }

  /// Removes `key`; false if it was absent.
  bool Erase(const Key& key) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = index_.find(key);
    if (it == index_.end()) return false;
    order_.erase(it->second);
    index_.erase(it);
    return true;
  }

  /// Removes every entry.
  void Clear() {
    std::lock_guard<std::mutex> lock(mutex_);
    index_.clear();
    order_.clear();
  }

  size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return index_.size();
  }
  size_t capacity() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return capacity_;
  }
  /// Changes the bound, evicting the least recently used entries over it.
  void set_capacity(size_t capacity) {
    std::lock_guard<std::mutex> lock(mutex_);
    capacity_ = capacity;
    EvictLocked();
  }

 private:
  using Order = std::list<std::pair<Key, Value>>;  // most recent first

  template <typename Make>
  Value InsertLocked(const Key& key, Make&& make, bool* inserted) {
    auto it = index_.find(key);
    if (it != index_.end()) {
      order_.splice(order_.begin(), order_, it->second);
      if (inserted) *inserted = false;
      return it->second->second;
    }
    if (inserted) *inserted = true;
    Value value = make();
    if (capacity_ == 0) return value;
    order_.emplace_front(key, value);
    index_.emplace(key, order_.begin());
    EvictLocked();
    return value;
  }

  void EvictLocked() {
    while (index_.size() > capacity_) {
      index_.erase(order_.back().first);
      order_.pop_back();
    }
  }

  mutable std::mutex mutex_;
  size_t capacity_;
  Order order_;
  std::map<Key, typename Order::iterator> index_;
};

/// Loaded textures, keyed by source and load options (and, for files, the
/// file's size, modification time and inode).
using TextureCache = BoundedCache<std::string, std::shared_ptr<const Texture>>;
/// Shading tables, keyed by texture id and the parameters a mode depends
/// on; an entry is a future so that concurrent callers build a table once.
using TableKey = std::tuple<uint64_t, int, double, int, int, double, double>;
using TableCache =
    BoundedCache<TableKey,
                 std::shared_future<std::shared_ptr<const ShadingTables>>>;
/// OBJ meshes, keyed by path, the file's size, time and inode, and the
/// triangle limit they were read under.
using MeshCache = BoundedCache<std::string, std::shared_ptr<const Mesh>>;
/// Rough-surface height fields, keyed by (preset, seed).
using SurfaceCache =
    BoundedCache<std::pair<int, uint64_t>, std::shared_ptr<const HeightField>>;
/// Reference renders, keyed by (preset, seed, theta_deg, phi_deg).
using ReferenceCache = BoundedCache<std::tuple<int, uint64_t, double, double>,
                                    std::shared_ptr<const ReferenceResult>>;

/// The bounds of a Caches object, in entries.
struct CacheCapacities {
  size_t textures = 256;
  size_t tables = 32;
  size_t meshes = 64;
  size_t surfaces = 8;
  size_t references = 256;
};

/// One cache of each kind. Thread-safe; not copyable.
class Caches {
 public:
  explicit Caches(const CacheCapacities& capacities = {});
  Caches(const Caches&) = delete;
  Caches& operator=(const Caches&) = delete;

  /// The process-wide instance used when a caller passes none.
  static Caches& Default();
  /// `caches`, or Default() when it is null.
  static Caches& Or(Caches* caches) { return caches ? *caches : Default(); }

  TextureCache& textures() { return textures_; }
  TableCache& tables() { return tables_; }
  MeshCache& meshes() { return meshes_; }
  SurfaceCache& surfaces() { return surfaces_; }
  ReferenceCache& references() { return references_; }

  /// Empties every cache (the capacities stay).
  void Clear();

 private:
  TextureCache textures_;
  TableCache tables_;
  MeshCache meshes_;
  SurfaceCache surfaces_;
  ReferenceCache references_;
};

/// "SIZE:MTIME_NS:INODE" of the file at `path`, or nullopt if it cannot be
/// stat'ed: the part of a cache key that changes when the file does.
std::optional<std::string> FileStamp(const std::string& path);

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_CACHES_H_
