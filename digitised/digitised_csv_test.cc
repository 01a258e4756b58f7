#include "digitised/digitised_csv.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "common/input_error.h"

namespace ejectid::digitised {
namespace {

namespace fs = std::filesystem;

constexpr char kHeader[] = "t_s,x_m,z_m,theta_deg,sigma_x_m,sigma_z_m,sigma_theta_deg,status\n";

// The spec's own example.
constexpr char kSpecExample[] =
    "# ejectid-digitised/1\n"
    "# case: range-2018-03\n"
    "t_s,x_m,z_m,theta_deg,sigma_x_m,sigma_z_m,sigma_theta_deg,status\n"
    "0.000,0.0000,0.0000,16.00,0.010,0.010,0.30,ok\n"
    "0.002,0.0000,0.0007,16.00,0.010,0.010,0.30,ok\n";

fs::path TempDir() {
  const fs::path dir =
      fs::temp_directory_path() /
      ("ejectid_digitised_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
       ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(dir);
  return dir;
}

// Parses `text` expecting an InputError; returns its message.
std::string ErrorOf(const std::string& text, const std::string& name = "run.csv") {
  try {
    ParseDigitised(text, name);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError for:\n" << text;
  return "";
}

TEST(DigitisedCsvTest, ParsesSpecExample) {
  const Record r = ParseDigitised(kSpecExample, "spec.csv");
  EXPECT_EQ(r.case_id, "range-2018-03");
  EXPECT_TRUE(r.comments.empty());
  ASSERT_EQ(r.samples.size(), 2u);
  EXPECT_DOUBLE_EQ(r.samples[1].t_s, 0.002);
  EXPECT_DOUBLE_EQ(r.samples[1].z_m, 0.0007);
  EXPECT_DOUBLE_EQ(r.samples[1].theta_deg, 16.0);
  EXPECT_DOUBLE_EQ(r.samples[0].sigma_theta_deg, 0.30);
  EXPECT_EQ(r.samples[0].status, SampleStatus::kOk);
}

TEST(DigitisedCsvTest, KeepsUnknownColumnsAndComments) {
  const Record r = ParseDigitised(
      "# made by another tool\n"
      "t_s,x_m,z_m,theta_deg,sigma_x_m,sigma_z_m,sigma_theta_deg,status,head_u_px\n"
      "0.1,1,2,3,0.01,0.01,0.3,suspect,640.5\n",
      "other.csv");
  ASSERT_EQ(r.samples.size(), 1u);
  EXPECT_EQ(r.samples[0].status, SampleStatus::kSuspect);
  EXPECT_EQ(r.samples[0].extra.at("head_u_px"), "640.5");
  ASSERT_EQ(r.comments.size(), 1u);
  EXPECT_EQ(r.comments[0], "made by another tool");
}

TEST(DigitisedCsvTest, ToleratesCrlfBomReorderedColumnsAndQuotes) {
  const Record r = ParseDigitised(
      "\xEF\xBB\xBF"
      "status,t_s,x_m,z_m,theta_deg,sigma_x_m,sigma_z_m,sigma_theta_deg,note\r\n"
      "ok, 0.5 ,+1.5,2,3,0.01,0.01,0.3,\"blur, left\"\r\n"
      "\r\n"
      "# a comment between rows\r\n"
      "suspect,0.6,1.6,2,3,0.01,0.01,0.3,\r\n",
      "excel.csv");
  ASSERT_EQ(r.samples.size(), 2u);
  EXPECT_DOUBLE_EQ(r.samples[0].t_s, 0.5);
  EXPECT_DOUBLE_EQ(r.samples[0].x_m, 1.5);
  EXPECT_EQ(r.samples[0].extra.at("note"), "blur, left");
  // An empty extra field means "no value" and is not kept.
  EXPECT_EQ(r.samples[1].extra.count("note"), 0u);
  EXPECT_EQ(r.samples[1].status, SampleStatus::kSuspect);
}

TEST(DigitisedCsvTest, StatusColumnMayBeLeftOut) {
  const Record r =
      ParseDigitised("t_s,x_m,z_m,theta_deg,sigma_x_m,sigma_z_m,sigma_theta_deg\n0,0,0,0,1,1,1\n", "a.csv");
  EXPECT_EQ(r.samples.at(0).status, SampleStatus::kOk);
}

TEST(DigitisedCsvTest, WriteThenReadRoundTrips) {
  Record r;
  r.case_id = "range, 2018";
  r.comments = {"digitised by ejectid", "second note"};
  for (int i = 0; i < 50; ++i) {
    Sample s;
    s.t_s = i / 500.0 - 0.024;
    s.x_m = -3.123456 + 0.1 * i;
    s.z_m = 0.5 * 9.81 * s.t_s * s.t_s;
    s.theta_deg = 16.0 - 200.0 * s.t_s;
    s.sigma_x_m = 0.0104;
    s.sigma_z_m = 3e-7;  // would round to 0 at 6 decimals
    s.sigma_theta_deg = 0.3;
    s.status = i % 7 ? SampleStatus::kOk : SampleStatus::kSuspect;
    if (i % 3 == 0) s.extra["head_u_px"] = std::to_string(600 + i);
    if (i == 4) s.extra["note"] = "occluded, \"smoke\"";
    r.samples.push_back(s);
  }
  const fs::path file = TempDir() / "round.csv";
  WriteDigitised(r, file);
  const Record back = ReadDigitised(file);
  EXPECT_EQ(back.case_id, r.case_id);
  EXPECT_EQ(back.comments, r.comments);
  ASSERT_EQ(back.samples.size(), r.samples.size());
  for (size_t i = 0; i < r.samples.size(); ++i) {
    const Sample& a = r.samples[i];
    const Sample& b = back.samples[i];
    EXPECT_NEAR(b.t_s, a.t_s, 5e-7);
    EXPECT_NEAR(b.x_m, a.x_m, 5e-7);
    EXPECT_NEAR(b.z_m, a.z_m, 5e-7);
    EXPECT_NEAR(b.theta_deg, a.theta_deg, 5e-6);
    EXPECT_EQ(b.sigma_x_m, a.sigma_x_m);
    EXPECT_EQ(b.sigma_z_m, a.sigma_z_m);
    EXPECT_EQ(b.sigma_theta_deg, a.sigma_theta_deg);
    EXPECT_EQ(b.status, a.status);
    EXPECT_EQ(b.extra, a.extra);
  }
  // Writing what was read gives the same bytes: the format is stable.
  const fs::path again = TempDir() / "again.csv";
  WriteDigitised(back, again);
  std::ifstream f1(file), f2(again);
  const std::string s1((std::istreambuf_iterator<char>(f1)), {});
  const std::string s2((std::istreambuf_iterator<char>(f2)), {});
  EXPECT_EQ(s1, s2);
  fs::remove_all(TempDir());
}

// Found by fuzzing: times closer than the 6 written decimals (here -1e-81
// and 0, written "-0.000000" and "0.000000") must still read back strictly
// increasing.
TEST(DigitisedCsvTest, CloseTimesStillReadBackIncreasing) {
  const Record r = ParseDigitised(std::string(kHeader) +
                                      "-1e-81,0,0,0,1,1,1,ok\n0,0,0,0,1,1,1,ok\n"
                                      "0.0000001,0,0,0,1,1,1,ok\n",
                                  "close.csv");
  const Record back = ParseDigitised(FormatDigitised(r), "rewritten.csv");
  ASSERT_EQ(back.samples.size(), 3u);
  EXPECT_EQ(back.samples[0].t_s, -1e-81);
  EXPECT_EQ(back.samples[2].t_s, 1e-7);
}

TEST(DigitisedCsvTest, MissingFileNamesIt) {
  try {
    ReadDigitised("/nonexistent/dir/run.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "/nonexistent/dir/run.csv");
    EXPECT_NE(e.reason().find("no such file"), std::string::npos);
  }
}

TEST(DigitisedCsvTest, RejectsEmptyFile) {
  EXPECT_EQ(ErrorOf(""), "run.csv: empty file");
  EXPECT_EQ(ErrorOf(" \r\n\n"), "run.csv: empty file");
}

TEST(DigitisedCsvTest, RejectsNoSamples) {
  EXPECT_NE(ErrorOf(std::string("# case: x\n") + kHeader).find("run.csv: no samples"), std::string::npos);
  EXPECT_NE(ErrorOf("# only a comment\n").find("run.csv: no header"), std::string::npos);
}

TEST(DigitisedCsvTest, RejectsMissingColumnNamingIt) {
  const std::string msg = ErrorOf("t_s,x_m,theta_deg,sigma_x_m,sigma_z_m,sigma_theta_deg\n");
  EXPECT_NE(msg.find("run.csv:1: header: missing required column 'z_m'"), std::string::npos) << msg;
}

TEST(DigitisedCsvTest, RejectsDuplicateColumn) {
  const std::string msg = ErrorOf("t_s,t_s,x_m,z_m,theta_deg,sigma_x_m,sigma_z_m,sigma_theta_deg\n");
  EXPECT_NE(msg.find("run.csv:1: header: column 't_s' appears twice"), std::string::npos) << msg;
}

TEST(DigitisedCsvTest, RejectsTextInNumberNamingLineAndColumn) {
  const std::string msg = ErrorOf(std::string(kHeader) + "0,0,0,0,1,1,1,ok\n0.1,abc,0,0,1,1,1,ok\n");
  EXPECT_EQ(msg, "run.csv:3: x_m: expected a number, got 'abc'");
}

TEST(DigitisedCsvTest, RejectsEmptyNumberField) {
  const std::string msg = ErrorOf(std::string(kHeader) + "0,0,,0,1,1,1,ok\n");
  EXPECT_EQ(msg, "run.csv:2: z_m: empty, expected a number");
}

TEST(DigitisedCsvTest, RejectsNanAndInf) {
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "0,0,0,nan,1,1,1,ok\n"),
            "run.csv:2: theta_deg: 'nan' is not a finite number");
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "0,-inf,0,0,1,1,1,ok\n"),
            "run.csv:2: x_m: '-inf' is not a finite number");
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "0,1e400,0,0,1,1,1,ok\n"),
            "run.csv:2: x_m: '1e400' is out of range");
}

