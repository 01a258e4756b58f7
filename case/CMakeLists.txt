# The case folder (case.yaml, timestamps.csv): read by every stage, so it
# links neither OpenCV nor Ceres.
add_library(ejectid_case case_file.cc)
target_link_libraries(ejectid_case PUBLIC ejectid_common yaml-cpp)
ejectid_test(case_file_test case_file_test.cc LIBS ejectid_case)
