# reports: the human-readable calibration report (HTML, gnuplot plots).
add_library(ejectid_reports
  calibration_report.cc
  envelope_report.cc
  gnuplot.cc
  html.cc
  simulation_report.cc
  compare_report.cc)
target_link_libraries(ejectid_reports PUBLIC ejectid_common ejectid_run_folder ejectid_model
  nlohmann_json::nlohmann_json fmt::fmt glog::glog)
set(EJECTID_STAGE_LIBS ${EJECTID_STAGE_LIBS} ejectid_reports PARENT_SCOPE)

# A synthetic run folder, as identify would write it, for the tests.
add_library(ejectid_reports_testing testing/synthetic_run.cc)
target_link_libraries(ejectid_reports_testing PUBLIC ejectid_reports ejectid_run_folder)

ejectid_test(calibration_report_test calibration_report_test.cc
  LIBS ejectid_reports ejectid_reports_testing)
ejectid_test(envelope_report_test envelope_report_test.cc
  LIBS ejectid_reports ejectid_reports_testing)
ejectid_test(gnuplot_test gnuplot_test.cc LIBS ejectid_reports)
ejectid_test(html_test html_test.cc LIBS ejectid_reports)
