#include <cmath>
#include <fstream>
#include <map>
#include <set>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/math.h"
#include "core/random.h"
#include "core/text.h"
#include "support/support.h"

namespace fs = std::filesystem;
using namespace scatree;
using scatree::test::ScratchTest;

TEST(Hash, DifferentInputsDifferAndLengthsArePrefixed) {
  Hasher a, b, c;
  a.add(std::string_view("ab")).add(std::string_view("c"));
  b.add(std::string_view("a")).add(std::string_view("bc"));
  c.add(std::string_view("ab")).add(std::string_view("c"));
  EXPECT_NE(a.digest(), b.digest());
  EXPECT_EQ(a.digest(), c.digest());
  EXPECT_EQ(a.digest().hex().size(), 32u);
  EXPECT_NE(hash_bytes("x"), hash_bytes("y"));
}

class HashFile : public ScratchTest {};
TEST_F(HashFile, MatchesHashOfContentAndNamesMissingFile) {
  std::string content(3 << 20, 'q');  // larger than one read buffer
  content[12345] = 'z';
  test::write_text(dir_ / "f.bin", content);
  EXPECT_EQ(hash_file(dir_ / "f.bin"), hash_bytes(content));
  try {
    hash_file(dir_ / "missing.obj");
    FAIL();
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.obj"), std::string::npos);
    EXPECT_EQ(e.exit_code(), 1);
  }
}

class Atomic : public ScratchTest {};
TEST_F(Atomic, CommitRenamesAndNothingIsLeftWithoutCommit) {
  {
    AtomicFile file(dir_ / "sub" / "a.obj");
    EXPECT_EQ(file.temporary_path().extension(), ".obj");
    std::ofstream(file.temporary_path()) << "hello";
    EXPECT_FALSE(fs::exists(dir_ / "sub" / "a.obj"));
    file.commit();
  }
  EXPECT_EQ(test::read_text(dir_ / "sub" / "a.obj"), "hello");
  {
    AtomicFile file(dir_ / "b.obj");
    std::ofstream(file.temporary_path()) << "half";
  }
  EXPECT_FALSE(fs::exists(dir_ / "b.obj"));
  EXPECT_TRUE(test::temporary_files(dir_).empty());
  // An existing file is replaced only on commit.
  write_file_atomically(dir_ / "c.txt", "one");
  {
    AtomicFile file(dir_ / "c.txt");
    std::ofstream(file.temporary_path()) << "two";
  }
  EXPECT_EQ(test::read_text(dir_ / "c.txt"), "one");
}

TEST(Random, SameKeySameNumbersAndNamesSeparateStreams) {
  RandomStream a(7, "tree/wobble"), b(7, "tree/wobble"), c(7, "other/wobble"), d(8, "tree/wobble");
  for (int i = 0; i < 100; ++i) {
    const auto x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    EXPECT_NE(x, c.next_u64());
    EXPECT_NE(x, d.next_u64());
  }
}

TEST(Random, UniformIsInRangeWithTheRightMoments) {
  RandomStream r(1, "moments");
  const int n = 200000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum2 += u * u;
  }
  EXPECT_NEAR(sum / n, 0.5, 0.005);
  EXPECT_NEAR(sum2 / n - (sum / n) * (sum / n), 1.0 / 12.0, 0.002);
}

TEST(Random, UniformIntCoversItsRangeEvenly) {
  RandomStream r(3, "dice");
  std::map<std::uint64_t, int> counts;
  const int n = 60000;
  for (int i = 0; i < n; ++i) counts[r.uniform_int(6)]++;
  ASSERT_EQ(counts.size(), 6u);
  double chi2 = 0;
  for (const auto& [face, count] : counts) {
    EXPECT_LT(face, 6u);
    chi2 += std::pow(count - n / 6.0, 2) / (n / 6.0);
  }
  EXPECT_LT(chi2, 20.5);  // p = 0.001 for 5 degrees of freedom
}

TEST(Text, NumbersReadBackExactly) {
  EXPECT_EQ(format_number(1.0), "1");
  EXPECT_EQ(format_number(-3.0), "-3");
  EXPECT_EQ(format_number(0.05), "0.05");
  EXPECT_EQ(format_number(1e6), "1000000");
  for (double v : {0.1, 1.0 / 3.0, 2.5e-7, 123456.789, -0.0001}) {
    EXPECT_EQ(std::stod(format_number(v)), v);
  }
}

TEST(Math, ComposeTransformScalesRotatesThenTranslatesAboutThePivot) {
  const Mat44d m = compose_transform(Vec3d(10, 0, 0), Vec3d(0, 0, 90), Vec3d(2, 2, 2), Vec3d(1, 0, 0));
  Vec3d out;
  // (2,0,0): about pivot (1,0,0) -> (1,0,0) -> scaled (2,0,0) -> rotated 90 about Z (0,2,0)
  // -> back (1,2,0) -> translated (11,2,0).
  m.multVecMatrix(Vec3d(2, 0, 0), out);
  EXPECT_NEAR(out.x, 11, 1e-12);
  EXPECT_NEAR(out.y, 2, 1e-12);
  EXPECT_NEAR(out.z, 0, 1e-12);
}

TEST(Errors, PrefixNamesFileLineNodeTypeAndParameter) {
  Where where{"tree.json", 14, "tree", "sca_grow", "segment_length"};
  EXPECT_EQ(where.prefix(), "tree.json:14: node 'tree' (sca_grow): parameter 'segment_length': ");
  EXPECT_EQ(GraphError("x").exit_code(), 2);
  EXPECT_EQ(RuntimeError("x").exit_code(), 1);
  EXPECT_EQ(Interrupted().exit_code(), 130);
}
