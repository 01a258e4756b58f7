#pragma once
// Pixel tracks of targets from another motion-analysis tool, for `ejectid
// import`: each target's image position per frame, in OpenCV's pixel
// convention (origin at the top-left pixel's centre, v down). Two formats:
//   plain CSV  `frame,target,u_px,v_px[,sigma_px]`, a header line first
//              (what TEMA or ProAnalyst exports can be saved as); frames
//              0-based, a row per target seen.
//   DLTdv8     an xypts CSV: a header `pt1_cam1_X,pt1_cam1_Y,...`, then a
//              row per frame (the first row is frame 0) with a column pair
//              per point, NaN where the point was not digitised. DLTdv's
//              pixels are MATLAB's (the first pixel's centre at 1) with Y
//              up from the image's bottom edge: u = X - 1, v = height - Y.
// Lines starting with `#` and blank lines are skipped in both.

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace ejectid::footage {

struct TrackPoint {
  int frame = 0;
  std::string target;  // a seat target's or a survey target's name
  double u_px = 0, v_px = 0;
  std::optional<double> sigma_px;  // the tool's own estimate; nullopt: none
  int line = 0;                    // in the file, for errors
};

// Throws InputError("<name>:<line>", ...) on a wrong header, a wrong field
// count, text or NaN/inf in a number, a negative frame, sigma_px <= 0, a
// target named twice in one frame, or no rows.
std::vector<TrackPoint> ParsePlainTracks(const std::string& text, const std::string& name);

// `points`: DLTdv point number (1-based) -> target name; a point not in it
// is refused. `camera`: which camera's columns to read (1-based). Throws
// InputError("<name>:<line>", ...) on a header that is not DLTdv's, a row
// of the wrong length, text in a number, a point with only one coordinate,
// or no point digitised at all.
std::vector<TrackPoint> ParseDltdvTracks(const std::string& text, const std::string& name,
                                         const std::map<int, std::string>& points, double image_height_px,
                                         int camera = 1);

// "1=head,2=base": DLTdv point numbers to names. Throws InputError(where, ...)
// on a malformed pair, a number < 1 or a point or name given twice.
std::map<int, std::string> ParsePointMap(const std::string& text, const std::string& where);

// The frames a tracks file holds, sorted, once each: a plain CSV's frame
// numbers of its rows; DLTdv's every row from the first to the last
// digitised (a DLTdv row is a frame, digitised or not).
std::vector<int> FramesOfPlainTracks(const std::vector<TrackPoint>& tracks);
std::vector<int> FramesOfDltdvTracks(const std::vector<TrackPoint>& tracks);

// Dropped frames of a tracks file, as the digitiser reports them
// (DigitiseQa::dropped_after_frames: a frame is missing after each entry,
// an entry repeated for each frame missing there), between each two
// consecutive `frames` of the file. With the case's time codes `time_codes`
// (frame -> s) for both, the time codes decide: the whole frame intervals
// of `fps` in their step (a drop from 1.5 intervals on) less one, less the
// frames between that have a time code (in the film, only not tracked).
// Otherwise, when the frame numbers are the camera's frame counter (one
// number per exposure, `frame_counter`), the numbers the gap skips; when
// they are the film's frame index, a gap is frames not tracked, no drop.
// The missing frames are absent from the record, never interpolated.
// Throws InputError naming `name` and the two frames for a gap of more than
// kMaxFramesMissing frames.
inline constexpr long kMaxFramesMissing = 100000;  // 200 s at 500 fps: longer than any ejection film
std::vector<int> DroppedAfterFrames(const std::vector<int>& frames, const std::map<int, double>& time_codes,
                                    double fps, bool frame_counter, const std::string& name);

// The file's text; InputError naming it when it cannot be read.
std::string ReadTracksFile(const std::filesystem::path& file);

}  // namespace ejectid::footage
