# The seat-pilot model: no film, no Ceres solver. The simulator is a template
# (simulator_impl.h) instantiated here for double and by identify/ for its Jet.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/seats/k36dm.yaml EJECTID_K36DM_YAML)
configure_file(seats/k36dm_yaml.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/model/k36dm_yaml.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS seats/k36dm.yaml)

add_library(ejectid_model params.cc seat_definition.cc flight.cc simulator.cc loads.cc run.cc
            fitted_params.cc bands.cc sweep.cc)
set_source_files_properties(simulator.cc PROPERTIES COMPILE_DEFINITIONS "${EJECTID_HOT_EIGEN}"
                            COMPILE_OPTIONS "${EJECTID_HOT_FLAGS}")
find_package(Threads REQUIRED)
target_include_directories(ejectid_model PUBLIC ${CMAKE_SOURCE_DIR}
                           ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(ejectid_model PUBLIC ejectid_common Eigen3::Eigen yaml-cpp fmt::fmt
                      nlohmann_json::nlohmann_json Threads::Threads)
set(EJECTID_STAGE_LIBS ${EJECTID_STAGE_LIBS} ejectid_model PARENT_SCOPE)

# Tests that need Jets include ceres/jet.h (header only) and the simulator template.
ejectid_test(seat_definition_test seat_definition_test.cc LIBS ejectid_model)
ejectid_test(fitted_params_test fitted_params_test.cc LIBS ejectid_model)
ejectid_test(bands_test bands_test.cc LIBS ejectid_model)
ejectid_test(simulator_test simulator_test.cc LIBS ejectid_model Ceres::ceres)
ejectid_test(simulator_gradient_test simulator_gradient_test.cc LIBS ejectid_model Ceres::ceres)
ejectid_test(dynamics_test dynamics_test.cc LIBS ejectid_model)
if(EJECTID_BENCHMARKS)
  add_executable(simulator_benchmark simulator_benchmark.cc)
  # Its Jet instantiation is timed as the fit's is built (EJECTID_HOT_EIGEN).
  set_source_files_properties(simulator_benchmark.cc PROPERTIES COMPILE_DEFINITIONS "${EJECTID_HOT_EIGEN}"
                              COMPILE_OPTIONS "${EJECTID_HOT_FLAGS}")
  target_link_libraries(simulator_benchmark PRIVATE ejectid_model Ceres::ceres benchmark::benchmark)
  # The 16-condition envelope on one thread and on two.
  add_executable(envelope_benchmark envelope_benchmark.cc)
  target_link_libraries(envelope_benchmark PRIVATE ejectid_model benchmark::benchmark)
endif()