TEST(DigitisedCsvTest, RejectsHugeValues) {
  const std::string msg = ErrorOf(std::string(kHeader) + "0,0,2e9,0,1,1,1,ok\n");
  EXPECT_NE(msg.find("run.csv:2: z_m: 2e9 is implausibly large"), std::string::npos) << msg;
}

TEST(DigitisedCsvTest, RejectsNonPositiveSigma) {
  EXPECT_NE(ErrorOf(std::string(kHeader) + "0,0,0,0,1,0,1,ok\n").find("run.csv:2: sigma_z_m: 0 must be > 0"),
            std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kHeader) + "0,0,0,0,1,1,-0.3,ok\n")
                .find("run.csv:2: sigma_theta_deg: -0.3 must be > 0"),
            std::string::npos);
}

TEST(DigitisedCsvTest, RejectsUnknownStatus) {
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "0,0,0,0,1,1,1,bad\n"),
            "run.csv:2: status: unknown value 'bad' (expected ok or suspect)");
}

TEST(DigitisedCsvTest, RejectsTimesNotIncreasing) {
  const std::string equal = ErrorOf(std::string(kHeader) + "0.1,0,0,0,1,1,1,ok\n0.1,0,0,0,1,1,1,ok\n");
  EXPECT_NE(equal.find("run.csv:3: t_s: 0.1 is not after the previous sample's t_s (line 2)"),
            std::string::npos)
      << equal;
  const std::string back = ErrorOf(std::string(kHeader) + "0.2,0,0,0,1,1,1,ok\n# c\n0.1,0,0,0,1,1,1,ok\n");
  EXPECT_NE(back.find("run.csv:4: t_s"), std::string::npos) << back;
}

