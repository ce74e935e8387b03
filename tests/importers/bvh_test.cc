#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <random>

#include "mocapdb/importers/bvh.h"
#include "mocapdb/runtime/kinematics.h"

namespace mocapdb::importers {
namespace {

using runtime::ChannelType;

const char kSmall[] =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "  JOINT Left Up Leg\n"
    "  {\n"
    "    OFFSET 1.5 -2 0\n"
    "    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 -4 0\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.0333333\n"
    "1 2 3 -0 5.1072e-06 90 7 8 9 \n"
    "-407.123 0.5 1e-45 10 20 30 40 50 60 \n";

std::string Header(const std::string& channels, int frames) {
  return "HIERARCHY\nROOT r\n{\n  OFFSET 0 0 0\n  CHANNELS " + channels +
         "\n}\nMOTION\nFrames: " + std::to_string(frames) + "\nFrame Time: 0.01\n";
}

// Reads `text`, writes it back and compares, and round trips the format through its record;
// the clip and format read go to the optional outputs.
void ExpectByteExactRoundTrip(const std::string& text, bool expect_verbatim,
                              Clip* clip_out = nullptr, BvhFormat* format_out = nullptr) {
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(ReadBvh(text, "t.bvh", &clip, &format).ok())
      << ReadBvh(text, "t.bvh", &clip).message();
  EXPECT_EQ(format.motion_verbatim, expect_verbatim);
  std::string out;
  ASSERT_TRUE(WriteBvh(clip, format, &out).ok());
  EXPECT_EQ(out, text);
  const SerializedBvhFormat record = SerializeBvhFormat(format);
  BvhFormat back;
  ASSERT_TRUE(DeserializeBvhFormat(record.header_template, record.record, &back).ok());
  EXPECT_EQ(back, format);
  if (clip_out != nullptr) *clip_out = clip;
  if (format_out != nullptr) *format_out = format;
  Clip again;
  ASSERT_TRUE(ReadBvh(out, "t.bvh", &again).ok());
  ASSERT_EQ(again.values.size(), clip.values.size());
  EXPECT_TRUE(runtime::SameBits(again.values, clip.values));
}

TEST(Bvh, ParsesHierarchyChannelsAndValues) {
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(ReadBvh(kSmall, "dir/small.bvh", &clip, &format).ok());
  EXPECT_EQ(clip.name, "small");
  EXPECT_EQ(clip.source_path, "dir/small.bvh");
  const auto& sk = clip.skeleton;
  ASSERT_EQ(sk.joint_count(), 3);
  EXPECT_EQ(sk.joint_names[1], "Left Up Leg");  // names may hold blanks
  EXPECT_EQ(sk.parents[1], 0);
  EXPECT_EQ(sk.joint_flags[2], runtime::kJointEndSite);
  EXPECT_EQ(sk.rest_translations[1], Eigen::Vector3f(1.5f, -2, 0));
  EXPECT_EQ(sk.rest_translations[2], Eigen::Vector3f(0, -4, 0));
  ASSERT_EQ(sk.channel_count(), 9);
  EXPECT_EQ(sk.channels[3], ChannelType::kRotationZ);
  EXPECT_EQ(sk.channels[6], ChannelType::kRotationZ);
  EXPECT_EQ(clip.frame_count, 2);
  EXPECT_DOUBLE_EQ(clip.frame_time, 0.0333333);
  EXPECT_EQ(clip.values[0], 1.0f);
  EXPECT_TRUE(std::signbit(clip.values[3]));  // "-0" stays negative zero
  EXPECT_EQ(clip.values[4], 5.1072e-06f);
  EXPECT_EQ(clip.values[9], -407.123f);
  EXPECT_EQ(clip.values[11], 1e-45f);  // denormal, correctly rounded
  EXPECT_FALSE(format.motion_verbatim);
  EXPECT_EQ(format.number, (BvhNumberFormat{BvhNumberFormat::Kind::kGeneral, 6}));
  EXPECT_EQ(format.line_suffix, " ");
}

// What other exporters write: a UTF-8 byte order mark, keywords and channel names in another
// case, a joint's brace on its name line. Parsed as the usual spelling, written back as it was.
TEST(Bvh, ReadsOtherSpellingsAndWritesThemBack) {
  const std::string text =
      "\xEF\xBB\xBFhierarchy\r\nRoot Hips {\r\n  Offset 0 0 0\r\n"
      "  channels 6 XPOSITION Yposition zposition ZRotation XRotation YRotation\r\n"
      "  Joint Left Up Leg\t{\r\n    OFFSET 1.5 -2 0\r\n    CHANNELS 1 Xrotation\r\n"
      "    End site {\r\n      OFFSET 0 -4 0\r\n    }\r\n  }\r\n}\r\nMotion\r\nframes: 1\r\n"
      "frame time: 0.0333333\r\n1 2 3 4 5 6 7\r\n";
  Clip clip;
  ExpectByteExactRoundTrip(text, false, &clip);
  const auto& sk = clip.skeleton;
  ASSERT_EQ(sk.joint_count(), 3);
  EXPECT_EQ(sk.joint_names[0], "Hips");
  EXPECT_EQ(sk.joint_names[1], "Left Up Leg");
  EXPECT_EQ(sk.joint_flags[2], runtime::kJointEndSite);
  ASSERT_EQ(sk.channel_count(), 7);
  EXPECT_EQ(sk.channels[0], ChannelType::kTranslationX);
  EXPECT_EQ(sk.channels[3], ChannelType::kRotationZ);
  EXPECT_EQ(clip.values[6], 7.0f);
  // A name that is only a brace is still no name.
  Clip bad;
  EXPECT_FALSE(ReadBvh("HIERARCHY\nROOT {\nOFFSET 0 0 0\n}\nMOTION\nFrames: 0\nFrame Time: 1\n",
                       "t.bvh", &bad)
                   .ok());
}

TEST(Bvh, RoundTripsGeneralFormatWithTrailingBlank) { ExpectByteExactRoundTrip(kSmall, false); }

TEST(Bvh, RoundTripsCrlfTabsAndFixedDecimals) {
  std::string text =
      "HIERARCHY\r\nROOT Hips\r\n{\r\n\tOFFSET 0.00 0.00 0.00\r\n\tCHANNELS 3 Xposition "
      "Yposition Zposition\r\n\tEnd Site\r\n\t{\r\n\t\tOFFSET 0 1 0\r\n\t}\r\n}\r\nMOTION\r\n"
      "Frames: 3\r\nFrame Time: 0.008333\r\n";
  text += "0.1000\t-0.0000\t12.3456\r\n-1.5000\t2.2500\t0.0001\r\n100.0000\t-99.9999\t7.0000\r\n";
  ExpectByteExactRoundTrip(text, false);
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(ReadBvh(text, "t.bvh", &clip, &format).ok());
  EXPECT_EQ(format.number, (BvhNumberFormat{BvhNumberFormat::Kind::kFixed, 4}));
  EXPECT_EQ(format.separator, "\t");
  EXPECT_EQ(format.line_end, "\r\n");
}

TEST(Bvh, RoundTripsMissingFinalNewlineAndTrailingBlankLines) {
  ExpectByteExactRoundTrip(Header("2 Xposition Yposition", 2) + "1 2\n3 4", false);
  ExpectByteExactRoundTrip(Header("2 Xposition Yposition", 2) + "1 2\n3 4\n\n\n", false);
  ExpectByteExactRoundTrip(Header("2 Xposition Yposition", 2) + "  1  2  \n  3  4  \n", false);
}

TEST(Bvh, RoundTripsScientificNotationAsGeneral) {
  ExpectByteExactRoundTrip(
      Header("3 Xposition Yposition Zposition", 2) + "1.23457e+10 -4.5e-07 0\n6.02214e+23 1 -1\n",
      false);
}

// printf's %e (numpy's savetxt writes %.18e), Python's repr, and text printed from float32
// variables (each float as the double it converts to, not its shortest decimal): a format, not
// verbatim text or exceptions.
TEST(Bvh, RoundTripsScientificAndTextPrintedFromFloats) {
  using K = BvhNumberFormat::Kind;
  struct Case {
    const char* rows[2];
    BvhNumberFormat number;
  };
  const Case cases[] = {
      {{"9.241e+01\t-0.000e+00\t5.107e-06", "1.000e+00\t-1.593e+00\t3.400e+38"},
       {K::kScientific, 3}},
      {{"9.241000e+01 0.000000e+00 1.000000e-45", "-4.071230e+02 5.000000e-01 1.000000e+01"},
       {K::kScientific, 6}},
      {{"9e+01 -0e+00 5e-06", "1e+00 -2e+00 3e+38"}, {K::kScientific, 0}},
      // 92.41f, 0.1f, -1.3f and friends as %.18e, %f and %.9g print them.
      {{"9.241000366210937500e+01 1.000000014901161194e-01 -1.299999952316284180e+00",
        "2.500000000000000000e-01 3.333333432674407959e-01 3.000000000000000000e+00"},
       {K::kScientific, 18, true}},
      {{"92.410004 0.100000 -1.300000", "0.250000 0.333333 -0.000000"}, {K::kFixed, 6, true}},
      {{"92.4100037 0.100000001 -1.29999995", "0.25 0.333333343 3"}, {K::kGeneral, 9, true}},
      // More digits than the shortest decimal ever has: %.12g and %.17g of float32 variables.
      {{"92.4100036621 0.10000000149 -1.29999995232", "0.25 0.333333343267 3"},
       {K::kGeneral, 12, true}},
      {{"92.410003662109375 0.10000000149011612 -1.2999999523162842", "0.25 0.3333333432674408 3"},
       {K::kGeneral, 17, true}},
      // Python's repr of floats read from text, and of float32 values (float(np.float32(x))).
      {{"92.41 100.0 1e-05", "-0.0 0.0001 1.5e+16"}, {K::kRepr, 0}},
      {{"92.41000366210938 100.0 9.999999747378752e-06",
        "-0.0 9.999999747378752e-05 1.5000000408846336e+16"},
       {K::kRepr, 0, true}}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.rows[0]);
    const std::string text =
        Header("3 Xposition Yposition Zposition", 2) + c.rows[0] + "\n" + c.rows[1] + "\n";
    BvhFormat format;
    ExpectByteExactRoundTrip(text, false, nullptr, &format);
    EXPECT_EQ(format.number, c.number);
    EXPECT_TRUE(format.exceptions.empty());
  }
}

// printf's field widths and its '+' and 'E' flags: a format with no exceptions, whose edited
// values are printed as printf would print them.
TEST(Bvh, RoundTripsFieldWidthsAndPrintfFlags) {
  using K = BvhNumberFormat::Kind;
  struct Case {
    const char* spec;
    const char* separator;
    BvhNumberFormat number;
    // The layout found: where no value seen fills its field, a shorter separator and a wider
    // field explain the text as well (and also longer values), and the least separator wins.
    const char* found_separator;
    int32_t width;  // 0: every token as wide, or no width
  };
  const Case cases[] = {{"%9.3f", " ", {K::kFixed, 3}, " ", 9},
                        {"%8.2f", "\t", {K::kFixed, 2}, "\t", 8},
                        {"%12.4f", "", {K::kFixed, 4}, "", 12},
                        {"%+12.3f", "", {K::kFixed, 3, false, true, false}, "", 12},
                        {"%+.4f", " ", {K::kFixed, 4, false, true, false}, " ", 0},
                        {"%.4E", " ", {K::kScientific, 4, false, false, true}, " ", 0},
                        {"%.6G", " ", {K::kGeneral, 6, false, false, true}, " ", 0},
                        {"%+.3e", "\t", {K::kScientific, 3, false, true, false}, "\t", 0}};
  // Long and short values, negative zero; the first of a line wider than some widths above.
  const double values[4][3] = {{0.1, -12.3456, -1234.5625},
                               {-12345.67, -0.0, 5e-7},
                               {7, -1.25e-5, 42.5},
                               {-123456.7, 3.14159, 0}};
  const auto text_of = [](const Case& c, const double(*rows)[3], int frames) {
    std::string text = Header("3 Xposition Yposition Zposition", frames);
    for (int f = 0; f < frames; ++f) {
      for (int v = 0; v < 3; ++v) {
        char token[64];
        std::snprintf(token, sizeof(token), c.spec, rows[f][v]);
        text += (v > 0 ? c.separator : "") + std::string(token);
      }
      text += "\n";
    }
    return text;
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.spec);
    const std::string text = text_of(c, values, 4);
    Clip clip;
    BvhFormat format;
    ExpectByteExactRoundTrip(text, false, &clip, &format);
    EXPECT_EQ(format.number, c.number);
    EXPECT_EQ(format.field_width, c.width);
    EXPECT_EQ(format.separator, c.found_separator);
    EXPECT_TRUE(format.exceptions.empty());
    // Edited values are printed as printf prints them.
    const double edited[4][3] = {{1, -2, 3}, {-0.5, 1e-3, 999}, {7, -8, 9}, {0.25, 0, -1}};
    for (int f = 0; f < 4; ++f) {
      for (int v = 0; v < 3; ++v) clip.values[f * 3 + v] = float(edited[f][v]);
    }
    std::string out;
    ASSERT_TRUE(WriteBvh(clip, format, &out).ok());
    EXPECT_EQ(out, text_of(c, edited, 4));
  }
}

