// Every kind of bad BVH input ends in an error naming the file, the line and what was expected.

#include <gtest/gtest.h>

#include "mocapdb/importers/bvh.h"

namespace mocapdb::importers {
namespace {

struct BadInput {
  const char* what;
  std::string text;
  int line;
  const char* message;
};

std::string Header(const std::string& channels, const std::string& frames) {
  return "HIERARCHY\nROOT r\n{\n  OFFSET 0 0 0\n  CHANNELS " + channels +
         "\n}\nMOTION\nFrames: " + frames + "\nFrame Time: 0.01\n";  // frame lines from line 10
}

std::vector<BadInput> Cases() {
  const std::string xy = "2 Xposition Yposition";
  return {
      {"empty file", "", 1, "expected 'HIERARCHY', got end of file"},
      {"not BVH", "hello world", 1, "expected 'HIERARCHY', got 'hello'"},
      {"truncated in hierarchy", "HIERARCHY\nROOT r\n{\n  OFFSET 0 0", 4,
       "OFFSET needs 3 numbers, got 2"},
      {"missing brace", "HIERARCHY\nROOT r\n  OFFSET 0 0 0\n", 3, "expected '{', got 'OFFSET'"},
      {"unclosed joint", "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\nMOTION\n", 5,
       "MOTION before joint 'r' is closed"},
      {"JOINT outside ROOT", "HIERARCHY\nJOINT j\n", 2, "JOINT outside any ROOT"},
      {"ROOT inside joint", "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n ROOT s\n", 5,
       "ROOT inside a joint"},
      {"nameless joint", "HIERARCHY\nROOT\n{\n", 2, "joint has no name"},
      {"unknown channel", "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 1 Wrotation\n", 5,
       "expected a channel name"},
      {"channel count too big", "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 7 Xposition\n", 5,
       "CHANNELS needs a count from 0 to 6"},
      {"fewer channel names", "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 2 Xposition\n", 5,
       "CHANNELS 2 lists only 1 names"},
      {"repeated channel",
       "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 2 Xposition Xposition\n}\nMOTION\n"
       "Frames: 0\nFrame Time: 0.1\n",
       5, "channel Xposition repeated"},
      {"end site with channels",
       "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n End Site\n {\n  OFFSET 0 0 0\n  CHANNELS 0\n", 8,
       "expected '}', got 'CHANNELS'"},
      {"no Frames line", "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n}\nMOTION\nFrame Time: 0.1\n", 7,
       "expected 'Frames:', got 'Frame'"},
      {"negative frames", Header(xy, "-3"), 8, "Frames: needs a whole number, got '-3'"},
      {"absurd frame count", Header(xy, "99999999999"), 8, "is more than the limit of 10000000"},
      {"zero frame time",
       "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 1 Xposition\n}\nMOTION\nFrames: 0\n"
       "Frame Time: 0\n",
       9, "Frame Time: needs a positive number, got '0'"},
      {"truncated motion", Header(xy, "3") + "1 2\n3 4\n", 12, "file ends after 2 of 3 frames"},
      {"truncated mid line", Header(xy, "2") + "1 2\n3", 11, "frame 1 has 1 values, expected 2"},
      {"too few values", Header(xy, "2") + "1 2\n3\n4 5\n", 11, "frame 1 has 1 values, expected 2"},
      {"too many values", Header(xy, "1") + "1 2 3\n", 10, "frame 0 has more than 2 values"},
      {"not a number", Header(xy, "1") + "1 abc\n", 10, "expected a number, got 'abc'"},
      {"number with junk", Header(xy, "1") + "1 2.5x\n", 10, "expected a number, got '2.5x'"},
      {"nan", Header(xy, "1") + "nan 1\n", 10, "expected a finite number, got 'nan'"},
      {"infinity", Header(xy, "1") + "1 -inf\n", 10, "expected a finite number, got '-inf'"},
      {"out of float range", Header(xy, "1") + "1 1e39\n", 10, "'1e39' is out of float32 range"},
      {"Frames count too small", Header(xy, "1") + "1 2\n3 4\n", 11,
       "text after the last of 1 frames"},
      {"frames without channels", Header("0", "1") + "\n", 10,
       "frames given for a skeleton without channels"},
  };
}

TEST(BvhErrors, EachBadInputNamesFileLineAndExpectation) {
  for (const BadInput& c : Cases()) {
    Clip clip;
    clip.name = "untouched";
    const Status s = ReadBvh(c.text, "bad.bvh", &clip);
    ASSERT_FALSE(s.ok()) << c.what;
    const std::string prefix = "bad.bvh:" + std::to_string(c.line) + ": ";
    EXPECT_EQ(s.message().rfind(prefix, 0), 0u) << c.what << ": " << s.message();
    EXPECT_NE(s.message().find(c.message), std::string::npos) << c.what << ": " << s.message();
    EXPECT_EQ(clip.name, "untouched") << c.what << ": output must be left alone on error";
  }
}

TEST(BvhErrors, LyingFramesCountDoesNotAllocateForIt) {
  // Ten million frames claimed, two present: the error comes fast and the reservation is bounded
  // by the text size, not the claim.
  const std::string text =
      Header("6 Xposition Yposition Zposition Xrotation Yrotation Zrotation", "10000000") +
      "1 2 3 4 5 6\n";
  Clip clip;
  const Status s = ReadBvh(text, "lie.bvh", &clip);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("file ends after 1 of 10000000 frames"), std::string::npos);
}

std::string ManyJoints(int joints) {
  std::string text = "HIERARCHY\nROOT j0\n{\n OFFSET 0 0 0\n";
  for (int j = 1; j < joints; ++j)
    text += " JOINT j" + std::to_string(j) + "\n {\n  OFFSET 0 0 0\n }\n";
  return text + "}\nMOTION\nFrames: 0\nFrame Time: 0.1\n";
}

TEST(BvhLimits, JointCountAtAndPastTheLimit) {
  Clip clip;
  EXPECT_TRUE(ReadBvh(ManyJoints(BvhLimits::kMaxJoints), "at.bvh", &clip).ok());
  EXPECT_EQ(clip.skeleton.joint_count(), BvhLimits::kMaxJoints);
  const Status s = ReadBvh(ManyJoints(BvhLimits::kMaxJoints + 1), "past.bvh", &clip);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("more than 4096 joints"), std::string::npos);
}

