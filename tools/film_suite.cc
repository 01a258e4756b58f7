// The concealed-effect suite at the film level: for every truth effect of
// synthetic/truth_effects.h (and null cases, and two effects at once) a film is
// rendered with the effect in the true run (`ejectid render --effect`; the
// case says nothing of it), then digitised, identified and diagnosed
// (`ejectid identify`), and what report.json's diagnosis names is tallied.
// Prints a Markdown table, the confusion matrix and the false-alarm rate.
//   film_suite OUT_DIR [SEEDS_PER_EFFECT] [NULL_SEEDS] [FIRST_SEED] [EFFECT,...]
// Needs EJECTID_BIN (or ejectid on PATH). Each case takes a few minutes.

#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "synthetic/truth_effects.h"
#include "tools/suite_tally.h"

namespace {

namespace fs = std::filesystem;

int Run(const std::string& args, const fs::path& log) {
  const char* bin = std::getenv("EJECTID_BIN");
  const std::string cmd = std::string(bin ? bin : "ejectid") + " " + args + " >>'" + log.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct Case {
  std::vector<std::string> truth_ids;  // empty: null case
  std::set<std::string> expected;      // library ids, "fallback", or empty for "none"
};

}  // namespace

int main(int argc, char** argv) {
  using ejectid::synthetic::TruthEffects;
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: film_suite OUT_DIR [SEEDS_PER_EFFECT] [NULL_SEEDS] [FIRST_SEED] [EFFECT,...]\n");
    return 2;
  }
  const fs::path root = argv[1];
  const int seeds = argc > 2 ? std::atoi(argv[2]) : 1;
  const int null_seeds = argc > 3 ? std::atoi(argv[3]) : 3;
  const int first_seed = argc > 4 ? std::atoi(argv[4]) : 201;
  std::set<std::string> only;
  if (argc > 5) {
    std::stringstream s(argv[5]);
    for (std::string id; std::getline(s, id, ',');) only.insert(id);
  }
  std::vector<std::pair<Case, int>> cases;  // case, number of seeds
  std::map<std::string, std::string> expected_of;
  for (const auto& e : TruthEffects()) expected_of[e.id] = e.expected_library_id;
  for (const auto& e : TruthEffects()) {
    if (!only.empty() && !only.count(e.id)) continue;
    Case c;
    if (e.id != "none") {
      c.truth_ids = {e.id};
      c.expected = {e.expected_library_id};
    }
    cases.emplace_back(c, e.id == "none" ? null_seeds : seeds);
  }
  // Two effects at once: the headrest charge with an undeclared headwind.
  if (only.empty() || only.count("pair")) {
    Case pair;
    pair.truth_ids = {"headrest_charge", "headwind"};
    pair.expected = {expected_of["headrest_charge"], expected_of["headwind"]};
    cases.emplace_back(pair, seeds);
  }

  fs::create_directories(root);
  ejectid::tools::SuiteTally tally;
  std::printf("| truth | seed | expected | named | s | verdict |\n|---|---|---|---|---|---|\n");
  for (const auto& [c, n] : cases) {
    std::string truth = "none", effect_args;
    if (!c.truth_ids.empty()) truth.clear();
    for (const auto& id : c.truth_ids) {
      truth += (truth.empty() ? "" : "+") + id;
      effect_args += " --effect " + id;
    }
    for (int k = 0; k < n; ++k) {
      const int seed = first_seed + k;
      const fs::path dir = root / (truth + "-" + std::to_string(seed));
      const fs::path log = root / (truth + "-" + std::to_string(seed) + ".log");
      fs::remove_all(dir);
      fs::remove(log);
      const auto t0 = std::chrono::steady_clock::now();
      std::string named;
      std::string verdict;
      if (Run("render --out '" + (dir / "film").string() + "' --seed " + std::to_string(seed) + effect_args,
              log) != 0) {
        named = "render failed";
      } else if (Run("identify '" + (dir / "film" / "case").string() + "' --out '" + (dir / "run").string() +
                         "'",
                     log) != 0) {
        named = "identify failed";
      } else {
        std::ifstream in(dir / "run" / "report.json");
        const nlohmann::json r = nlohmann::json::parse(in);
        const nlohmann::json& d = r.at("diagnosis");
        std::set<std::string> got;
        for (const auto& a : d.value("effects_added", nlohmann::json::array()))
          got.insert(a.at("id").get<std::string>());
        if (d.contains("fallback") && !d["fallback"].is_null())
          got.insert(ejectid::synthetic::FallbackLabel(c.truth_ids, d["fallback"].value("t_centre_s", -1.0)));
        if (d.value("outcome", "") == "unexplained") got.insert("unexplained");
        named = ejectid::synthetic::JoinEffectIds(got);
        verdict = d.value("verdict", "");
      }
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const std::string exp = ejectid::synthetic::JoinEffectIds(c.expected);
      tally.Add(exp, named, c.truth_ids.empty());
      std::printf("| %s | %d | %s | %s | %.0f | %s |\n", truth.c_str(), seed, exp.c_str(), named.c_str(),
                  secs, verdict.c_str());
      std::fflush(stdout);
    }
  }
  tally.Print();
  return 0;
}
