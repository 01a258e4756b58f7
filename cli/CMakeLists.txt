# The `ejectid` executable: one subcommand per stage (see commands.h).
#
# How a stage plugs in:
#  1. Write cli/<name>_command.cc with your Register<Name>(CLI::App&) and
#     declare it in commands.h.
#  2. In your stage's CMakeLists.txt, append the libraries the command needs:
#       set(EJECTID_STAGE_LIBS ${EJECTID_STAGE_LIBS} ejectid_mystage PARENT_SCOPE)
#     This folder is added last (top-level CMakeLists.txt), so the list is
#     complete when the executable is defined below.

# The dispatcher and its error handling, as a library so it can be tested
# with fake subcommands.
add_library(ejectid_cli dispatch.cc)
target_link_libraries(ejectid_cli PUBLIC ejectid_common CLI11::CLI11 glog::glog)

# main.cc checks the machine has what the simulator was compiled for (EJECTID_HOT_FLAGS).
if(EJECTID_HOT_FLAGS MATCHES "avx2")
  set_source_files_properties(main.cc PROPERTIES COMPILE_DEFINITIONS "EJECTID_SIMULATOR_AVX2=1")
endif()
add_executable(ejectid
  main.cc
  case_setup.cc
  simulate_command.cc
  render_command.cc
  digitise_command.cc
  import_command.cc
  survey_command.cc
  identify_command.cc
  report_command.cc
  demo_command.cc
  effects_command.cc
  envelope_command.cc
  compare_command.cc
  batch_command.cc
  trace.cc)
target_link_libraries(ejectid PRIVATE ejectid_cli ejectid_case ejectid_truth ${EJECTID_STAGE_LIBS})
# common/build_info.h (version and commit), refreshed at every build.
target_include_directories(ejectid PRIVATE ${CMAKE_BINARY_DIR}/generated)
add_dependencies(ejectid ejectid_build_info)
# build/ejectid: where the scripts and the end-to-end tests (EJECTID_BIN) look.
set_target_properties(ejectid PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

ejectid_test(dispatch_test dispatch_test.cc LIBS ejectid_cli)
