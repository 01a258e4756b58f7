# The case file: read by every stage, so it does not link OpenCV.
add_library(ejectid_case case_file.cc)
target_link_libraries(ejectid_case PUBLIC ejectid_common yaml-cpp)
ejectid_test(case_file_test case_file_test.cc LIBS ejectid_case)

# Film: rendering and digitising (the only OpenCV users). Added below.
