# Synthetic truth: the true physics of concealed effects that rendered films
# and digitised test records carry, kept apart from the diagnosis library in
# identify/ (docs/concealed-effects.md).
add_library(ejectid_truth truth_effects.cc)
target_link_libraries(ejectid_truth PUBLIC ejectid_model ejectid_common fmt::fmt)
ejectid_test(truth_effects_test truth_effects_test.cc LIBS ejectid_truth)

# Concealed-effect records at the digitised level (truth physics of their own,
# Gaussian digitiser noise, the case's declared knowledge only), for the slow
# tests and the study programs in tools/.
if(EJECTID_SLOW_TESTS)
  add_library(ejectid_concealed concealed.cc)
  target_link_libraries(ejectid_concealed PUBLIC ejectid_identify ejectid_truth)
endif()
