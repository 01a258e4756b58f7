# The digitiser on the demo's kind of film, rendered and digitised through
# build/ejectid (slow: a 1.5 s film is rendered).
ejectid_test(demo_film_test demo_film_test.cc LIBS ejectid_digitised LABELS slow)
# Recovery of an off-nominal seat from its rendered, digitised film (slow).
ejectid_test(film_recovery_test film_recovery_test.cc LIBS nlohmann_json::nlohmann_json LABELS slow)
# The late parachutes of a rendered film named as the later start that fits
# best (slow: rendered, digitised and diagnosed, ~1.5 min).
ejectid_test(late_chutes_film_test late_chutes_film_test.cc LIBS nlohmann_json::nlohmann_json LABELS slow)
