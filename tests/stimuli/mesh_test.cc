// OBJ reading (relief/stimuli/mesh.h): bounded input, checked numbers and
// indices, material files, and triangulation in O(n) for convex faces.
#include "relief/stimuli/mesh.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <string>

#include "tests/stimuli/test_util.h"

namespace relief::stimuli {
namespace {

class ObjTest : public ::testing::Test {
 protected:
  // Writes `text` to a new file NAME in the test's folder; returns its path.
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = dir_.File(name);
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }
  // The error of loading `path` ("" if it loads).
  std::string ErrorOf(const std::string& path,
                      size_t max_triangles = kMaxObjTriangles) {
    std::string error;
    const auto mesh = LoadObjMesh(path, &error, max_triangles);
    if (mesh) return "";
    EXPECT_FALSE(error.empty());
    EXPECT_EQ(error.find('\n'), std::string::npos) << error;
    return error;
  }
  relief::testing::TempDir dir_;
};

constexpr char kTriangle[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

// The polygon of `n` vertices on the unit circle (every other one pulled in
// to `inner` when that is below 1: a star), as one face.
std::string Polygon(int n, double inner = 1) {
  std::string text;
  char line[96];
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n, r = i % 2 ? inner : 1;
    std::snprintf(line, sizeof(line), "v %.9f %.9f 0\n", r * std::cos(a),
                  r * std::sin(a));
    text += line;
  }
  text += "f";
  for (int i = 1; i <= n; ++i) {
    text += ' ';
    text += std::to_string(i);
  }
  return text + "\n";
}

// The summed absolute area of the mesh's triangles in the xy plane, and
// whether they all face one way.
double AbsoluteArea(const Mesh& mesh, bool* one_way) {
  double total = 0;
  int positive = 0, negative = 0;
  for (size_t i = 0; i < mesh.indices.size(); i += 3) {
    const glm::vec3 a = mesh.positions[mesh.indices[i]];
    const glm::vec3 b = mesh.positions[mesh.indices[i + 1]];
    const glm::vec3 c = mesh.positions[mesh.indices[i + 2]];
    const double area = 0.5 * ((double(b.x) - a.x) * (double(c.y) - a.y) -
                               (double(b.y) - a.y) * (double(c.x) - a.x));
    total += std::abs(area);
    if (area > 1e-12) ++positive;
    if (area < -1e-12) ++negative;
  }
  *one_way = positive == 0 || negative == 0;
  return total;
}

TEST_F(ObjTest, NumbersMustBeFiniteAndIndicesInRange) {
  const struct {
    std::string text;
    std::string error;
  } cases[] = {
      {"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
       ":1: 'nan' is not a finite coordinate"},
      {"v 0 0 0\nv 1 -inf 0\nv 0 1 0\nf 1 2 3\n",
       ":2: '-inf' is not a finite coordinate"},
      {"v 0 0 0\nv 1 1e39 0\nv 0 1 0\nf 1 2 3\n",
       ":2: '1e39' is not a finite coordinate"},
      {"v 0 0 0\nv 1 1e999 0\nv 0 1 0\nf 1 2 3\n",
       ":2: '1e999' is out of range"},
      {"v 0 0 x\n", ":1: 'x' is not a number"},
      {"v 0 0\n", ":1: 'v' takes 3 to 6 numbers, got 2"},
      {"vn 0 0 1 0\n", ":1: 'vn' takes 3 numbers, got 4"},
      {std::string(kTriangle) + "vt nan 0\n", ":4: 'nan' is not a finite"},
      {std::string(kTriangle) + "f 1 2 100000000000000000000\n",
       ":4: face refers to vertex '100000000000000000000' of 3 defined so far"},
      {std::string(kTriangle) + "f 1 2 4\n",
       ":4: face refers to vertex '4' of 3"},
      {std::string(kTriangle) + "f 0 1 2\n",
       ":4: face refers to vertex '0' of 3"},
      {std::string(kTriangle) + "f -4 1 2\n", ":4: face refers to vertex '-4'"},
      {std::string(kTriangle) + "f 1/1 2/1 3/1\n",
       ":4: face refers to texture coordinate '1' of 0"},
      {std::string(kTriangle) + "f 1//9 2//9 3//9\n",
       ":4: face refers to normal '9' of 0"},
      {std::string(kTriangle) + "f 1 2 3x\n", ":4: face index '3x' is not an"},
      {kTriangle, ": the OBJ file has no faces"},
      {std::string(kTriangle) + "f 1 2\nl 1 2\np 3\n",
       ": the OBJ file has no faces"},
  };
  int i = 0;
  for (const auto& c : cases) {
    const std::string path =
        Write("case" + std::to_string(i++) + ".obj", c.text);
    const std::string error = ErrorOf(path);
    EXPECT_EQ(error.rfind(path + c.error, 0), 0u) << c.text << "\n" << error;
  }
  // What is valid stays valid: negative indices, v/vt/vn corners, comments,
  // CRLF line ends, optional w and vertex colours, statements shaping no
  // triangle.
  const std::string ok = Write(
      "ok.obj",
      "# a comment\r\nv 0 0 0 1\r\nv 1 0 0 0.5 0.5 0.5\nv 0 1 0\nvt 0 0\nvt 1\n"
      "vt 0 1 0\nvn 0 0 1\no x\ng y\ns off\nusemtl m\nf -3/1/1 -2/2/1 -1/3/1 "
      "# end\n");
  std::string error;
  const auto mesh = LoadObjMesh(ok, &error);
  ASSERT_NE(mesh, nullptr) << error;
  EXPECT_EQ(mesh->indices.size(), 3u);
  EXPECT_TRUE(mesh->has_file_uvs);
  EXPECT_EQ(mesh->uvs[1], glm::vec2(1, 0));
}

TEST_F(ObjTest, OnlyBoundedRegularFilesAreRead) {
  const std::string fifo = dir_.File("fifo.obj");
  ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
  EXPECT_NE(ErrorOf(fifo).find("not a regular file"), std::string::npos);
  EXPECT_NE(ErrorOf("/dev/zero").find("not a regular file"), std::string::npos);
  EXPECT_NE(ErrorOf(dir_.path().string()).find("is a folder"),
            std::string::npos);
  EXPECT_NE(ErrorOf(dir_.File("none.obj")).find("none.obj: no such file"),
            std::string::npos);
  // A sparse file one byte over the limit is refused before it is read.
  const std::string big = Write("big.obj", "");
  ASSERT_EQ(truncate(big.c_str(), kMaxObjFileBytes + 1), 0);
  EXPECT_NE(ErrorOf(big).find("larger than the limit"), std::string::npos);
}

TEST_F(ObjTest, MaterialFilesMustBeRegularAndBounded) {
  const std::string mtl_fifo = dir_.File("fifo.mtl");
  ASSERT_EQ(mkfifo(mtl_fifo.c_str(), 0644), 0);
  Write("ok.mtl", "newmtl m\nKd 1 1 1\n");
  const std::string big = Write("big.mtl", "");
  ASSERT_EQ(truncate(big.c_str(), kMaxMaterialBytes + 1), 0);
  const struct {
    std::string mtllib;
    std::string error;  // "" when it loads
  } cases[] = {
      {"mtllib /dev/zero",
       ":1: mtllib: material file /dev/zero: not a regular"},
      {"mtllib fifo.mtl", "fifo.mtl: not a regular file"},
      {"mtllib ok.mtl big.mtl", "big.mtl: larger than the limit"},
      {"mtllib " + dir_.path().string(), ": is a folder"},
      {"mtllib ok.mtl", ""},
      {"mtllib missing.mtl", ""},  // as other readers: the default material
  };
  int i = 0;
  for (const auto& c : cases) {
    std::string name = "m";
    name += std::to_string(i++);
    const std::string path =
        Write(name + ".obj", c.mtllib + "\n" + kTriangle + "f 1 2 3\n");
    const std::string error = ErrorOf(path);
    if (c.error.empty()) {
      EXPECT_EQ(error, "") << c.mtllib;
    } else {
      EXPECT_NE(error.find(c.error), std::string::npos)
          << c.mtllib << ": " << error;
    }
  }
}

TEST_F(ObjTest, HugeConvexFacesAreFannedInLinearTime) {
  // 200,000 vertices on a circle, stored as floats (so locally they
  // zig-zag by a rounding error): ear clipping took minutes.
  const int n = 200000;
  std::string error;
  const auto mesh = LoadObjMesh(Write("disc.obj", Polygon(n)), &error);
  ASSERT_NE(mesh, nullptr) << error;
  EXPECT_EQ(mesh->indices.size(), 3u * (n - 2));
  bool one_way = false;
  // Scaled to radius 0.9: the triangles tile the disc without overlap.
  const double area = AbsoluteArea(*mesh, &one_way);
  EXPECT_NEAR(area, M_PI * 0.81, 1e-4);
  // Quadrilaterals keep their split along the shorter diagonal.
  const auto quad = LoadObjMesh(Write("quad.obj",
                                      "v 0 0 0\nv 3 0 0\nv 3 1 0\nv 0 1 0\n"
                                      "v 0 0 1\nf 1 2 3 4\n"),
                                &error);
  ASSERT_NE(quad, nullptr) << error;
  EXPECT_EQ(quad->indices.size(), 6u);
}

// A sliver (at the centre of the bounding box, so that centring keeps its
// 3e-21) whose cross product is about 1e-21: its square falls among a
// float's denormals, and a float length once gave normals that were not
// unit length.
TEST_F(ObjTest, NormalsOfSliversAreUnitLength) {
  std::string error;
  const auto mesh =
      LoadObjMesh(Write("sliver.obj",
                        "v -1 0 0\nv 1 0 0\nv 0 3e-21 0\nv -1 -1 1\nv 1 -1 1\n"
                        "v 0 1 -1\nf 1 2 3\nf 4 5 6\n"),
                  &error);
  ASSERT_NE(mesh, nullptr) << error;
  ASSERT_EQ(mesh->normals.size(), 6u);
  for (const glm::vec3& n : mesh->normals) {
    EXPECT_NEAR(
        std::sqrt(double(n.x) * n.x + double(n.y) * n.y + double(n.z) * n.z),
        1.0, 1e-5)
        << n.x << " " << n.y << " " << n.z;
  }
}

TEST_F(ObjTest, NonConvexFacesAreEarClippedUpToTheirLimit) {
  std::string error;
  // An L-shaped hexagon whose fan from vertex 0 would leave the polygon.
  const auto l_shape = LoadObjMesh(
      Write("l.obj",
            "v 2 1 0\nv 2 2 0\nv 0 2 0\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3 4 "
            "5 6\n"),
      &error);
  ASSERT_NE(l_shape, nullptr) << error;
  bool one_way = false;
  const double l_area = AbsoluteArea(*l_shape, &one_way);
  EXPECT_TRUE(one_way);
  EXPECT_EQ(l_shape->indices.size(), 3u * 4);
  // Area 3 in file units; scaled so that the bounding box's half-diagonal
  // (sqrt 2) becomes 0.9.
  EXPECT_NEAR(l_area, 3 * 0.81 / 2, 1e-5);
  // A star of 4000 vertices: n - 2 triangles that tile it exactly.
  const int n = 4000;
  const auto star = LoadObjMesh(Write("star.obj", Polygon(n, 0.5)), &error);
  ASSERT_NE(star, nullptr) << error;
  EXPECT_EQ(star->indices.size(), 3u * (n - 2));
  const double star_area = AbsoluteArea(*star, &one_way);
  EXPECT_TRUE(one_way);
  // Each of the n spikes is a triangle of the circle's centre and three
  // consecutive vertices: area n/2 * r_outer * r_inner * sin(2 pi / n).
  const double want = n / 2.0 * 1 * 0.5 * std::sin(2 * M_PI / n) * 0.81;
  EXPECT_NEAR(star_area, want, 1e-4 * want);
  // Above the limit: a refusal that says why.
  const std::string big = Write("big_star.obj", Polygon(2 * 4096 + 2, 0.5));
  EXPECT_NE(ErrorOf(big).find(":8195: a face of 8194 vertices that is not "
                              "convex; faces that are not convex may have at "
                              "most 4096 vertices"),
            std::string::npos)
      << ErrorOf(big);
}

TEST_F(ObjTest, TooManyTrianglesIsTheReasonGiven) {
  // One face of 21 million vertices used to be reported as "no faces".
  std::string face = std::string(kTriangle) + "f";
  for (int i = 0; i < 2000; ++i) face += " 1 2 3";
  const std::string path = Write("many.obj", face + "\n");
  EXPECT_NE(ErrorOf(path, 100).find(
                ":4: more than 100 triangles (the limit); this face alone "
                "has more than"),
            std::string::npos)
      << ErrorOf(path, 100);
  std::string many = kTriangle;
  for (int i = 0; i < 101; ++i) many += "f 1 2 3\n";
  const std::string error = ErrorOf(Write("many2.obj", many), 100);
  EXPECT_NE(error.find(":104: more than 100 triangles (the limit)"),
            std::string::npos)
      << error;
}

}  // namespace
}  // namespace relief::stimuli
