if(EJECTID_SLOW_TESTS)
  # Coverage of the percentile bands of `ejectid simulate --samples`
  # (docs/accuracy/bands.md).
  add_library(ejectid_band_coverage coverage.cc)
  target_link_libraries(ejectid_band_coverage PUBLIC ejectid_model)
  ejectid_test(band_coverage_test band_coverage_test.cc
    LIBS ejectid_band_coverage ejectid_concealed LABELS slow)
  # The check on a rendered case: band_check BANDS.csv TRUTH_TRAJECTORY.csv IDENTIFY_RUN_DIR
  add_executable(band_check band_check.cc)
  target_link_libraries(band_check PRIVATE ejectid_band_coverage ejectid_reports ejectid_digitised)
endif()
# simulate --samples through build/ejectid.
ejectid_test(simulate_bands_test simulate_bands_test.cc LIBS ejectid_model ejectid_reports)
