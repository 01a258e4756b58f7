#include "footage/film_writer.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/error.h>
#include <libavutil/opt.h>
}

#include <cstring>
#include <stdexcept>
#include <string>

namespace ejectid::footage {

struct LosslessFilmWriter::Av {
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  int64_t next_pts = 0;
  bool open = false;  // the header is written: Close() writes the trailer

  ~Av() {
    av_packet_free(&packet);
    av_frame_free(&frame);
    avcodec_free_context(&codec);
    if (format) {
      if (format->pb) avio_closep(&format->pb);
      avformat_free_context(format);
    }
  }
};

namespace {

std::string AvError(int err) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(err, buf, sizeof buf);
  return buf;
}

}  // namespace

LosslessFilmWriter::LosslessFilmWriter(const std::filesystem::path& path, double fps, cv::Size size)
    : av_(std::make_unique<Av>()), path_(path), size_(size) {
  const std::string file = path.string();
  auto fail = [&](const std::string& what, int err) {
    throw std::runtime_error("cannot write film " + file + ": " + what +
                             (err < 0 ? " (" + AvError(err) + ")" : ""));
  };
  if (!(fps > 0) || size.width <= 0 || size.height <= 0) fail("bad frame rate or size", 0);
  int err = avformat_alloc_output_context2(&av_->format, nullptr, nullptr, file.c_str());
  if (err < 0 || !av_->format) fail("no container format for the file's extension", err);
  av_->format->flags |= AVFMT_FLAG_BITEXACT;  // no random UIDs: the same frames, the same bytes
  const AVCodec* codec = avcodec_find_encoder(AV_CODEC_ID_FFVHUFF);
  if (!codec) fail("no FFVHUFF encoder in this libavcodec", 0);
  av_->stream = avformat_new_stream(av_->format, nullptr);
  av_->codec = avcodec_alloc_context3(codec);
  av_->frame = av_frame_alloc();
  av_->packet = av_packet_alloc();
  if (!av_->stream || !av_->codec || !av_->frame || !av_->packet) fail("out of memory", 0);
  AVCodecContext* c = av_->codec;
  c->width = size.width;
  c->height = size.height;
  c->pix_fmt = AV_PIX_FMT_GRAY8;
  c->flags |= AV_CODEC_FLAG_BITEXACT;
  c->framerate = av_d2q(fps, 1 << 20);
  c->time_base = av_inv_q(c->framerate);
  if (av_->format->oformat->flags & AVFMT_GLOBALHEADER) c->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  if ((err = av_opt_set(c->priv_data, "pred", "plane", 0)) < 0) fail("FFVHUFF refuses plane prediction", err);
  if ((err = avcodec_open2(c, codec, nullptr)) < 0) fail("cannot open the FFVHUFF encoder", err);
  if ((err = avcodec_parameters_from_context(av_->stream->codecpar, c)) < 0) fail("codec parameters", err);
  av_->stream->time_base = c->time_base;
  av_->stream->avg_frame_rate = c->framerate;
  av_->frame->format = c->pix_fmt;
  av_->frame->width = c->width;
  av_->frame->height = c->height;
  if ((err = av_frame_get_buffer(av_->frame, 0)) < 0) fail("frame buffer", err);
  if ((err = avio_open(&av_->format->pb, file.c_str(), AVIO_FLAG_WRITE)) < 0)
    fail("cannot open the file", err);
  if ((err = avformat_write_header(av_->format, nullptr)) < 0) fail("cannot write the header", err);
  av_->open = true;
}

LosslessFilmWriter::~LosslessFilmWriter() {
  try {
    Close();
  } catch (const std::exception&) {
    // A destructor does not throw; Close() called first reports the error.
  }
}

namespace {

// Sends `frame` (nullptr: the end) and muxes every packet the encoder gives.
int EncodeAndMux(AVCodecContext* c, AVStream* st, AVFormatContext* fmt, AVPacket* pkt, const AVFrame* frame) {
  int err = avcodec_send_frame(c, frame);
  while (err >= 0) {
    err = avcodec_receive_packet(c, pkt);
    if (err == AVERROR(EAGAIN) || err == AVERROR_EOF) return 0;
    if (err < 0) return err;
    if (pkt->duration == 0) pkt->duration = 1;
    av_packet_rescale_ts(pkt, c->time_base, st->time_base);
    pkt->stream_index = st->index;
    err = av_interleaved_write_frame(fmt, pkt);  // takes the packet's data
  }
  return err;
}

}  // namespace

void LosslessFilmWriter::Write(const cv::Mat& gray) {
  if (!av_->open) throw std::runtime_error("film " + path_.string() + ": written after it was closed");
  if (gray.type() != CV_8UC1 || gray.size() != size_)
    throw std::runtime_error("film " + path_.string() +
                             ": a frame that is not 8-bit grey of the film's size");
  AVFrame* f = av_->frame;
  int err = av_frame_make_writable(f);
  if (err < 0) throw std::runtime_error("film " + path_.string() + ": frame buffer (" + AvError(err) + ")");
  for (int r = 0; r < gray.rows; ++r) std::memcpy(f->data[0] + r * f->linesize[0], gray.ptr(r), gray.cols);
  f->pts = av_->next_pts++;
  err = EncodeAndMux(av_->codec, av_->stream, av_->format, av_->packet, f);
  if (err < 0)
    throw std::runtime_error("film " + path_.string() + ": encoding failed (" + AvError(err) + ")");
}

void LosslessFilmWriter::Close() {
  if (!av_->open) return;
  av_->open = false;
  int err = EncodeAndMux(av_->codec, av_->stream, av_->format, av_->packet, nullptr);
  const int trailer = av_write_trailer(av_->format);
  if (err >= 0) err = trailer;
  const int closed = avio_closep(&av_->format->pb);
  if (err >= 0) err = closed;
  if (err < 0)
    throw std::runtime_error("film " + path_.string() + ": cannot finish the file (" + AvError(err) + ")");
}

}  // namespace ejectid::footage
