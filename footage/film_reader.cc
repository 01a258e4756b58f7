#include "footage/film_reader.h"

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/input_error.h"

namespace ejectid::footage {

FilmReader::FilmReader(const std::filesystem::path& film, int read_ahead) : path_(film) {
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
  } else {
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
  if (read_ahead > 0) {
    capacity_ = static_cast<std::size_t>(read_ahead);
    reader_ = std::thread([this] { ReadAhead(); });
  }
}

FilmReader::~FilmReader() {
  if (!reader_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  drained_.notify_one();
  reader_.join();
}

FilmReader::Read FilmReader::ReadOne() {
  Read r;
  ++attempts_;
  cv::Mat frame;
  try {
    if (!images_.empty()) {
      if (attempts_ > static_cast<int>(images_.size())) {
        r.ended = true;
        return r;
      }
      frame = cv::imread(images_[attempts_ - 1].string(), cv::IMREAD_UNCHANGED);
    } else if (!capture_.read(frame)) {
      r.ended = announced_ == 0 || attempts_ >= announced_;
      return r;
    }
  } catch (const cv::Exception&) {
    return r;
  }
  if (frame.empty() || frame.depth() != CV_8U) return r;
  if (size_.area() == 0) size_ = frame.size();
  if (frame.size() != size_) return r;
  if (frame.channels() == 3) {
    cv::cvtColor(frame, r.gray, cv::COLOR_BGR2GRAY);
  } else if (frame.channels() == 4) {
    cv::cvtColor(frame, r.gray, cv::COLOR_BGRA2GRAY);
  } else {
    r.gray = frame;
  }
  r.ok = true;
  return r;
}

void FilmReader::ReadAhead() {
  while (true) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      drained_.wait(lock, [this] { return stop_ || ahead_.size() < capacity_; });
      if (stop_) return;
    }
    Read r;
    try {
      r = ReadOne();
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      error_ = std::current_exception();
      producer_ended_ = true;
      filled_.notify_one();
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    const bool ended = r.ended;
    ahead_.push_back(std::move(r));
    filled_.notify_one();
    if (ended) {
      producer_ended_ = true;
      return;
    }
  }
}

bool FilmReader::Next(cv::Mat* gray) {
  Read r;
  if (!reader_.joinable()) {
    r = ReadOne();
  } else {
    std::unique_lock<std::mutex> lock(mutex_);
    filled_.wait(lock, [this] { return !ahead_.empty() || producer_ended_; });
    if (ahead_.empty()) {
      if (error_) std::rethrow_exception(error_);
      return false;  // after the end
    }
    r = std::move(ahead_.front());
    ahead_.pop_front();
    lock.unlock();
    drained_.notify_one();
  }
  if (r.ended) ended_ = true;
  if (!r.ok) return false;
  *gray = std::move(r.gray);
  return true;
}

}  // namespace ejectid::footage
