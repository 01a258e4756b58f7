# The calibration report rendered in headless Chromium: every plot must draw.
find_package(ZLIB REQUIRED)
ejectid_test(report_chromium_test report_chromium_test.cc
  LIBS ejectid_reports ejectid_reports_testing nlohmann_json::nlohmann_json fmt::fmt ZLIB::ZLIB)