// Under the '+' flag a token "+-1.50" reads as -1.5, which printf writes "-1.50": an exception
// (found by fuzz_bvh, which wrote "-1.50" back).
TEST(Bvh, APlusBeforeTheSignIsAnException) {
  const std::string text = Header("2 Xposition Yposition", 2) + "+1.00 -2.00\n+-1.50 +0.25\n";
  BvhFormat format;
  ExpectByteExactRoundTrip(text, false, nullptr, &format);
  EXPECT_TRUE(format.number.plus);
  EXPECT_EQ(format.exceptions, (std::vector<BvhTokenException>{{2, "+-1.50"}}));
}

TEST(Bvh, IrregularMotionTextStaysVerbatim) {
  // Every token off the format (more than a quarter of them): cheaper kept as text.
  ExpectByteExactRoundTrip(Header("2 Xposition Yposition", 2) + ".5 .25\n.75 .125\n", true);
  // Padding that no field width explains, and left-aligned fields (%-6.2f).
  ExpectByteExactRoundTrip(Header("2 Xposition Yposition", 2) + "1  2\n3 4\n", true);
  ExpectByteExactRoundTrip(Header("2 Xposition Yposition", 2) + "1.00  2.00  \n-1.00 2.00  \n",
                           true);
  // A blank line between frames.
  ExpectByteExactRoundTrip(Header("2 Xposition Yposition", 2) + "1 2\n\n3 4\n", true);
  // Uneven spacing.
  ExpectByteExactRoundTrip(Header("2 Xposition Yposition", 2) + "1 2\n3  4\n", true);
  // One line without the trailing blank the others have.
  ExpectByteExactRoundTrip(Header("2 Xposition Yposition", 3) + "1 2 \n3 4\n5 6 \n", true);
  // A vertical tab or form feed the reader splits on, before or after a token (found by
  // fuzz_bvh: the layout took "\v3" for one token).
  ExpectByteExactRoundTrip(Header("2 Xposition Yposition", 2) + "1 2\n\v3 4\n", true);
  ExpectByteExactRoundTrip(Header("2 Xposition Yposition", 2) + "1 2\n3 \f4\n", true);
  ExpectByteExactRoundTrip(Header("2 Xposition Yposition", 2) + "1 2\n3\v 4\n", true);
}

