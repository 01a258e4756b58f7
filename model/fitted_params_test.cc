#include "model/fitted_params.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/input_error.h"
#include "model/seat_definition.h"

namespace ejectid::model {
namespace {

nlohmann::json Valid() {
  FittedParams f;
  f.seat = "k36dm";
  f.values = BuiltinSeatDefinition("k36dm").values;
  f.free = {"T_I_N", "C_D"};
  f.cov_names = {"T_I_N", "C_D"};
  f.covariance = {{100.0, 0.5}, {0.5, 0.01}};
  const std::string path = testing::TempDir() + "/fitted.json";
  WriteFittedParams(f, path);
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

void ExpectRejected(const nlohmann::json& j, const std::string& key) {
  try {
    ParseFittedParams(j.dump(), "fitted.json");
    FAIL() << "accepted; should name " << key;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fitted.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  }
}

TEST(FittedParams, RoundTrips) {
  const nlohmann::json j = Valid();
  const FittedParams f = ParseFittedParams(j.dump(), "fitted.json");
  EXPECT_DOUBLE_EQ(f.values[kTI], 27000.0);
  ASSERT_EQ(f.cov_names.size(), 2u);
  EXPECT_DOUBLE_EQ(f.covariance[0][1], 0.5);
}

// A file without chute_shape (written by a model that had no fill-curve
// shape) reads as the smoothstep it used; a non-number there is refused.
TEST(FittedParams, ChuteShapeMayBeAbsent) {
  nlohmann::json j = Valid();
  j["parameters"]["chute_shape"] = -0.5;
  EXPECT_DOUBLE_EQ(ParseFittedParams(j.dump(), "fitted.json").values[kChuteShape], -0.5);
  j["parameters"].erase("chute_shape");
  EXPECT_EQ(ParseFittedParams(j.dump(), "fitted.json").values[kChuteShape], 0.0);
  j["parameters"]["chute_shape"] = "square";
  ExpectRejected(j, "parameters.chute_shape");
}

// A file of a model without the side tables' asymmetry reads as none.
TEST(FittedParams, SideAsymmetryMayBeAbsent) {
  nlohmann::json j = Valid();
  j["parameters"]["eff_side_Cl"] = 0.004;
  EXPECT_DOUBLE_EQ(ParseFittedParams(j.dump(), "fitted.json").values[kEffSideCl], 0.004);
  j["parameters"].erase("eff_side_Cl");
  j["parameters"].erase("eff_side_Cn");
  const FittedParams f = ParseFittedParams(j.dump(), "fitted.json");
  EXPECT_EQ(f.values[kEffSideCl], 0.0);
  EXPECT_EQ(f.values[kEffSideCn], 0.0);
  j["parameters"]["eff_side_Cn"] = "left";
  ExpectRejected(j, "parameters.eff_side_Cn");
}

TEST(FittedParams, BadInputNamesTheKey) {
  nlohmann::json j = Valid();
  j["parameters"]["warp_factor"] = 9;
  ExpectRejected(j, "parameters.warp_factor");
  j = Valid();
  j["parameters"].erase("T_I_N");
  ExpectRejected(j, "parameters.T_I_N");
  j = Valid();
  j["parameters"]["C_D"] = "two";
  ExpectRejected(j, "parameters.C_D");
  j = Valid();
  j["parameters"]["C_D"] = 1e300;
  ExpectRejected(j, "parameters.C_D");
  j = Valid();
  j["covariance"]["matrix"][0][1] = 7.0;
  ExpectRejected(j, "covariance.matrix");
  j = Valid();
  j["covariance"]["matrix"].erase(1);
  ExpectRejected(j, "covariance.matrix");
  j = Valid();
  j["format"] = "ejectid-fitted/9";
  ExpectRejected(j, "format");
  j = Valid();
  j["format"] = 5;
  ExpectRejected(j, "format");
  j = Valid();
  j["seat"] = 5;
  ExpectRejected(j, "seat");
}

TEST(FittedParams, NotJsonOrMissingFileIsAnInputError) {
  EXPECT_THROW(ParseFittedParams("{\"format\": NaN}", "fitted.json"), InputError);
  EXPECT_THROW(ParseFittedParams("", "fitted.json"), InputError);
  EXPECT_THROW(ParseFittedParams("[1, 2]", "fitted.json"), InputError);
  // Found by fuzzing: a number too large for a double is an overflow, not a parse error.
  EXPECT_THROW(ParseFittedParams("{\"format\": -0.00017731e30835833788}", "fitted.json"), InputError);
  EXPECT_THROW(ReadFittedParams("/nonexistent/fitted.json"), InputError);
}

TEST(FittedParams, TruncatedOrNonUtf8FileIsAnInputError) {
  const std::string whole = Valid().dump(2);
  EXPECT_THROW(ParseFittedParams(whole.substr(0, whole.size() / 2), "fitted.json"), InputError);
  std::string bad = whole;
  bad.insert(bad.find("k36dm"), "\xc3\x28");  // an invalid two-byte sequence
  try {
    ParseFittedParams(bad, "fitted.json");
    FAIL() << "accepted invalid UTF-8";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fitted.json:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("column"), std::string::npos) << e.what();
  }
  // JSON has no infinities; a bare Infinity is not JSON.
  EXPECT_THROW(ParseFittedParams("{\"format\": \"ejectid-fitted/1\", \"parameters\": {\"C_D\": Infinity}}",
                                 "fitted.json"),
               InputError);
}

// A free parameter the film did not determine is listed apart, with no
// covariance row: a cut direction's zero variance would read as known exactly.
TEST(FittedParams, UndeterminedParametersRoundTripOutsideTheCovariance) {
  nlohmann::json j = Valid();
  j["free"] = {"T_I_N", "C_D", "eff_chute_drag"};
  j["undetermined"] = {"eff_chute_drag"};
  const FittedParams f = ParseFittedParams(j.dump(), "fitted.json");
  EXPECT_EQ(f.undetermined, std::vector<std::string>{"eff_chute_drag"});
  const std::string path = testing::TempDir() + "/undetermined.json";
  WriteFittedParams(f, path);
  const FittedParams back = ReadFittedParams(path);
  EXPECT_EQ(back.undetermined, f.undetermined);
  EXPECT_EQ(back.cov_names, f.cov_names);
  j.erase("undetermined");
  EXPECT_TRUE(ParseFittedParams(j.dump(), "fitted.json").undetermined.empty());
}

TEST(FittedParams, BadUndeterminedListNamesTheKey) {
  nlohmann::json j = Valid();
  j["undetermined"] = {"warp_factor"};
  ExpectRejected(j, "undetermined");
  j["undetermined"] = {"eff_chute_drag"};  // not free
  ExpectRejected(j, "undetermined");
  j["undetermined"] = {"C_D"};  // free, but with a covariance row
  ExpectRejected(j, "undetermined");
  j["undetermined"] = "C_D";
  ExpectRejected(j, "undetermined");
  j["undetermined"] = {5};
  ExpectRejected(j, "undetermined");
}

// The writer refuses what the reader would: a variance beyond the format's
// range leaves no file behind, rather than one simulate --params refuses.
TEST(FittedParams, WriterRefusesWhatTheReaderRefuses) {
  FittedParams f = ParseFittedParams(Valid().dump(), "fitted.json");
  f.covariance[0][0] = 2.2e12;
  const std::string path = testing::TempDir() + "/refused.json";
  std::remove(path.c_str());
  try {
    WriteFittedParams(f, path);
    FAIL() << "wrote a covariance the reader refuses";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("covariance.matrix[0]"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::ifstream(path).good());
}

}  // namespace
}  // namespace ejectid::model
