#pragma once
// fitted.json: the identified parameters, which `ejectid identify` writes
// and `ejectid simulate --params` reads for forward simulation.
//
//   {"format": "ejectid-fitted/1", "seat": "k36dm",
//    "parameters": {"T_I_N": 27150.0, ...},          every model parameter
//    "free": ["T_I_N", ...],                         those the fit estimated
//    "covariance": {"names": [...], "matrix": [[...]]}, of the determined free ones
//    "undetermined": ["eff_chute_drag"],             free ones the film did not determine
//    "effects": ["headrest_impulse"]}                  the effects kept

#include <filesystem>
#include <string>
#include <vector>

#include "model/params.h"

namespace ejectid::model {

struct FittedParams {
  std::string seat;
  ParamVector<double> values{};
  std::vector<std::string> free;
  std::vector<std::string> cov_names;
  std::vector<std::vector<double>> covariance;
  // Free model parameters the fit could not determine: no sigma is known, so
  // they are in no covariance row and forward draws hold them at their value.
  std::vector<std::string> undetermined;
  std::vector<std::string> effects;
};

// Throws InputError naming the file and the key on anything malformed: an
// unknown parameter, a missing one, a non-finite value, a covariance that is
// not square or not symmetric, an undetermined parameter that is not free or
// that has a covariance row.
FittedParams ReadFittedParams(const std::filesystem::path& file);
FittedParams ParseFittedParams(const std::string& text, const std::string& name);
// Writes only what ParseFittedParams accepts: throws InputError naming the
// file and the key (and leaves the file untouched) otherwise.
void WriteFittedParams(const FittedParams& fitted, const std::filesystem::path& file);

}  // namespace ejectid::model