// The number format is the first candidate with the fewest misses over the sampled lines, even
// where the first line alone favours another (the reader counts that one first).
TEST(Bvh, TheNumberFormatIsChosenOnAllSampledLines) {
  // The first line fits %.1f, the whole only %.3g.
  std::string text = Header("2 Xposition Yposition", 3) + "1.5 2.5\n1.25 2.75\n3.125 0.5\n";
  ExpectByteExactRoundTrip(text, false);
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(ReadBvh(text, "t.bvh", &clip, &format).ok());
  EXPECT_EQ(format.number, (BvhNumberFormat{BvhNumberFormat::Kind::kGeneral, 4}));
  EXPECT_TRUE(format.exceptions.empty());
  // The first line fits %.3g, not %.2f; over both lines each misses one token: the earlier
  // candidate (fixed formats come first) wins the tie.
  text = Header("2 Xposition Yposition", 2) + "1.5 2.25\n1.00 2.25\n";
  ExpectByteExactRoundTrip(text, false);
  ASSERT_TRUE(ReadBvh(text, "t.bvh", &clip, &format).ok());
  EXPECT_EQ(format.number, (BvhNumberFormat{BvhNumberFormat::Kind::kFixed, 2}));
  EXPECT_EQ(format.exceptions, (std::vector<BvhTokenException>{{0, "1.5"}}));
}