TEST(DigitisedCsvTest, RejectsWrongFieldCount) {
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "0,0,0,0,1,1,1\n"),
            "run.csv:2: expected 8 fields (as in the header), got 7");
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "0,0,0,0,1,1,1,ok,extra\n"),
            "run.csv:2: expected 8 fields (as in the header), got 9");
}

TEST(DigitisedCsvTest, RejectsUnterminatedQuote) {
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "0,0,0,0,1,1,1,\"ok\n"), "run.csv:2: unterminated quote");
}

TEST(DigitisedCsvTest, RejectsNonUtf8NamingLineAndColumn) {
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "0,0,0,0,1,1,1,o\xFFk\n"),
            "run.csv:2: column 16: not UTF-8 text (invalid byte)");
  // An overlong encoding of '/' is not valid UTF-8 either.
  EXPECT_EQ(ErrorOf("# \xC0\xAF\n"), "run.csv:1: column 3: not UTF-8 text (invalid byte)");
  // Valid multi-byte text is fine in comments.
  EXPECT_EQ(ParseDigitised(std::string("# \xCE\xB8 in degrees\n") + kHeader + "0,0,0,0,1,1,1,ok\n", "a.csv")
                .comments.at(0),
            "\xCE\xB8 in degrees");
}

// Found by fuzzing: a lone CR inside a column name could not be written
// back as it was read.
TEST(DigitisedCsvTest, RejectsControlCharacters) {
  EXPECT_EQ(ErrorOf("t_s\r/status,x_m\n"), "run.csv:1: column 4: control character 0x0D");
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "0,0,0,0,1,1,1,ok\x1b\n"),
            "run.csv:2: column 17: control character 0x1B");
}

