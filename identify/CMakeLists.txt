# The fit and the diagnosis: the only stage that links Ceres.
add_library(ejectid_identify fit.cc covariance.cc effects.cc diagnose.cc identify.cc
            simulator_jet.cc)
target_link_libraries(ejectid_identify PUBLIC ejectid_model ejectid_digitised ejectid_run_folder Ceres::ceres
                      glog::glog fmt::fmt nlohmann_json::nlohmann_json)
set(EJECTID_STAGE_LIBS ${EJECTID_STAGE_LIBS} ejectid_identify PARENT_SCOPE)
# The Jet simulator is where a fit spends its time (see EJECTID_HOT_EIGEN).
set_source_files_properties(simulator_jet.cc PROPERTIES COMPILE_DEFINITIONS "${EJECTID_HOT_EIGEN}"
                            COMPILE_OPTIONS "${EJECTID_HOT_FLAGS}")
# The joint fit's layout, evaluation, Jacobian and covariance records.
ejectid_test(fit_test fit_test.cc LIBS ejectid_identify)
if(EJECTID_BENCHMARKS)
  # Time of a 12-parameter fit, autodiff Jacobian against central differences.
  add_executable(fit_benchmark fit_benchmark.cc)
  target_link_libraries(fit_benchmark PRIVATE ejectid_identify benchmark::benchmark)
  if(EJECTID_SLOW_TESTS)
    # One nominal fit and one identification with the diagnosis on a fixed
    # digitised record (the concealed records need EJECTID_SLOW_TESTS).
    add_executable(identify_benchmark identify_benchmark.cc)
    target_link_libraries(identify_benchmark PRIVATE ejectid_concealed benchmark::benchmark)
  endif()
endif()
# The diagnosis' refit starts for a candidate effect.
ejectid_test(diagnose_test diagnose_test.cc LIBS ejectid_identify)