TEST(Bvh, OddTokensInAFixedFileAreExceptions) {
  const std::string text =
      Header("2 Xposition Yposition", 4) + "1.00 2.00\n3.00 4.00\n5.50 6.25\n1.5 2.50\n";
  ExpectByteExactRoundTrip(text, false);
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(ReadBvh(text, "t.bvh", &clip, &format).ok());
  EXPECT_EQ(format.number, (BvhNumberFormat{BvhNumberFormat::Kind::kFixed, 2}));
  EXPECT_EQ(format.exceptions, (std::vector<BvhTokenException>{{6, "1.5"}}));
}

TEST(Bvh, VerbatimFormatRefusesChangedValues) {
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(
      ReadBvh(Header("2 Xposition Yposition", 2) + ".5 .25\n.75 .125\n", "t.bvh", &clip, &format)
          .ok());
  ASSERT_TRUE(format.motion_verbatim);
  clip.values[1] = 7;
  std::string out;
  const Status s = WriteBvh(clip, format, &out);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("values differ"), std::string::npos);
}

TEST(Bvh, FormatRefusesClipOfAnotherShape) {
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(ReadBvh(kSmall, "t.bvh", &clip, &format).ok());
  clip.frame_count = 1;
  clip.values.resize(clip.channel_count());
  std::string out;
  EXPECT_FALSE(WriteBvh(clip, format, &out).ok());
}

