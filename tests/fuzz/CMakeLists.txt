# libFuzzer targets (configure with -DEJECTID_FUZZ=ON and clang++; see
# scripts/fuzz.sh). The parsers' sources are compiled into each target with
# coverage instrumentation; the system libraries (yaml-cpp) are not.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "EJECTID_FUZZ needs clang++ (-DCMAKE_CXX_COMPILER=clang++)")
endif()

# ejectid_fuzzer(name src... LIBS lib...): the target, and a ctest entry
# replaying its seed corpus (corpus/<name without _fuzz>/) once, so that
# every past finding kept there stays fixed.
function(ejectid_fuzzer name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined
                         -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  string(REGEX REPLACE "_fuzz$" "" corpus ${name})
  add_test(NAME ${name}_corpus
           COMMAND ${name} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus})
endfunction()

set(EJECTID_FUZZ_COMMON ${CMAKE_SOURCE_DIR}/common/atomic_write.cc
                        ${CMAKE_SOURCE_DIR}/common/text.cc)
set(EJECTID_FUZZ_YAML ${CMAKE_SOURCE_DIR}/common/yaml_reader.cc)
ejectid_fuzzer(digitised_fuzz digitised_fuzz.cc
  ${CMAKE_SOURCE_DIR}/digitised/digitised_csv.cc ${EJECTID_FUZZ_COMMON})
ejectid_fuzzer(case_fuzz case_fuzz.cc
  ${CMAKE_SOURCE_DIR}/case/case_file.cc ${EJECTID_FUZZ_COMMON} ${EJECTID_FUZZ_YAML} LIBS yaml-cpp)
ejectid_fuzzer(timestamps_fuzz timestamps_fuzz.cc
  ${CMAKE_SOURCE_DIR}/case/case_file.cc ${EJECTID_FUZZ_COMMON} ${EJECTID_FUZZ_YAML} LIBS yaml-cpp)
ejectid_fuzzer(fitted_fuzz fitted_fuzz.cc ${CMAKE_SOURCE_DIR}/model/fitted_params.cc
  ${CMAKE_SOURCE_DIR}/model/params.cc ${EJECTID_FUZZ_COMMON} LIBS nlohmann_json::nlohmann_json)
ejectid_fuzzer(seat_fuzz seat_fuzz.cc ${CMAKE_SOURCE_DIR}/model/seat_definition.cc
  ${CMAKE_SOURCE_DIR}/model/params.cc ${EJECTID_FUZZ_COMMON} ${EJECTID_FUZZ_YAML} LIBS yaml-cpp Eigen3::Eigen)
target_include_directories(seat_fuzz PRIVATE ${CMAKE_BINARY_DIR}/model/generated)
