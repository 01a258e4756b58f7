#include "model/fitted_params.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fstream>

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
  EXPECT_THROW(ParseFittedParams("{\"format\": -0.00017731e30835833788}", "fitted.json"),
               InputError);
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

}  // namespace
}  // namespace ejectid::model
