# Study programs: suites, coverage and probes behind the accuracy docs.
# None is a test; each prints what it measured (docs/accuracy/).

# The digitised-level suite:   concealed_suite SEEDS [NULL_SEEDS] [FIRST_SEED]
add_executable(concealed_suite concealed_suite.cc)
target_link_libraries(concealed_suite PRIVATE ejectid_concealed)
# One concealed case, its run folder written where EJECTID_CONCEALED_OUT says:
#   one_case EFFECT [VALUE] [SEED]
add_executable(one_case one_case.cc)
target_link_libraries(one_case PRIVATE ejectid_concealed)
# Coverage of the stated 95 % intervals over seeds (docs/accuracy/identify.md).
add_executable(coverage_study coverage_study.cc)
target_link_libraries(coverage_study PRIVATE ejectid_concealed)
# What a record can say about the pitch damping C_D, by scenario
# (docs/accuracy/identify.md):   damping_study SEEDS SCENARIO...
add_executable(damping_study damping_study.cc)
target_link_libraries(damping_study PRIVATE ejectid_concealed)
# The proof at the film level: render, digitise, identify, diagnose through
# build/ejectid (docs/accuracy/diagnosis.md):
#   EJECTID_BIN=build/ejectid film_suite OUT_DIR [SEEDS] [NULL_SEEDS] [FIRST_SEED] [EFFECT,...]
add_executable(film_suite film_suite.cc)
target_link_libraries(film_suite PRIVATE ejectid_truth nlohmann_json::nlohmann_json)
# The cost profile along one effect parameter on a concealed case:
#   probe EFFECT SEED PARAM VALUE...
add_executable(probe probe.cc)
target_link_libraries(probe PRIVATE ejectid_concealed)
# The observation model (identify/apparent_pose.h) against a rendered film's
# digitised record:   apparent_check EFFECT VALUE DIGITISED.csv
add_executable(apparent_check apparent_check.cc)
target_link_libraries(apparent_check PRIVATE ejectid_concealed)
# Every candidate's score, share and decision on one case:
#   candidates_probe EFFECT SEED [VALUE]
add_executable(candidates_probe candidates_probe.cc)
target_link_libraries(candidates_probe PRIVATE ejectid_concealed)
