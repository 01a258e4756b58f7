add_library(ejectid_common atomic_write.cc progress.cc text.cc)
target_include_directories(ejectid_common PUBLIC ${CMAKE_SOURCE_DIR})