TEST(DigitisedCsvTest, RejectsUnknownFormatVersion) {
  EXPECT_NE(ErrorOf("# ejectid-digitised/2\n").find("run.csv:1: unsupported format version"),
            std::string::npos);
}

// ejectid's digitiser says how it measured the pose: the camera's centre and
// the seat targets (a "# pose:" comment) and, per sample, which targets the
// rigid fit used (column pose_targets). Both read back as written.
constexpr char kPoseComment[] =
    "# pose: camera 1 30 8; axes -1 0 0 0 0 -1 0 -1 0; focal 1060 1062; "
    "target head -0.03 0.3 1.15; target base 0.4 0.3 0.07; target back -0.03 0.3 0.62\n";

TEST(DigitisedCsvTest, PoseSourceAndItsTargetsRoundTrip) {
  const std::string text = std::string(kPoseComment) +
                           "t_s,x_m,z_m,theta_deg,sigma_x_m,sigma_z_m,sigma_theta_deg,status,pose_targets\n"
                           "0,0,0,16,0.01,0.01,0.3,ok,head+base+back\n"
                           "0.002,0,0,16,0.01,0.01,0.3,suspect,back+head\n"
                           "0.004,0,0,16,0.01,0.01,0.3,ok,\n";
  const Record r = ParseDigitised(text, "pose.csv");
  ASSERT_TRUE(r.pose);
  EXPECT_TRUE(r.comments.empty());
  EXPECT_EQ(r.pose->camera_W, (std::array<double, 3>{1, 30, 8}));
  EXPECT_EQ(r.pose->R_KW, (std::array<double, 9>{-1, 0, 0, 0, 0, -1, 0, -1, 0}));
  EXPECT_EQ(r.pose->fy_px, 1062);
  ASSERT_EQ(r.pose->targets.size(), 3u);
  EXPECT_EQ(r.pose->targets[1].name, "base");
  EXPECT_EQ(r.pose->targets[1].p_S, (std::array<double, 3>{0.4, 0.3, 0.07}));
  EXPECT_EQ(r.samples[0].pose_targets, 7u);
  EXPECT_EQ(r.samples[1].pose_targets, 5u);  // head (bit 0) and back (bit 2)
  EXPECT_EQ(r.samples[2].pose_targets, 0u);  // empty: all
  EXPECT_TRUE(r.samples[0].extra.empty());
  const Record back = ParseDigitised(FormatDigitised(r), "again.csv");
  ASSERT_TRUE(back.pose);
  EXPECT_EQ(back.pose->camera_W, r.pose->camera_W);
  EXPECT_EQ(back.pose->R_KW, r.pose->R_KW);
  EXPECT_EQ(back.pose->fx_px, r.pose->fx_px);
  ASSERT_EQ(back.pose->targets.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(back.pose->targets[k].name, r.pose->targets[k].name);
    EXPECT_EQ(back.pose->targets[k].p_S, r.pose->targets[k].p_S);
  }
  EXPECT_EQ(back.samples[0].pose_targets, 7u);
  EXPECT_EQ(back.samples[1].pose_targets, 5u);
  EXPECT_EQ(back.samples[2].pose_targets, 7u);  // written out: all three
  // Without a pose comment, a pose_targets column is just another column.
  const Record other = ParseDigitised(
      "t_s,x_m,z_m,theta_deg,sigma_x_m,sigma_z_m,sigma_theta_deg,pose_targets\n"
      "0,0,0,16,0.01,0.01,0.3,a+b\n",
      "other.csv");
  EXPECT_FALSE(other.pose);
  EXPECT_EQ(other.samples[0].extra.at("pose_targets"), "a+b");
}

