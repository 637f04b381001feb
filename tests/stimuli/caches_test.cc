// The caches as objects: bounded, clearable, independent, and keyed so that
// a file rewritten under the same path is read again.
#include "relief/stimuli/caches.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "relief/stimuli/mesh.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/tables.h"
#include "relief/stimuli/texture.h"
#include "tests/stimuli/test_util.h"

namespace relief::stimuli {
namespace {

using relief::testing::TempDir;
using relief::testing::WriteTestImage;

// A 2 x 2 8-bit gray PNG of `value` everywhere.
void WriteFlat(const std::string& path, double value) {
  WriteTestImage(path, 2, 2, 1, std::vector<double>(4, value), "uint8");
}

// Moves the file's modification time by `seconds`, so that a rewrite is
// seen even on a file system with coarse time stamps.
void Touch(const std::string& path, int seconds) {
  namespace fs = std::filesystem;
  fs::last_write_time(
      path, fs::last_write_time(path) + std::chrono::seconds(seconds));
}

TexturePtr Load(const std::string& source, Caches* caches) {
  TextureLoadOptions options;
  options.caches = caches;
  std::string error;
  TexturePtr t = LoadTexture(source, options, &error);
  EXPECT_TRUE(t) << error;
  return t;
}

TEST(BoundedCacheTest, EvictsTheLeastRecentlyUsed) {
  BoundedCache<int, int> cache(2);
  cache.Insert(1, 10);
  cache.Insert(2, 20);
  EXPECT_EQ(cache.Find(1), 10);  // 2 is now the least recently used
  cache.Insert(3, 30);
  EXPECT_EQ(cache.size(), 2u);
  EXPECT_FALSE(cache.Find(2));
  EXPECT_EQ(cache.Find(1), 10);
  EXPECT_EQ(cache.Find(3), 30);
  bool inserted = true;
  EXPECT_EQ(cache.Insert(3, 99, &inserted), 30);  // the kept value wins
  EXPECT_FALSE(inserted);
  cache.set_capacity(1);
  EXPECT_EQ(cache.size(), 1u);
  EXPECT_EQ(cache.Find(3), 30);
  cache.Clear();
  EXPECT_EQ(cache.size(), 0u);
  EXPECT_FALSE(cache.Find(3));
  BoundedCache<int, int> none(0);
  EXPECT_EQ(none.Insert(1, 10), 10);
  EXPECT_EQ(none.size(), 0u);
}

TEST(TextureCacheTest, ARewrittenFileIsReadAgain) {
  TempDir dir;
  const std::string path = dir.File("t.png");
  WriteFlat(path, 0.2);
  Caches own;
  for (Caches* caches : {static_cast<Caches*>(nullptr), &own}) {
    const TexturePtr first = Load(path, caches);
    ASSERT_TRUE(first);
    EXPECT_EQ(Load(path, caches), first);  // unchanged: from the cache
    WriteFlat(path, 0.8);
    Touch(path, 2);
    const TexturePtr second = Load(path, caches);
    ASSERT_TRUE(second);
    EXPECT_NE(second, first);
    EXPECT_EQ(second->gray()[0], std::round(0.8 * 255) / 255);
    EXPECT_EQ(first->gray()[0], std::round(0.2 * 255) / 255);
    WriteFlat(path, 0.2);  // for the next round
    Touch(path, 4);
  }
}

TEST(TextureCacheTest, BoundedClearedAndIndependent) {
  TempDir dir;
  CacheCapacities capacities;
  capacities.textures = 2;
  Caches a(capacities), b;
  std::vector<std::string> paths;
  for (int i = 0; i < 3; ++i) {
    std::string name = std::to_string(i);
    name += ".png";
    paths.push_back(dir.File(name));
    WriteFlat(paths.back(), 0.1 * (i + 1));
  }
  const TexturePtr t0 = Load(paths[0], &a);
  Load(paths[1], &a);
  Load(paths[2], &a);  // evicts t0, the least recently used
  EXPECT_EQ(a.textures().size(), 2u);
  EXPECT_EQ(a.textures().capacity(), 2u);
  EXPECT_NE(Load(paths[0], &a), t0);  // read again
  EXPECT_EQ(Load(paths[2], &a), Load(paths[2], &a));

  // Two caches never share entries.
  EXPECT_EQ(b.textures().size(), 0u);
  const TexturePtr in_b = Load(paths[2], &b);
  EXPECT_NE(in_b, Load(paths[2], &a));
  EXPECT_EQ(b.textures().size(), 1u);

  a.Clear();
  EXPECT_EQ(a.textures().size(), 0u);
  EXPECT_EQ(b.textures().size(), 1u);
  EXPECT_EQ(Load(paths[2], &b), in_b);
}

TEST(TableCacheTest, OwnCacheBoundedAndCleared) {
  std::string error;
  const TexturePtr texture = Texture::FromGray("g", 2, 2, {0.1, 0.4, 0.6, 0.9},
                                               SampleFormat::kFloat, &error);
  ASSERT_TRUE(texture) << error;
  Caches caches(CacheCapacities{.tables = 1});
  ShadingParams p;
  const auto first = GetShadingTables(texture, p, &caches.tables());
  EXPECT_EQ(GetShadingTables(texture, p, &caches.tables()), first);
  EXPECT_NE(GetShadingTables(texture, p), first);  // the default cache's own
  ShadingParams q = p;
  q.s = 0.5;
  GetShadingTables(texture, q, &caches.tables());  // evicts p's
  EXPECT_EQ(caches.tables().size(), 1u);
  EXPECT_NE(GetShadingTables(texture, p, &caches.tables()), first);
  caches.Clear();
  EXPECT_EQ(caches.tables().size(), 0u);
}

TEST(MeshCacheTest, RendererUsesItsCaches) {
  TempDir dir;
  const std::string path = dir.File("m.obj");
  {
    std::ofstream out(path);
    out << "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n";
  }
  Caches caches;
  std::string error;
  const auto mesh =
      LoadObjMesh(path, &error, kMaxObjTriangles, true, &caches.meshes());
  ASSERT_TRUE(mesh) << error;
  EXPECT_EQ(LoadObjMesh(path, &error, kMaxObjTriangles, true, &caches.meshes()),
            mesh);
  {
    std::ofstream out(path);
    out << "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n";
  }
  Touch(path, 2);
  const auto edited =
      LoadObjMesh(path, &error, kMaxObjTriangles, true, &caches.meshes());
  ASSERT_TRUE(edited) << error;
  EXPECT_EQ(edited->indices.size(), 6u);

  // A renderer given caches keeps its meshes and tables there.
  Caches own;
  Renderer renderer(&own);
  RenderOptions o;
  o.scene.object = ObjectKind::kMesh;
  o.scene.mesh_path = path;
  o.scene.width = o.scene.height = 8;
  const TexturePtr texture = Texture::FromGray("g", 2, 2, {0.1, 0.4, 0.6, 0.9},
                                               SampleFormat::kFloat, &error);
  ASSERT_TRUE(texture) << error;
  RenderResult result;
  ASSERT_TRUE(renderer.Render(texture, o, &result, &error)) << error;
  EXPECT_EQ(own.meshes().size(), 1u);
  EXPECT_EQ(own.tables().size(), 1u);
}

}  // namespace
}  // namespace relief::stimuli
