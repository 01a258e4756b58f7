# The concealed-effect proof at the digitised level (truth physics of its
# own, Gaussian digitiser noise, the case's declared knowledge only).
add_library(ejectid_concealed concealed.cc)
target_link_libraries(ejectid_concealed PUBLIC ejectid_identify ejectid_truth)
add_executable(concealed_suite concealed_suite.cc)
target_link_libraries(concealed_suite PRIVATE ejectid_concealed)
ejectid_test(concealed_effects_test concealed_effects_test.cc LIBS ejectid_concealed ejectid_reports LABELS slow)
# One concealed case, its run folder written where EJECTID_CONCEALED_OUT says:
#   one_case EFFECT [VALUE] [SEED]
add_executable(one_case one_case.cc)
target_link_libraries(one_case PRIVATE ejectid_concealed)
ejectid_test(identify_recovery_test identify_recovery_test.cc LIBS ejectid_concealed LABELS slow)
# Coverage of the stated 95 % intervals over seeds (docs/accuracy/identify.md).
add_executable(coverage_study coverage_study.cc)
target_link_libraries(coverage_study PRIVATE ejectid_concealed)
# What a record can say about the pitch damping C_D, by scenario
# (docs/accuracy/identify.md):   damping_study SEEDS SCENARIO...
add_executable(damping_study damping_study.cc)
target_link_libraries(damping_study PRIVATE ejectid_concealed)
# Several films in one fit (identify --also): shared seat, each film's own nuisances.
ejectid_test(identify_joint_test identify_joint_test.cc LIBS ejectid_concealed LABELS slow)
# The same proof at the film level: render, digitise, identify, diagnose
# through build/ejectid (docs/accuracy/diagnosis.md):
#   EJECTID_BIN=build/ejectid film_suite OUT_DIR [SEEDS] [NULL_SEEDS] [FIRST_SEED] [EFFECT,...]
add_executable(film_suite film_suite.cc)
target_link_libraries(film_suite PRIVATE ejectid_truth nlohmann_json::nlohmann_json)
# Development probe: the cost profile along one effect parameter on a concealed case.
#   probe EFFECT SEED PARAM VALUE...
add_executable(probe probe.cc)
target_link_libraries(probe PRIVATE ejectid_concealed)
# The diagnosis' refit from several starts along the effect (late parachutes).
ejectid_test(refit_starts_test refit_starts_test.cc LIBS ejectid_concealed LABELS slow)

# Development probe: every candidate's score, share and decision on one case.
#   apparent_check EFFECT VALUE DIGITISED.csv: the observation model
#   (identify/apparent_pose.h) against a rendered film's digitised record.
add_executable(apparent_check apparent_check.cc)
target_link_libraries(apparent_check PRIVATE ejectid_concealed)
#   candidates_probe EFFECT SEED [VALUE]
add_executable(candidates_probe candidates_probe.cc)
target_link_libraries(candidates_probe PRIVATE ejectid_concealed)
