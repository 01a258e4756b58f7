// The film writer and reader on their own: the frames written come back
// pixel for pixel, with and without read-ahead, and a damaged film reads
// the same either way.
#include "footage/film_reader.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "footage/film_writer.h"

namespace ejectid::footage {
namespace {

class FilmReaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("ejectid_film_reader_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    for (int k = 0; k < 12; ++k) {
      cv::Mat1b f(96, 64);
      cv::randu(f, 0, 256);  // noise: every pixel value, nothing to smooth over
      f(cv::Rect(0, 0, 8, 8)) = k;
      frames_.push_back(f);
    }
    film_ = dir_ / "film.mkv";
    LosslessFilmWriter w(film_, 500, frames_[0].size());
    for (const cv::Mat1b& f : frames_) w.Write(f);
    w.Close();
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // Every Next() until AtEnd (at most 100 calls): its result and frame.
  static std::vector<std::pair<bool, cv::Mat>> ReadAll(FilmReader* r) {
    std::vector<std::pair<bool, cv::Mat>> out;
    for (int i = 0; i < 100 && !r->AtEnd(); ++i) {
      cv::Mat g;
      const bool ok = r->Next(&g);
      out.push_back({ok, ok ? g.clone() : cv::Mat()});
    }
    return out;
  }

  std::filesystem::path dir_, film_;
  std::vector<cv::Mat1b> frames_;
};

TEST_F(FilmReaderTest, TheFramesWrittenComeBackPixelForPixel) {
  for (int ahead : {0, 1, 4}) {
    FilmReader r(film_, ahead);
    EXPECT_EQ(r.AnnouncedFrames(), static_cast<int>(frames_.size())) << "read-ahead " << ahead;
    const auto got = ReadAll(&r);
    ASSERT_EQ(got.size(), frames_.size() + 1) << "read-ahead " << ahead;  // the last: the end
    for (std::size_t k = 0; k < frames_.size(); ++k) {
      ASSERT_TRUE(got[k].first) << "frame " << k << ", read-ahead " << ahead;
      ASSERT_EQ(got[k].second.type(), CV_8UC1);
      EXPECT_EQ(cv::norm(got[k].second, frames_[k], cv::NORM_INF), 0)
          << "frame " << k << ", read-ahead " << ahead;
    }
    EXPECT_FALSE(got.back().first);
    EXPECT_TRUE(r.AtEnd());
  }
}

TEST_F(FilmReaderTest, TheSameFramesMakeTheSameBytes) {
  const auto again = dir_ / "again.mkv";
  {
    LosslessFilmWriter w(again, 500, frames_[0].size());
    for (const cv::Mat1b& f : frames_) w.Write(f);
  }  // closed by the destructor
  auto bytes = [](const std::filesystem::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  EXPECT_EQ(bytes(again), bytes(film_));
}

TEST_F(FilmReaderTest, ADamagedFilmReadsTheSameWithReadAhead) {
  // Bytes overwritten in the middle of the file and its tail cut off.
  const auto size = std::filesystem::file_size(film_);
  {
    std::fstream f(film_, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size / 2));
    const std::string junk(4096, '\x5a');
    f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  std::filesystem::resize_file(film_, size * 3 / 4);
  FilmReader plain(film_), ahead(film_, 4);
  const auto a = ReadAll(&plain), b = ReadAll(&ahead);
  ASSERT_EQ(a.size(), b.size());
  int read = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].first, b[k].first) << "call " << k;
    if (!a[k].first) continue;
    ++read;
    EXPECT_EQ(cv::norm(a[k].second, b[k].second, cv::NORM_INF), 0) << "call " << k;
  }
  EXPECT_GT(read, 0);
  EXPECT_LT(read, static_cast<int>(frames_.size()));
}

TEST_F(FilmReaderTest, AReaderLeftBeforeTheEndStopsItsThread) {
  FilmReader r(film_, 2);
  cv::Mat g;
  ASSERT_TRUE(r.Next(&g));
  EXPECT_EQ(cv::norm(g, frames_[0], cv::NORM_INF), 0);
}  // the destructor joins a reader thread that is waiting for room

TEST(FilmWriter, AFrameOfTheWrongSizeOrTypeIsRefused) {
  const auto path = std::filesystem::temp_directory_path() / "ejectid_film_writer_refuses.mkv";
  LosslessFilmWriter w(path, 500, cv::Size(32, 16));
  EXPECT_THROW(w.Write(cv::Mat1b(17, 32, uchar(0))), std::runtime_error);
  EXPECT_THROW(w.Write(cv::Mat3b(16, 32, cv::Vec3b(0, 0, 0))), std::runtime_error);
  w.Write(cv::Mat1b(16, 32, uchar(9)));
  w.Close();
  EXPECT_THROW(w.Write(cv::Mat1b(16, 32, uchar(9))), std::runtime_error);
  std::filesystem::remove(path);
}

TEST(FilmWriter, AnUnwritablePathIsAnErrorNamingIt) {
  const auto path = std::filesystem::path("/nonexistent-dir/film.mkv");
  try {
    LosslessFilmWriter w(path, 500, cv::Size(32, 16));
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ejectid::footage
