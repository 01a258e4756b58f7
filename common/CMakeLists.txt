add_library(ejectid_common atomic_write.cc progress.cc text.cc yaml_reader.cc)
target_include_directories(ejectid_common PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(ejectid_common PUBLIC yaml-cpp)
