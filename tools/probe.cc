// Development probe (not a test): the profile of the fit's cost along one
// library effect's parameter on a concealed case.
//   probe EFFECT SEED PARAM v1 v2 ...
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "identify/diagnose.h"
#include "synthetic/concealed.h"
using namespace ejectid;
int main(int argc, char** argv) {
  const std::string id = argv[1];
  const unsigned seed = atoi(argv[2]);
  const std::string pname = argv[3];
  static const model::SeatDefinition seat = model::BuiltinSeatDefinition("k36dm");
  model::Flight flight;
  flight.altitude_m = 2.6;
  synthetic::Truth truth = synthetic::NominalTruth(seat, flight, 0.0, 500.0);
  const synthetic::TruthEffect* effect = synthetic::FindTruthEffect(id);
  if (id != "none") synthetic::ApplyTruthEffect(*effect, effect->default_value, &truth);
  identify::IdentifyRequest req = synthetic::DeclaredRequest("probe", seat, flight, truth.declared_wind_mps,
                                                             synthetic::SyntheticRecord(truth, seed, {}));
  req.diagnose = false;
  identify::IdentifyOutcome o = identify::Identify(req);
  identify::Film film = o.film;
  const identify::FitResult& nom = o.nominal;
  const int g = identify::GlobalFromName(pname, 0);
  printf("nominal cost %.2f n %zu  %s nominal value %.5g\n", nom.cost, film.used.size(), pname.c_str(),
         nom.values[g]);
  identify::FitOptions opt;
  opt.reestimate_noise = false;
  opt.max_iterations = 80;
  for (int i = 4; i < argc; ++i) {
    identify::Values v = nom.values;
    v[g] = atof(argv[i]);
    identify::FitResult f = identify::Fit(film, v, nom.free, opt);
    std::vector<int> fr = nom.free;
    fr.push_back(g);
    identify::FitResult f2 = identify::Fit(film, v, fr, opt);
    printf("%s = %8.4g  profile cost %10.2f (lr %8.2f, it %d)   free from here: %8.4g cost %10.2f it %d %s\n",
           pname.c_str(), v[g], f.cost, 2 * (nom.cost - f.cost), f.iterations, f2.values[g], f2.cost,
           f2.iterations, f2.message.c_str());
    fflush(stdout);
  }
}
