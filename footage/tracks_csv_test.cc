#include "footage/tracks_csv.h"

#include <gtest/gtest.h>

#include <map>
#include <regex>
#include <string>
#include <vector>

#include "common/input_error.h"

namespace ejectid::footage {
namespace {

template <typename Read>
std::string ErrorOf(const Read& read) {
  try {
    read();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

std::string PlainError(const std::string& text) {
  return ErrorOf([&] { ParsePlainTracks(text, "t.csv"); });
}

const std::map<int, std::string> kPoints = {{1, "head"}, {2, "base"}};

std::string DltdvError(const std::string& text) {
  return ErrorOf([&] { ParseDltdvTracks(text, "xy.csv", kPoints, 1280); });
}

TEST(PlainTracks, ReadsRowsWithAndWithoutSigma) {
  const auto p = ParsePlainTracks(
      "# from TEMA\nframe,target,u_px,v_px,sigma_px\n0,head,10.5,20.25,0.2\n\n1,base,11,21,\n", "t.csv");
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].frame, 0);
  EXPECT_EQ(p[0].target, "head");
  EXPECT_DOUBLE_EQ(p[0].u_px, 10.5);
  EXPECT_DOUBLE_EQ(p[0].v_px, 20.25);
  EXPECT_EQ(p[0].sigma_px, 0.2);
  EXPECT_EQ(p[0].line, 3);
  EXPECT_FALSE(p[1].sigma_px);
  EXPECT_EQ(ParsePlainTracks("frame,target,u_px,v_px\r\n3,S1,1,2\r\n", "t.csv")[0].frame, 3);
}

TEST(PlainTracks, BadInputNamesFileAndLine) {
  EXPECT_EQ(PlainError(""), "t.csv: empty file");
  EXPECT_EQ(PlainError("frame,name,u,v\n"),
            "t.csv:1: header: expected 'frame,target,u_px,v_px[,sigma_px]', got 'frame,name,u,v'");
  EXPECT_EQ(PlainError("frame,target,u_px,v_px\n"), "t.csv: no rows after the header");
  EXPECT_EQ(PlainError("frame,target,u_px,v_px\n0,head,1\n"), "t.csv:2: expected 4 fields, got 3");
  EXPECT_EQ(PlainError("frame,target,u_px,v_px\n0.5,head,1,2\n"),
            "t.csv:2: frame: expected a whole number, got '0.5'");
  EXPECT_EQ(PlainError("frame,target,u_px,v_px\n-1,head,1,2\n"), "t.csv:2: frame: must be >= 0, got -1");
  EXPECT_EQ(PlainError("frame,target,u_px,v_px\n0,,1,2\n"), "t.csv:2: target: is empty");
  EXPECT_NE(PlainError("frame,target,u_px,v_px\n0,head,NaN,2\n").find("t.csv:2: u_px/v_px: NaN"),
            std::string::npos);
  EXPECT_NE(PlainError("frame,target,u_px,v_px\n0,head,abc,2\n").find("t.csv:2: u_px"), std::string::npos);
  EXPECT_NE(PlainError("frame,target,u_px,v_px\n0,head,1,inf\n").find("t.csv:2: v_px"), std::string::npos);
  EXPECT_EQ(PlainError("frame,target,u_px,v_px,sigma_px\n0,head,1,2,0\n"),
            "t.csv:2: sigma_px: must be > 0, got 0");
  EXPECT_EQ(PlainError("frame,target,u_px,v_px\n0,head,1,2\n0,head,1,2\n"),
            "t.csv:3: target 'head' is given twice in frame 0");
  EXPECT_NE(PlainError("frame,target,u_px,v_px\n0,he\x01"
                       "ad,1,2\n")
                .find("t.csv:2: column 5: control character"),
            std::string::npos);
  EXPECT_NE(PlainError("frame,target,u_px,v_px\n0,h\xff,1,2\n").find("t.csv:2"), std::string::npos);
}

TEST(DltdvTracks, ReadsColumnPairsFlippingY) {
  const auto p = ParseDltdvTracks(
      "pt1_cam1_X,pt1_cam1_Y,pt2_cam1_X,pt2_cam1_Y\n"
      "101,1180,NaN,NaN\n"
      "102,1179,201,1000\n",
      "xy.csv", kPoints, 1280);
  ASSERT_EQ(p.size(), 3u);
  EXPECT_EQ(p[0].frame, 0);
  EXPECT_EQ(p[0].target, "head");
  EXPECT_DOUBLE_EQ(p[0].u_px, 100);  // MATLAB's first pixel centre is 1
  EXPECT_DOUBLE_EQ(p[0].v_px, 100);  // Y up from the bottom edge
  EXPECT_EQ(p[2].frame, 1);
  EXPECT_EQ(p[2].target, "base");
  EXPECT_DOUBLE_EQ(p[2].v_px, 280);
  // A second camera's columns are skipped unless asked for.
  const auto cam2 =
      ParseDltdvTracks("pt1_cam1_X,pt1_cam1_Y,pt1_cam2_X,pt1_cam2_Y,pt2_cam2_X,pt2_cam2_Y\n1,2,3,4,5,6\n",
                       "xy.csv", kPoints, 100, 2);
  ASSERT_EQ(cam2.size(), 2u);
  EXPECT_DOUBLE_EQ(cam2[0].u_px, 2);
}

TEST(DltdvTracks, BadInputNamesFileAndLine) {
  EXPECT_EQ(DltdvError("frame,x\n1,2\n"),
            "xy.csv:1: header: column 1 is 'frame', not DLTdv's ptN_camM_X or ptN_camM_Y");
  EXPECT_EQ(DltdvError("pt1_cam1_X,pt2_cam1_X,pt2_cam1_Y\n1,2,3\n"),
            "xy.csv:1: header: point 1 lacks its X or Y column");
  EXPECT_NE(DltdvError("pt3_cam1_X,pt3_cam1_Y\n1,2\n").find("xy.csv:1: header: point 3 has no target name"),
            std::string::npos);
  EXPECT_NE(
      DltdvError("pt1_cam1_X,pt1_cam1_Y\n1,2\n").find("names point 2 (base), which the file does not have"),
      std::string::npos);
  const std::string header = "pt1_cam1_X,pt1_cam1_Y,pt2_cam1_X,pt2_cam1_Y\n";
  EXPECT_EQ(DltdvError(header + "1,2,3\n"), "xy.csv:2: expected 4 fields, got 3");
  EXPECT_NE(DltdvError(header + "1,NaN,3,4\n").find("xy.csv:2: pt1_cam1_Y: NaN beside a number"),
            std::string::npos);
  EXPECT_NE(DltdvError(header + "1,2,x,4\n").find("xy.csv:2: pt2_cam1_X"), std::string::npos);
  EXPECT_EQ(DltdvError(header + "NaN,NaN,NaN,NaN\n"), "xy.csv: no point is digitised in any frame");
  EXPECT_EQ(DltdvError(header), "xy.csv: no point is digitised in any frame");
  EXPECT_EQ(ErrorOf([] { ParseDltdvTracks("pt1_cam2_X,pt1_cam2_Y\n1,2\n", "xy.csv", kPoints, 10); }),
            "xy.csv:1: header: no columns of camera 1");
}

TEST(PointMap, ParsesAndRefusesMalformedPairs) {
  const auto m = ParsePointMap("1=head, 2=base,3=S1", "--points");
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m.at(2), "base");
  auto error = [](const std::string& t) { return ErrorOf([&] { ParsePointMap(t, "--points"); }); };
  EXPECT_EQ(error("1head"), "--points: '1head': expected POINT=NAME, e.g. 1=head");
  EXPECT_EQ(error("0=head"), "--points: point number: must be >= 1, got 0");
  EXPECT_EQ(error("x=head"), "--points: point number: expected a whole number, got 'x'");
  EXPECT_EQ(error("1="), "--points: '1=': no target name");
  EXPECT_EQ(error("1=head,1=base"), "--points: point 1 is given twice");
  EXPECT_EQ(error("1=head,2=head"), "--points: target 'head' is given twice");
  EXPECT_EQ(error(""), "--points: no points given");
}

// A plain CSV's frames are those with a row; a frame no target was seen in
// is not among them. DLTdv's rows are frames whether digitised or not.
TEST(TrackFrames, PlainFramesAreTheRowsAndDltdvFramesEveryRow) {
  const auto plain =
      ParsePlainTracks("frame,target,u_px,v_px\n4,head,1,2\n4,base,3,4\n7,head,1,2\n5,base,1,1\n", "t.csv");
  EXPECT_EQ(FramesOfPlainTracks(plain), (std::vector<int>{4, 5, 7}));
  const auto dltdv = ParseDltdvTracks("pt1_cam1_X,pt1_cam1_Y\nNaN,NaN\n10,20\nNaN,NaN\n11,21\nNaN,NaN\n",
                                      "x.csv", {{1, "head"}}, 100);
  EXPECT_EQ(FramesOfDltdvTracks(dltdv), (std::vector<int>{1, 2, 3}));
}

// Frame numbers that count exposures: a gap is a drop per number skipped.
// Frame numbers that index the film: a gap is frames not tracked.
TEST(DroppedFrames, AGapInACounterIsOneDropPerFrameMissing) {
  EXPECT_TRUE(DroppedAfterFrames({3, 4, 5, 6}, {}, 500, true, "t.csv").empty());
  EXPECT_EQ(DroppedAfterFrames({3, 4, 6, 7, 10}, {}, 500, true, "t.csv"), (std::vector<int>{4, 7, 7}));
  EXPECT_TRUE(DroppedAfterFrames({3, 4, 6, 7, 10}, {}, 500, false, "t.csv").empty());
  EXPECT_TRUE(DroppedAfterFrames({}, {}, 500, true, "t.csv").empty());
  EXPECT_TRUE(DroppedAfterFrames({9}, {}, 500, true, "t.csv").empty());
}

// With time codes the film's own timing decides: a step of two intervals
// between consecutively numbered frames is a drop; a frame skipped by the
// tracks but time-coded is in the film, not tracked (not a drop); a step of
// 1.4 intervals is jitter.
TEST(DroppedFrames, TimeCodesTellDropsFromFramesNotTracked) {
  const double dt = 1.0 / 500;
  const std::map<int, double> codes = {{0, 0},      {1, dt},       {2, 3 * dt},  {3, 4 * dt},
                                       {4, 5 * dt}, {5, 6.4 * dt}, {7, 8.4 * dt}};
  for (bool counter : {false, true}) {
    EXPECT_EQ(DroppedAfterFrames({0, 1, 2, 3}, codes, 500, counter, "t.csv"), (std::vector<int>{1}));
    EXPECT_TRUE(DroppedAfterFrames({2, 4}, codes, 500, counter, "t.csv").empty()) << "frame 3 is time-coded";
    EXPECT_TRUE(DroppedAfterFrames({4, 5}, codes, 500, counter, "t.csv").empty()) << "1.4 intervals";
    // Frame 6 has no time code and the step 5 -> 7 is two intervals: the
    // numbering's gap is the film's.
    EXPECT_EQ(DroppedAfterFrames({5, 7}, codes, 500, counter, "t.csv"), (std::vector<int>{5}));
  }
}

TEST(DroppedFrames, AnAbsurdGapIsAnInputErrorNamingTheFrames) {
  const std::string e = ErrorOf([] { DroppedAfterFrames({0, 2000000000}, {}, 500, true, "t.csv"); });
  EXPECT_NE(e.find("t.csv"), std::string::npos) << e;
  EXPECT_NE(e.find("frames 0 and 2000000000"), std::string::npos) << e;
  const std::string t = ErrorOf([] {
    DroppedAfterFrames({0, 1}, {{0, 0.0}, {1, 1e300}}, 500, false, "t.csv");
  });
  EXPECT_NE(t.find("frames 0 and 1"), std::string::npos) << t;
}

}  // namespace
}  // namespace ejectid::footage
