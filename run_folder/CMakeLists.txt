# The run folder's formats, one owner: report.json and residuals.csv (types,
# writers, readers) and the readers of the folder's other files. identify
# writes through it, reports reads through it, the tests' fixture writes
# through it, and the trajectory and events CSVs' writers and readers; no
# Ceres.
add_library(ejectid_run_folder report_json.cc run_folder.cc)
target_link_libraries(ejectid_run_folder PUBLIC ejectid_common ejectid_digitised ejectid_model
  nlohmann_json::nlohmann_json fmt::fmt)
ejectid_test(run_folder_test run_folder_test.cc LIBS ejectid_run_folder ejectid_reports_testing)
