// score_film RENDER_DIR DIGITISED.csv: a digitised record against the truth
// of `ejectid render --out RENDER_DIR` (tests/film/film_score.h), with the
// aims for another range's film. Exit 0 when they are met, 1 when not, 2 on
// bad input.
#include <exception>
#include <iostream>

#include "tests/film/film_score.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: score_film RENDER_DIR DIGITISED.csv\n";
    return 2;
  }
  try {
    const ejectid::testing::FilmScore s = ejectid::testing::ScoreFilm(argv[1], argv[2]);
    std::cout << s.Report();
    return s.AimsMet() ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "score_film: " << e.what() << "\n";
    return 2;
  }
}
