#include "model/seat_definition.h"

#include <gtest/gtest.h>

#include <cmath>
#include <regex>
#include <string>

#include "common/input_error.h"
#include "model/k36dm_yaml.h"

namespace ejectid::model {
namespace {

std::string Builtin() { return kK36dmYaml; }

// Expects ParseSeatDefinition to throw an InputError whose message names `field`.
void ExpectRejected(const std::string& yaml, const std::string& field) {
  try {
    ParseSeatDefinition(yaml, "seat.yaml");
    FAIL() << "accepted a seat file that should name " << field;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("seat.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(SeatDefinition, BuiltinHasEveryParameterWithASource) {
  const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  EXPECT_EQ(def.name, "k36dm");
  EXPECT_DOUBLE_EQ(def.values[kPilotMass], 78.0);
  EXPECT_DOUBLE_EQ(def.values[kRailLength], 1.045);
  for (int i = 0; i < kNumParams; ++i) EXPECT_FALSE(def.sources[i].empty()) << ParamInfos()[i].name;
}

TEST(SeatDefinition, AeroTablesMatchTheNotesAnchors) {
  const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  EXPECT_NEAR(def.aero.ca(0.0), 0.6, 1e-9);
  EXPECT_NEAR(def.aero.ca(M_PI), -0.8, 1e-9);
  EXPECT_NEAR(def.aero.cn(M_PI / 2), 0.55, 1e-9);
  // Periodic: +180 and -180 deg are the same point.
  EXPECT_NEAR(def.aero.cm(M_PI - 1e-9), def.aero.cm(-M_PI + 1e-9), 1e-6);
}

TEST(SeatDefinition, UnknownBuiltinIsAnInputError) {
  EXPECT_THROW(BuiltinSeatDefinition("aces2"), InputError);
}

TEST(SeatDefinition, MissingFieldIsNamed) {
  const std::string yaml = std::regex_replace(Builtin(), std::regex("  I_y_kgm2: .*\n"), "");
  ExpectRejected(yaml, "parameters.I_y_kgm2");
}

TEST(SeatDefinition, NegativeMassIsNamed) {
  const std::string yaml =
      std::regex_replace(Builtin(), std::regex("m_pilot_kg: \\{value: 78"), "m_pilot_kg: {value: -78");
  ExpectRejected(yaml, "parameters.m_pilot_kg.value");
}

// Where the pilot sits is what the `mass` effect puts a difference in his
// mass at: a seat definition must say it, within bounds.
TEST(SeatDefinition, PilotPositionIsRequiredAndBounded) {
  ExpectRejected(std::regex_replace(Builtin(), std::regex("  z_pilot_m: .*\n"), ""), "parameters.z_pilot_m");
  ExpectRejected(
      std::regex_replace(Builtin(), std::regex("k_pilot_m: \\{value: 0.30"), "k_pilot_m: {value: -0.3"),
      "parameters.k_pilot_m.value");
}

TEST(SeatDefinition, NanInATableIsNamed) {
  const std::string yaml = std::regex_replace(Builtin(), std::regex("C_A: \\[-0.8000"), "C_A: [.nan");
  ExpectRejected(yaml, "aero.C_A[0]");
}

TEST(SeatDefinition, ErrorsGiveTheLine) {
  // The same reader as case.yaml's: the field, then its line.
  const std::string yaml =
      std::regex_replace(Builtin(), std::regex("T_I_N: \\{value: 27000"), "T_I_N: {value: .inf");
  try {
    ParseSeatDefinition(yaml, "seat.yaml");
    FAIL() << "accepted an infinite catapult force";
  } catch (const InputError& e) {
    EXPECT_TRUE(
        std::regex_search(e.what(), std::regex("^seat\\.yaml: parameters\\.T_I_N\\.value \\(line \\d+\\): "
                                               "'\\.inf' is not a finite number")))
        << e.what();
  }
  try {
    ParseSeatDefinition(std::regex_replace(Builtin(), std::regex("  C_D:"), "  C_DD:"), "seat.yaml");
    FAIL() << "accepted an unknown parameter";
  } catch (const InputError& e) {
    EXPECT_TRUE(
        std::regex_search(e.what(), std::regex("parameters\\.C_DD \\(line \\d+\\): unknown parameter")))
        << e.what();
  }
}

TEST(SeatDefinition, TextInANumberIsNamed) {
  const std::string yaml =
      std::regex_replace(Builtin(), std::regex("T_I_N: \\{value: 27000"), "T_I_N: {value: strong");
  ExpectRejected(yaml, "parameters.T_I_N.value");
}

TEST(SeatDefinition, ShortTableIsNamed) {
  const std::string yaml = std::regex_replace(Builtin(), std::regex("C_N: \\[-0.0000, "), "C_N: [");
  ExpectRejected(yaml, "aero.C_N");
}

TEST(SeatDefinition, UnknownParameterIsNamed) {
  const std::string yaml = std::regex_replace(Builtin(), std::regex("parameters:\n"),
                                              "parameters:\n  warp_factor: {value: 9, source: x}\n");
  ExpectRejected(yaml, "parameters.warp_factor");
}

TEST(SeatDefinition, MappingAsAKeyIsAnInputError) {
  // Found by fuzzing: yaml-cpp threw from as<std::string>() on a complex key.
  const std::string yaml = std::regex_replace(Builtin(), std::regex("parameters:\n"),
                                              "parameters:\n  ? {a: 1}: {value: 1, source: x}\n");
  EXPECT_THROW(ParseSeatDefinition(yaml, "seat.yaml"), InputError);
}

TEST(SeatDefinition, MalformedYamlNamesTheLine) {
  try {
    ParseSeatDefinition("format: ejectid-seat/1\nname: [unclosed\n", "seat.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("seat.yaml:"), std::string::npos) << e.what();
  }
}

TEST(SeatDefinition, MissingFileIsNamed) {
  EXPECT_THROW(ReadSeatDefinition("/nonexistent/seat.yaml"), InputError);
}

TEST(SeatDefinition, EmptyOrTruncatedFileIsAnInputError) {
  EXPECT_THROW(ParseSeatDefinition("", "seat.yaml"), InputError);
  EXPECT_THROW(ParseSeatDefinition("   \n# only a comment\n", "seat.yaml"), InputError);
  // Cut in the middle of the parameters: whatever is missing is named.
  const std::string all = Builtin();
  ExpectRejected(all.substr(0, all.find("I_y_kgm2")), "seat.yaml");
}

TEST(SeatDefinition, NonUtf8IsNamedByLineAndColumn) {
  std::string yaml = Builtin();
  const std::size_t at = yaml.find("name: ") + 6;
  yaml.insert(at, "\xff\xfe");
  ExpectRejected(yaml, "column");
}

TEST(SeatDefinition, InfiniteOrHugeValuesAreNamed) {
  ExpectRejected(std::regex_replace(Builtin(), std::regex("T_I_N: \\{value: 27000"), "T_I_N: {value: .inf"),
                 "parameters.T_I_N.value");
  ExpectRejected(std::regex_replace(Builtin(), std::regex("T_I_N: \\{value: 27000"), "T_I_N: {value: 1e300"),
                 "parameters.T_I_N.value");
  ExpectRejected(std::regex_replace(Builtin(), std::regex("T_I_N: \\{value: 27000"), "T_I_N: {value: [1, 2]"),
                 "parameters.T_I_N.value");
}

// A value with a tolerance: `sd` is read beside value and source; without it
// the tolerance is 0 (none). chute_shape may be left out (the smoothstep).
TEST(SeatDefinition, ToleranceIsReadAndOptional) {
  const SeatDefinition plain = BuiltinSeatDefinition("k36dm");
  for (int i = 0; i < kNumParams; ++i) EXPECT_EQ(plain.sd[i], 0.0) << ParamInfos()[i].name;
  EXPECT_EQ(plain.values[kChuteShape], 0.0);
  const SeatDefinition def =
      ParseSeatDefinition(std::regex_replace(Builtin(), std::regex("m_pilot_kg: \\{value: 78,"),
                                             "m_pilot_kg: {value: 80, sd: 2.5,"),
                          "seat.yaml");
  EXPECT_DOUBLE_EQ(def.values[kPilotMass], 80.0);
  EXPECT_DOUBLE_EQ(def.sd[kPilotMass], 2.5);
  EXPECT_EQ(def.sd[kSeatMass], 0.0);
  const SeatDefinition shaped = ParseSeatDefinition(
      std::regex_replace(
          Builtin(), std::regex("parameters:\n"),
          "parameters:\n  chute_shape: {value: -1, sd: 0.5, source: \"assumption: linear fill\"}\n"),
      "seat.yaml");
  EXPECT_DOUBLE_EQ(shaped.values[kChuteShape], -1.0);
  EXPECT_DOUBLE_EQ(shaped.sd[kChuteShape], 0.5);
}

// The catapult's open forms may be left out: a step (rise 0) pushing until
// t_I (share after rail exit 1), the paper's model.
TEST(SeatDefinition, CatapultFormsDefaultToThePapersModel) {
  const SeatDefinition plain = BuiltinSeatDefinition("k36dm");
  EXPECT_EQ(plain.values[kCatapultRise], 0.0);
  EXPECT_EQ(plain.values[kCatapultExitPush], 1.0);
  const SeatDefinition vented = ParseSeatDefinition(
      std::regex_replace(Builtin(), std::regex("parameters:\n"),
                         "parameters:\n  catapult_exit_push: {value: 0, source: \"assumption: vents at rail "
                         "exit\"}\n  catapult_rise_s: {value: 0.01, sd: 0.004, source: \"range\"}\n"),
      "seat.yaml");
  EXPECT_EQ(vented.values[kCatapultExitPush], 0.0);
  EXPECT_DOUBLE_EQ(vented.values[kCatapultRise], 0.01);
  EXPECT_DOUBLE_EQ(vented.sd[kCatapultRise], 0.004);
  ExpectRejected(std::regex_replace(Builtin(), std::regex("parameters:\n"),
                                    "parameters:\n  catapult_rise_s: {value: 0.2, source: \"x\"}\n"),
                 "parameters.catapult_rise_s.value");
}

TEST(SeatDefinition, BadToleranceIsNamedWithItsLine) {
  auto with = [](const std::string& sd) {
    return std::regex_replace(Builtin(), std::regex("m_pilot_kg: \\{value: 78,"),
                              "m_pilot_kg: {value: 78, sd: " + sd + ",");
  };
  for (const char* bad : {"0", "-2", ".nan", ".inf", "heavy", "[1, 2]", "1000"}) {
    try {
      ParseSeatDefinition(with(bad), "seat.yaml");
      FAIL() << "accepted sd " << bad;
    } catch (const InputError& e) {
      EXPECT_TRUE(std::regex_search(
          e.what(), std::regex("^seat\\.yaml: parameters\\.m_pilot_kg\\.sd \\(line \\d+\\): ")))
          << bad << ": " << e.what();
    }
  }
  // A misspelt key is refused, not read as "no tolerance".
  ExpectRejected(std::regex_replace(Builtin(), std::regex("m_pilot_kg: \\{value: 78,"),
                                    "m_pilot_kg: {value: 78, tolerance: 2,"),
                 "tolerance");
  // An entry that is not a mapping.
  ExpectRejected(std::regex_replace(Builtin(), std::regex("m_pilot_kg: \\{value: 78, source: \"[^\"]*\"\\}"),
                                    "m_pilot_kg: 78"),
                 "parameters.m_pilot_kg");
}

}  // namespace
}  // namespace ejectid::model