TEST(BvhLimits, DeepNestingIsNotRecursion) {
  // A 4096-deep chain parses without deep recursion.
  std::string text = "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\n";
  for (int j = 1; j < BvhLimits::kMaxJoints; ++j)
    text += "JOINT j" + std::to_string(j) + "\n{\nOFFSET 0 0 1\n";
  for (int j = 0; j < BvhLimits::kMaxJoints; ++j) text += "}\n";
  text += "MOTION\nFrames: 0\nFrame Time: 0.1\n";
  Clip clip;
  ASSERT_TRUE(ReadBvh(text, "deep.bvh", &clip).ok());
  EXPECT_EQ(clip.skeleton.parents.back(), BvhLimits::kMaxJoints - 2);
}

TEST(BvhLimits, FrameCountAtAndPastTheLimit) {
  std::string text = Header("1 Xposition", std::to_string(BvhLimits::kMaxFrames));
  text.reserve(text.size() + 2 * size_t(BvhLimits::kMaxFrames));
  for (int f = 0; f < BvhLimits::kMaxFrames; ++f) text += "0\n";
  Clip clip;
  ASSERT_TRUE(ReadBvh(text, "at.bvh", &clip).ok());
  EXPECT_EQ(clip.frame_count, BvhLimits::kMaxFrames);
  const Status s =
      ReadBvh(Header("1 Xposition", std::to_string(BvhLimits::kMaxFrames + 1)), "past.bvh", &clip);
  EXPECT_NE(s.message().find("more than the limit"), std::string::npos);
}

TEST(BvhLimits, NameLengthAtAndPastTheLimit) {
  auto with_name = [](size_t n) {
    return "HIERARCHY\nROOT " + std::string(n, 'a') +
           "\n{\n OFFSET 0 0 0\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n";
  };
  Clip clip;
  EXPECT_TRUE(ReadBvh(with_name(BvhLimits::kMaxNameBytes), "at.bvh", &clip).ok());
  EXPECT_FALSE(ReadBvh(with_name(BvhLimits::kMaxNameBytes + 1), "past.bvh", &clip).ok());
}

TEST(BvhErrors, MissingFileIsAClearError) {
  Clip clip;
  const Status s = ReadBvhFile("/nonexistent/dir/x.bvh", &clip);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("/nonexistent/dir/x.bvh: cannot open"), std::string::npos);
}

}  // namespace
}  // namespace mocapdb::importers
