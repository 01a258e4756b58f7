#include "footage/film_reader.h"

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/input_error.h"

namespace ejectid::footage {

FilmReader::FilmReader(const std::filesystem::path& film) : path_(film) {
  std::error_code ec;
  if (!std::filesystem::exists(film, ec)) throw InputError(film.string(), "film not found");
  if (std::filesystem::is_directory(film, ec)) {
    for (const auto& e : std::filesystem::directory_iterator(film)) {
      std::string ext = e.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
      if (ext == ".png" || ext == ".jpg" || ext == ".jpeg") images_.push_back(e.path());
    }
    std::sort(images_.begin(), images_.end());
    if (images_.empty()) throw InputError(film.string(), "no PNG or JPEG frames in the film folder");
    announced_ = static_cast<int>(images_.size());
    return;
  }
  try {
    capture_.open(film.string(), cv::CAP_FFMPEG);
  } catch (const cv::Exception& e) {
    throw InputError(film.string(), std::string("cannot open the film: ") + e.what());
  }
  if (!capture_.isOpened())
    throw InputError(film.string(), "cannot open the film (not a video OpenCV's FFmpeg backend reads)");
  const double n = capture_.get(cv::CAP_PROP_FRAME_COUNT);
  announced_ = n > 0 && n < 1e8 ? static_cast<int>(n) : 0;
}

bool FilmReader::Next(cv::Mat* gray) {
  ++attempts_;
  cv::Mat frame;
  try {
    if (!images_.empty()) {
      if (attempts_ > static_cast<int>(images_.size())) {
        ended_ = true;
        return false;
      }
      frame = cv::imread(images_[attempts_ - 1].string(), cv::IMREAD_UNCHANGED);
    } else if (!capture_.read(frame)) {
      if (announced_ == 0 || attempts_ >= announced_) ended_ = true;
      return false;
    }
  } catch (const cv::Exception&) {
    return false;
  }
  if (frame.empty() || frame.depth() != CV_8U) return false;
  if (size_.area() == 0) size_ = frame.size();
  if (frame.size() != size_) return false;
  if (frame.channels() == 3) {
    cv::cvtColor(frame, *gray, cv::COLOR_BGR2GRAY);
  } else if (frame.channels() == 4) {
    cv::cvtColor(frame, *gray, cv::COLOR_BGRA2GRAY);
  } else {
    *gray = frame;
  }
  ++returned_;
  return true;
}

bool FilmReader::AtEnd() const { return ended_; }

}  // namespace ejectid::footage