TEST(Bvh, EditedValuesWriteWithItsFormat) {
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(ReadBvh(kSmall, "t.bvh", &clip, &format).ok());
  clip.values[0] = 42.5f;
  std::string out;
  ASSERT_TRUE(WriteBvh(clip, format, &out).ok());
  EXPECT_NE(out.find("\n42.5 2 3 -0 5.1072e-06 90 7 8 9 \n"), std::string::npos);
}

TEST(Bvh, EveryChannelOrderParsesInOrder) {
  const char* names[] = {"Xrotation", "Yrotation", "Zrotation"};
  const ChannelType types[] = {ChannelType::kRotationX, ChannelType::kRotationY,
                               ChannelType::kRotationZ};
  int perm[] = {0, 1, 2};
  int orders = 0;
  do {
    std::string channels = "6 Xposition";
    for (int k : perm) channels += std::string(" ") + names[k];
    channels += " Zposition Yposition";  // positions may sit anywhere too
    Clip clip;
    ASSERT_TRUE(ReadBvh(Header(channels, 1) + "1 2 3 4 5 6\n", "t.bvh", &clip).ok());
    const auto& ch = clip.skeleton.channels;
    EXPECT_EQ(ch[0], ChannelType::kTranslationX);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(ch[1 + k], types[perm[k]]);
    EXPECT_EQ(ch[4], ChannelType::kTranslationZ);
    // Forward kinematics applies the rotations in the listed order.
    const runtime::JointTransform t = runtime::LocalTransform(clip.skeleton, 0, clip.frame(0));
    Eigen::Quaternionf expected = Eigen::Quaternionf::Identity();
    const Eigen::Vector3f axes[] = {Eigen::Vector3f::UnitX(), Eigen::Vector3f::UnitY(),
                                    Eigen::Vector3f::UnitZ()};
    for (int k = 0; k < 3; ++k) {
      expected = expected * Eigen::AngleAxisf(float(2 + k) * float(M_PI) / 180, axes[perm[k]]);
    }
    EXPECT_TRUE(t.rotation.isApprox(expected, 1e-6f));
    EXPECT_EQ(t.translation, Eigen::Vector3f(1, 6, 5));
    ++orders;
  } while (std::next_permutation(perm, perm + 3));
  EXPECT_EQ(orders, 6);
}

TEST(Bvh, ChannelCountsFromZeroToSixAndMultipleRoots) {
  const std::string text =
      "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 1 Yrotation\n JOINT b\n {\n  OFFSET 1 0 0\n"
      " }\n}\nROOT c\n{\n OFFSET 0 0 0\n CHANNELS 0\n JOINT d\n {\n  OFFSET 0 1 0\n  CHANNELS 2 "
      "Zposition Xrotation\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.5\n1 2 3\n";
  Clip clip;
  ASSERT_TRUE(ReadBvh(text, "t.bvh", &clip).ok()) << ReadBvh(text, "t.bvh", &clip).message();
  ASSERT_EQ(clip.skeleton.joint_count(), 4);
  EXPECT_EQ(clip.skeleton.parents, (std::vector<int32_t>{-1, 0, -1, 2}));
  EXPECT_EQ(clip.skeleton.joint_channels(1).size(), 0u);  // no CHANNELS line at all
  EXPECT_EQ(clip.skeleton.joint_channels(3).size(), 2u);
  ExpectByteExactRoundTrip(text, false);
}

TEST(Bvh, MakeFormatWritesAReadableFile) {
  Clip clip;
  ASSERT_TRUE(ReadBvh(kSmall, "t.bvh", &clip).ok());
  for (auto number : {BvhNumberFormat{BvhNumberFormat::Kind::kGeneral, 9},
                      BvhNumberFormat{BvhNumberFormat::Kind::kFixed, 3}}) {
    BvhFormat format;
    ASSERT_TRUE(MakeBvhFormat(clip, number, &format).ok());
    std::string text;
    ASSERT_TRUE(WriteBvh(clip, format, &text).ok());
    Clip back;
    BvhFormat detected;
    ASSERT_TRUE(ReadBvh(text, "t.bvh", &back, &detected).ok()) << text;
    EXPECT_TRUE(back.skeleton == clip.skeleton);
    EXPECT_EQ(back.frame_time, clip.frame_time);
    if (number.kind == BvhNumberFormat::Kind::kGeneral) {
      // 9 significant digits round-trip every float32 exactly.
      EXPECT_TRUE(runtime::SameBits(back.values, clip.values));
    } else {
      EXPECT_NEAR(back.values[9], -407.123f, 1e-3f);
    }
    std::string again;
    ASSERT_TRUE(WriteBvh(back, detected, &again).ok());
    EXPECT_EQ(again, text);
  }
}

