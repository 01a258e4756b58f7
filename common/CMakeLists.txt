add_library(ejectid_common atomic_write.cc progress.cc sha256.cc text.cc yaml_reader.cc)
target_include_directories(ejectid_common PUBLIC ${CMAKE_SOURCE_DIR})
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
target_link_libraries(ejectid_common PUBLIC OpenSSL::Crypto yaml-cpp)
ejectid_test(sha256_test sha256_test.cc LIBS ejectid_common)

# The tool's version and git commit, for the report's traceability block:
# refreshed at every build, rewritten only when they change.
set(EJECTID_BUILD_INFO ${CMAKE_BINARY_DIR}/generated/common/build_info.h)
add_custom_target(ejectid_build_info
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${EJECTID_BUILD_INFO}
          -DVERSION=0.1 -P ${CMAKE_SOURCE_DIR}/cmake/build_info.cmake
  BYPRODUCTS ${EJECTID_BUILD_INFO}
  COMMENT "build_info.h: version and git commit")