TEST(DigitisedCsvTest, RejectsAMalformedPoseNamingLineAndWhat) {
  const std::string row = "0,0,0,16,0.01,0.01,0.3,ok\n";
  const std::string cam = "camera 1 30 8; axes -1 0 0 0 0 -1 0 -1 0; focal 1060 1060; ";
  const std::string two = "target head 0 0.3 1; target base 0 0.3 0";
  auto with_pose = [&](const std::string& pose) { return "# pose: " + pose + "\n" + kHeader + row; };
  EXPECT_EQ(ErrorOf(with_pose(two)),
            "run.csv:1: pose: expected 'camera X Y Z' as part 1, got 'target head 0 0.3 1'");
  EXPECT_EQ(ErrorOf(with_pose("camera 1 30 8; focal 1060 1060; " + two)),
            "run.csv:1: pose: expected 'axes R00 R01 .. R22' as part 2, got 'focal 1060 1060'");
  EXPECT_EQ(ErrorOf(with_pose("camera 1 30 8; axes 1 0 0 0 1 0 0 1 0; focal 1060 1060; " + two)),
            "run.csv:1: pose: axes: the rows are not orthonormal (not a rotation)");
  EXPECT_EQ(ErrorOf(with_pose("camera 1 30 8; axes 1 0 0 0 0 -1 0 -1 0; focal 1060 1060; " + two)),
            "run.csv:1: pose: axes: a reflection, not a rotation");
  EXPECT_EQ(ErrorOf(with_pose("camera 1 30 8; axes -1 0 0 0 0 -1 0 -1 0; focal 1060 0; " + two)),
            "run.csv:1: pose: focal: must be > 0 px");
  EXPECT_EQ(ErrorOf(with_pose(cam + "target head 0 0.3")),
            "run.csv:1: pose: expected 'target NAME X Y Z' (m, seat axes), got 'target head 0 0.3'");
  EXPECT_NE(
      ErrorOf(with_pose(cam + "target head 0 x 1; target base 0 0.3 0")).find("run.csv:1: pose: target head"),
      std::string::npos);
  EXPECT_NE(ErrorOf(with_pose("camera 1 nan 8; axes -1 0 0 0 0 -1 0 -1 0; focal 1 1; " + two))
                .find("run.csv:1: pose: camera"),
            std::string::npos);
  EXPECT_EQ(ErrorOf(with_pose(cam + "target head 0 0.3 1")),
            "run.csv:1: pose: 1 targets; a rigid fit in the plane needs 2 to 32");
  EXPECT_EQ(ErrorOf(with_pose(cam + "target head 0 0.3 1; target head 0 0.3 0")),
            "run.csv:1: pose: target 'head' appears twice");
  EXPECT_EQ(ErrorOf(with_pose(cam + "target he+ad 0 0.3 1; target base 0 0.3 0")),
            "run.csv:1: pose: target name 'he+ad' may not contain '+'");
  EXPECT_EQ(ErrorOf(with_pose("camera 1 0.35 8; axes -1 0 0 0 0 -1 0 -1 0; focal 1 1; " + two)),
            "run.csv:1: pose: target 'head' lies within 0.1 m of the camera's plane y (its ray cannot be "
            "followed)");
  EXPECT_EQ(ErrorOf(std::string(kHeader) + "# pose: " + cam + two + "\n" + row),
            "run.csv:2: pose: the '# pose:' comment must come before the header row");
  EXPECT_EQ(ErrorOf(std::string(kPoseComment) + kPoseComment + kHeader + row),
            "run.csv:2: pose: a second '# pose:' comment");
}