TEST(Bvh, MakeFormatRejectsQuaternionSkeletons) {
  Clip clip;
  const ChannelType q[] = {ChannelType::kQuaternionX, ChannelType::kQuaternionY,
                           ChannelType::kQuaternionZ, ChannelType::kQuaternionW};
  clip.skeleton.AddJoint("j", -1, Eigen::Vector3f::Zero(), q);
  clip.frame_count = 1;
  clip.values = {0, 0, 0, 1};
  BvhFormat format;
  const Status s = MakeBvhFormat(clip, {}, &format);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("BVH cannot express"), std::string::npos);
}

TEST(Bvh, ZeroFramesRoundTrip) {
  ExpectByteExactRoundTrip(Header("2 Xposition Yposition", 0), false);
  ExpectByteExactRoundTrip(Header("2 Xposition Yposition", 0) + "\n", false);
}

TEST(Bvh, FormatBvhNumberPrintsTheShortestDecimal) {
  auto fmt = [](float v, BvhNumberFormat::Kind kind, int digits) {
    char b[96];
    return std::string(b, FormatBvhNumber(v, {kind, uint8_t(digits)}, b));
  };
  using K = BvhNumberFormat::Kind;
  EXPECT_EQ(fmt(-407.123f, K::kGeneral, 6), "-407.123");
  EXPECT_EQ(fmt(5.1072e-06f, K::kGeneral, 6), "5.1072e-06");
  EXPECT_EQ(fmt(-0.0f, K::kGeneral, 6), "-0");
  EXPECT_EQ(fmt(1e-45f, K::kGeneral, 6), "1e-45");  // shortest decimal of the smallest denormal
  EXPECT_EQ(fmt(3.4e38f, K::kGeneral, 6), "3.4e+38");
  EXPECT_EQ(fmt(123456.7f, K::kGeneral, 9), "123456.7");  // %.9g of the float: 123456.703
  EXPECT_EQ(fmt(92.4694f, K::kFixed, 6), "92.469400");    // %.6f of the float: 92.469398
  EXPECT_EQ(fmt(-0.0f, K::kFixed, 4), "-0.0000");
  EXPECT_EQ(fmt(0.125f, K::kFixed, 2), "0.12");  // printf rounds half to even
  EXPECT_EQ(fmt(1.5f, K::kFixed, 0), "2");
  EXPECT_EQ(fmt(92.41f, K::kRepr, 0), "92.41");
  EXPECT_EQ(fmt(100.0f, K::kRepr, 0), "100.0");
  EXPECT_EQ(fmt(-0.0f, K::kRepr, 0), "-0.0");
  EXPECT_EQ(fmt(1e-4f, K::kRepr, 0), "0.0001");
  EXPECT_EQ(fmt(1e-5f, K::kRepr, 0), "1e-05");
  EXPECT_EQ(fmt(1e16f, K::kRepr, 0), "1e+16");
  EXPECT_EQ(fmt(1e15f, K::kRepr, 0), "1000000000000000.0");
  EXPECT_EQ(fmt(123456.7f, K::kRepr, 0), "123456.7");
  EXPECT_EQ(fmt(-407.123f, K::kRepr, 0), "-407.123");
}

TEST(Bvh, TokensBeyondFloatPrecisionBecomeExceptions) {
  // %.6f text with more digits than float32 holds: the layout stays, one token is recorded.
  const std::string text =
      Header("3 Xposition Yposition Zposition", 3) +
      "0.000000 92.469400 -1.500000\n-452.225123 1.000000 2.000000\n3.000000 4.000000 5.000000\n";
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(ReadBvh(text, "t.bvh", &clip, &format).ok());
  EXPECT_FALSE(format.motion_verbatim);
  EXPECT_EQ(format.number, (BvhNumberFormat{BvhNumberFormat::Kind::kFixed, 6}));
  ASSERT_EQ(format.exceptions.size(), 1u);
  EXPECT_EQ(format.exceptions[0], (BvhTokenException{3, "-452.225123"}));
  ExpectByteExactRoundTrip(text, false);
  // Editing the value drops its exception: it is printed with the format.
  clip.values[3] = -1.25f;
  std::string out;
  ASSERT_TRUE(WriteBvh(clip, format, &out).ok());
  EXPECT_NE(out.find("\n-1.250000 1.000000 2.000000\n"), std::string::npos);
}

