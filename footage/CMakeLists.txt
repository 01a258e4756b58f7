# Film rendering and digitising: the only stage that links OpenCV.
add_library(ejectid_footage render.cc film_writer.cc frame_writer_thread.cc film_reader.cc digitise.cc tracks_csv.cc survey_finder.cc)
target_link_libraries(ejectid_footage PUBLIC ejectid_case ejectid_digitised
  ${OpenCV_LIBS} Eigen3::Eigen glog::glog fmt::fmt nlohmann_json::nlohmann_json)
target_include_directories(ejectid_footage PUBLIC ${OpenCV_INCLUDE_DIRS})
# The film writer (film_writer.cc) talks to FFmpeg's libraries directly.
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil)
target_link_libraries(ejectid_footage PRIVATE PkgConfig::LIBAV)
set(EJECTID_STAGE_LIBS ${EJECTID_STAGE_LIBS} ejectid_footage PARENT_SCOPE)
# Full films: too slow under ASan (LABELS slow); they run in the Release suite.
ejectid_test(digitise_test digitise_test.cc LIBS ejectid_footage LABELS slow)
if(EJECTID_BENCHMARKS)
  add_executable(digitise_benchmark digitise_benchmark.cc)
  target_link_libraries(digitise_benchmark PRIVATE ejectid_footage benchmark::benchmark)
  add_executable(render_benchmark render_benchmark.cc)
  target_link_libraries(render_benchmark PRIVATE ejectid_footage benchmark::benchmark)
endif()
ejectid_test(render_test render_test.cc LIBS ejectid_footage LABELS slow)
ejectid_test(tracks_csv_test tracks_csv_test.cc LIBS ejectid_footage)
ejectid_test(film_reader_test film_reader_test.cc LIBS ejectid_footage)
# Imported tracks against the digitiser on one rendered film.
ejectid_test(import_tracks_test import_tracks_test.cc LIBS ejectid_footage LABELS slow)
