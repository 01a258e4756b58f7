#pragma once
// The concealed-effect proof at the digitised level: the true run (with an
// effect in its own physics, synthetic/truth_effects.h) sampled at the film's
// frame times with Gaussian digitiser noise, handed to identify with the
// case's declared knowledge only, and what the diagnosis named.

#include <functional>
#include <string>
#include <vector>

#include "digitised/digitised_csv.h"
#include "identify/identify.h"
#include "synthetic/truth_effects.h"

namespace ejectid::synthetic {

struct Noise {
  double x_m = 0.005, z_m = 0.005, theta_deg = 0.3;
};

// Frames at the true frame rate over [-pre_roll, duration], stamped with the
// declared times, with independent Gaussian errors of `noise` (and those
// sigmas in the record).
digitised::Record SyntheticRecord(const synthetic::Truth& truth, unsigned seed, const Noise& noise,
                                  double duration_s = 1.5);

// The off-nominal seat of the recovery studies and tests: the catapult 4 %
// weaker and the whole rocket profile 5 % stronger than `seat` says, the
// declared wind as the true one, 500 fps.
synthetic::Truth OffNominalTruth(const model::SeatDefinition& seat, const model::Flight& flight,
                                 double wind_mps = 0.0);

// What identify is given for a synthetic record: the seat, the flight and the
// wind the case declares, and the record; nothing of the truth.
identify::IdentifyRequest DeclaredRequest(const std::string& case_id, const model::SeatDefinition& seat,
                                          const model::Flight& flight, double declared_wind_mps,
                                          digitised::Record record);

struct ConcealedOutcome {
  std::string truth_id, expected;
  // Every effect kept, sorted and joined by "+" (and "fallback"); "unexplained"
  // when none is but the diagnosis says the model does not fit; or "none".
  std::string named;
  std::string verdict;
  double seconds = 0;
  std::array<double, 3> rms_nominal{}, rms_final{};  // x m, z m, theta deg
};

// `distort`, when given, changes the record before the fit (an error of the
// camera rather than physics of the seat, say); `priors` are what the range
// knows from elsewhere (`--prior`: a bench test of the catapult, say).
ConcealedOutcome RunConcealed(const std::string& truth_id, double value, unsigned seed,
                              const Noise& noise = {},
                              const std::function<void(digitised::Record*)>& distort = {},
                              const std::vector<identify::PriorSpec>& priors = {});

}  // namespace ejectid::synthetic