// Tokens below float32's normal range read as a denormal with fewer digits, or as zero: their
// own digits are not what the format prints for that value, so they are exceptions (the fuzzer
// found "1.000000e-81" taken for a match, then written back as "0.000000e+00").
TEST(Bvh, TokensThatUnderflowBecomeExceptions) {
  const std::string rows[] = {"1 2 3\n4 1e-81 -1.4e-45\n7 8 9\n",
                              "1.000000e+00 2.000000e+00 3.000000e+00\n"
                              "4.000000e+00 1.000000e-81 -1.400000e-45\n"
                              "7.000000e+00 8.000000e+00 9.000000e+00\n"};
  for (const std::string& motion : rows) {
    SCOPED_TRACE(motion);
    const std::string text = Header("3 Xposition Yposition Zposition", 3) + motion;
    ExpectByteExactRoundTrip(text, false);
    Clip clip;
    BvhFormat format;
    ASSERT_TRUE(ReadBvh(text, "t.bvh", &clip, &format).ok());
    // The underflow always (zero prints as zero); the denormal unless the format prints the
    // float itself, whose %.2g is "1.4e-45".
    ASSERT_FALSE(format.exceptions.empty());
    EXPECT_EQ(format.exceptions[0].index, 4u);
    EXPECT_EQ(format.exceptions.size(), format.number.exact_float ? 1u : 2u);
  }
}

TEST(Bvh, DecimalFormatChangingMidClipIsExact) {
  // A channel switches from 4 to 6 decimals half way: those tokens become exceptions.
  std::string text = Header("2 Xposition Yposition", 8);
  for (int f = 0; f < 8; ++f) {
    char line[64];
    std::snprintf(line, sizeof(line), f < 4 ? "%.4f %.4f\n" : "%.4f %.6f\n", f * 0.37, f * 1.91);
    text += line;
  }
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(ReadBvh(text, "t.bvh", &clip, &format).ok());
  EXPECT_FALSE(format.motion_verbatim);
  EXPECT_EQ(format.exceptions.size(), 4u);
  ExpectByteExactRoundTrip(text, false);
}

}  // namespace
}  // namespace mocapdb::importers

namespace mocapdb::importers {
namespace {

TEST(BvhFormatRecord, RoundTripsAndSharesTheHeaderTemplate) {
  const std::string a = Header("3 Xposition Yposition Zposition", 2) +
                        "1.000000 2.000000 3.000000 \n-452.225123 5.000000 6.000000 \n";
  const std::string b = Header("3 Xposition Yposition Zposition", 3) +
                        "1.000000 2.000000 3.000000 \n4.000000 5.000000 6.000000 \n0 0 0 \n";
  Clip ca, cb;
  BvhFormat fa, fb;
  ASSERT_TRUE(ReadBvh(a, "a.bvh", &ca, &fa).ok());
  ASSERT_TRUE(ReadBvh(b, "b.bvh", &cb, &fb).ok());
  const SerializedBvhFormat sa = SerializeBvhFormat(fa), sb = SerializeBvhFormat(fb);
  EXPECT_EQ(sa.header_template, sb.header_template);  // one skeleton, one template
  EXPECT_EQ(sa.header_template.find("Frames: \n"), sa.header_template.rfind("Frames: \n"));
  for (const auto& [s, f, clip, text] : {std::tuple{sa, fa, ca, a}, std::tuple{sb, fb, cb, b}}) {
    BvhFormat back;
    ASSERT_TRUE(DeserializeBvhFormat(s.header_template, s.record, &back).ok());
    EXPECT_EQ(back, f);
    std::string out;
    ASSERT_TRUE(WriteBvh(clip, back, &out).ok());
    EXPECT_EQ(out, text);
  }
}

TEST(BvhFormatRecord, DamagedRecordsAreErrors) {
  Clip clip;
  BvhFormat format;
  ASSERT_TRUE(
      ReadBvh(Header("2 Xposition Yposition", 2) + "1.5 2\n3 4.25\n", "t.bvh", &clip, &format)
          .ok());
  const SerializedBvhFormat s = SerializeBvhFormat(format);
  BvhFormat back;
  for (size_t len = 0; len < s.record.size(); ++len) {
    EXPECT_FALSE(
        DeserializeBvhFormat(s.header_template, std::span(s.record).first(len), &back).ok());
  }
  std::vector<uint8_t> longer = s.record;
  longer.push_back(0);
  EXPECT_FALSE(DeserializeBvhFormat(s.header_template, longer, &back).ok());
}

// A record with printf's flags or a field width is version 3; a record without them keeps its
// version 1 bytes, which older readers read.
TEST(BvhFormatRecord, PrintfFlagsAndWidthAreVersion3) {
  Clip clip;
  BvhFormat format;
  const std::string text = Header("2 Xposition Yposition", 2) + "+1.50 +2.00\n+3.00 -4.25\n";
  ASSERT_TRUE(ReadBvh(text, "t.bvh", &clip, &format).ok());
  ASSERT_TRUE(format.number.plus);
  const SerializedBvhFormat s = SerializeBvhFormat(format);
  ASSERT_GE(s.record.size(), 5u);
  EXPECT_EQ(s.record[0], 3);
  BvhFormat back;
  for (size_t len = 0; len < s.record.size(); ++len) {
    EXPECT_FALSE(
        DeserializeBvhFormat(s.header_template, std::span(s.record).first(len), &back).ok());
  }
  // Byte 3 holds the printf flags, byte 4 the width: unknown flags, no flags and no width, and a
  // width past the limit are damage.
  for (const auto& [at, value] : {std::pair{3, 4}, {3, 0}, {4, 65}}) {
    std::vector<uint8_t> bad = s.record;
    bad[at] = static_cast<uint8_t>(value);
    EXPECT_FALSE(DeserializeBvhFormat(s.header_template, bad, &back).ok()) << at << " " << value;
  }
  format.number.plus = false;
  EXPECT_EQ(SerializeBvhFormat(format).record[0], 1);
}

}  // namespace
}  // namespace mocapdb::importers