// The reader's rule on a pose, which the digitiser asks before it writes
// one (a pose it would refuse is not written): "" for a usable pose.
TEST(DigitisedCsvTest, PoseProblemIsTheReadersRule) {
  PoseSource pose;
  pose.camera_W = {1, 30, 8};
  pose.R_KW = {-1, 0, 0, 0, 0, -1, 0, -1, 0};
  pose.targets = {{"head", {0, 0.3, 1}}, {"base", {0.4, 0.3, 0.07}}};
  EXPECT_EQ(PoseProblem(pose), "");
  PoseSource in_plane = pose;
  in_plane.targets[1].p_S[1] = 29.95;
  EXPECT_EQ(PoseProblem(in_plane),
            "target 'base' lies within 0.1 m of the camera's plane y (its ray cannot be followed)");
  PoseSource many = pose;
  while (many.targets.size() < 33)
    many.targets.push_back({"t" + std::to_string(many.targets.size()), {0, 0.3, 0}});
  EXPECT_EQ(PoseProblem(many), "33 targets; a rigid fit in the plane needs 2 to 32");
  PoseSource skew = pose;
  skew.R_KW[1] = 0.01;
  EXPECT_EQ(PoseProblem(skew), "axes: the rows are not orthonormal (not a rotation)");
  // What the reader refuses, the writer's comment would carry: the round trip
  // of a usable pose reads back, an unusable one fails naming the rule.
  Record r;
  r.pose = pose;
  r.samples.push_back(Sample{});
  r.samples[0].sigma_x_m = r.samples[0].sigma_z_m = r.samples[0].sigma_theta_deg = 0.01;
  EXPECT_TRUE(ParseDigitised(FormatDigitised(r), "ok.csv").pose);
  r.pose = in_plane;
  EXPECT_NE(ErrorOf(FormatDigitised(r)).find("lies within 0.1 m of the camera's plane y"), std::string::npos);
}

TEST(DigitisedCsvTest, RejectsPoseTargetsThePoseDoesNotDeclare) {
  const std::string header = "t_s,x_m,z_m,theta_deg,sigma_x_m,sigma_z_m,sigma_theta_deg,pose_targets\n";
  EXPECT_EQ(ErrorOf(std::string(kPoseComment) + header + "0,0,0,16,0.01,0.01,0.3,head+seat\n"),
            "run.csv:3: pose_targets: 'seat' is not a target of the '# pose:' comment");
  EXPECT_EQ(ErrorOf(std::string(kPoseComment) + header + "0,0,0,16,0.01,0.01,0.3,head\n"),
            "run.csv:3: pose_targets: 'head' names fewer than 2 targets (a rigid fit needs 2)");
  EXPECT_EQ(ErrorOf(std::string(kPoseComment) + header + "0,0,0,16,0.01,0.01,0.3,head+head\n"),
            "run.csv:3: pose_targets: 'head' twice");
}

}  // namespace
}  // namespace ejectid::digitised
