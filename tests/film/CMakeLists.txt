# The digitiser on the demo's kind of film, rendered and digitised through
# build/ejectid (slow: a 1.5 s film is rendered).
ejectid_test(demo_film_test demo_film_test.cc
  LIBS ejectid_case ejectid_digitised nlohmann_json::nlohmann_json fmt::fmt LABELS slow)
# Recovery of an off-nominal seat from its rendered, digitised film (slow).
ejectid_test(film_recovery_test film_recovery_test.cc LIBS nlohmann_json::nlohmann_json LABELS slow)
# Concealed effects on rendered films that the digitised suite does not
# exercise: the late parachutes named as the later start that fits best,
# rail friction against a bench test of the catapult (slow: each rendered,
# digitised and diagnosed, ~1.5 and ~1 min).
ejectid_test(concealed_film_test concealed_film_test.cc LIBS nlohmann_json::nlohmann_json LABELS slow)
# The digitiser on a short, small film from the independent renderer
# (tests/oracle/film), scored against its truth with the range-b aims
# (slow: ~25 s of rendering in Python, then digitise).
ejectid_test(oracle_film_test oracle_film_test.cc LABELS slow)
# The digitiser on the renderer's range style (render --style range: another
# range's film), 0.3 s rendered, digitised and scored against the render's
# truth with the aims of issue 23 (slow: ~13 s).
ejectid_test(range_film_test range_film_test.cc
  LIBS ejectid_case ejectid_digitised nlohmann_json::nlohmann_json fmt::fmt LABELS slow)
# score_film RENDER_DIR DIGITISED.csv: the same score of any render's record.
add_executable(score_film score_film.cc)
target_include_directories(score_film PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(score_film PRIVATE ejectid_case ejectid_digitised nlohmann_json::nlohmann_json fmt::fmt)