namespace mocapdb::importers {
namespace {

// printf of the float's shortest decimal (or of the float itself), the slow, obvious way.
std::string ReferenceFormat(float v, BvhNumberFormat number) {
  char shortest[64], out[128];
  *std::to_chars(shortest, shortest + 63, v, std::chars_format::scientific).ptr = '\0';
  const double d = std::strtod(shortest, nullptr);
  const char conversion = number.kind == BvhNumberFormat::Kind::kFixed        ? 'f'
                          : number.kind == BvhNumberFormat::Kind::kScientific ? 'e'
                                                                              : 'g';
  const std::string spec = std::string(number.plus ? "%+.*" : "%.*") +
                           char(number.upper ? std::toupper(conversion) : conversion);
  std::snprintf(out, sizeof(out), spec.c_str(), int(number.digits),
                number.exact_float ? double(v) : d);
  return out;
}

TEST(Bvh, FormatBvhNumberMatchesPrintfOfTheShortestDecimal) {
  std::mt19937 rng(3);
  char b[96];
  int checked = 0;
  for (int i = 0; i < 200000; ++i) {
    float v;
    if (i % 3 == 0) {  // decimal-looking values, like BVH text
      char text[32];
      std::snprintf(text, sizeof(text), "%.*g", 1 + int(rng() % 9),
                    std::ldexp(double(rng()) / 4294967296.0 - 0.5, int(rng() % 40) - 20));
      v = std::strtof(text, nullptr);
    } else {
      const uint32_t u = static_cast<uint32_t>(rng());
      std::memcpy(&v, &u, 4);
      if (!std::isfinite(v)) continue;
    }
    for (BvhNumberFormat number :
         {BvhNumberFormat{BvhNumberFormat::Kind::kGeneral, uint8_t(1 + i % 9)},
          BvhNumberFormat{BvhNumberFormat::Kind::kFixed, uint8_t(i % 12)},
          BvhNumberFormat{BvhNumberFormat::Kind::kScientific, uint8_t(i % 21)},
          BvhNumberFormat{BvhNumberFormat::Kind(i % 3), uint8_t(i % 10), true},
          BvhNumberFormat{BvhNumberFormat::Kind(i % 3), uint8_t(1 + i % 9), i % 4 == 0, i % 5 < 3,
                          i % 7 < 4}}) {
      if (number.kind == BvhNumberFormat::Kind::kFixed && std::fabs(v) > 1e30f) continue;
      ASSERT_EQ(std::string(b, FormatBvhNumber(v, number, b)), ReferenceFormat(v, number))
          << v << " kind " << int(number.kind) << " digits " << int(number.digits);
      ++checked;
    }
  }
  EXPECT_GT(checked, 750000);
}

}  // namespace
}  // namespace mocapdb::importers
