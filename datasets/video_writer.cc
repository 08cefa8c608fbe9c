#include "datasets/video_writer.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/error.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace wiser::datasets {

const char* VideoCodecName(VideoCodec codec) { return codec == VideoCodec::kAv1 ? "av1" : "h264"; }

VideoCodec ParseVideoCodec(const std::string& name) {
  if (name == "h264") return VideoCodec::kH264;
  if (name == "av1") return VideoCodec::kAv1;
  throw std::invalid_argument("video: unknown codec '" + name + "'; valid: h264, av1");
}

void VideoWriter::Fail(const std::string& what, int error) {
  char reason[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(error, reason, sizeof(reason));
  throw std::runtime_error("video: " + path_ + ": " + what + ": " + reason);
}

VideoWriter::VideoWriter(std::string path, int width, int height, int fps, VideoCodec codec,
                         int gop)
    : path_(std::move(path)),
      partial_(path_ + "." + std::to_string(::getpid()) + ".part"),
      width_(width),
      height_(height) {
  if (width <= 0 || height <= 0 || width % 2 != 0 || height % 2 != 0) {
    throw std::invalid_argument("video: " + path_ + ": frame size " + std::to_string(width) + "x" +
                                std::to_string(height) + "; yuv420p needs even, positive sizes");
  }
  av_log_set_level(AV_LOG_ERROR);
  const char* encoder_name = codec == VideoCodec::kAv1 ? "libsvtav1" : "libx264";
  const AVCodec* encoder = avcodec_find_encoder_by_name(encoder_name);
  if (encoder == nullptr) {
    throw std::runtime_error(std::string("video: this FFmpeg has no encoder ") + encoder_name +
                             " (codec " + VideoCodecName(codec) + ")");
  }
  int error = avformat_alloc_output_context2(&format_, nullptr, "mp4", partial_.c_str());
  if (error < 0 || format_ == nullptr) Fail("cannot set up the mp4 muxer", error);
  stream_ = avformat_new_stream(format_, nullptr);
  codec_ = avcodec_alloc_context3(encoder);
  frame_ = av_frame_alloc();
  packet_ = av_packet_alloc();
  if (stream_ == nullptr || codec_ == nullptr || frame_ == nullptr || packet_ == nullptr) {
    throw std::runtime_error("video: " + path_ + ": out of memory setting up the encoder");
  }
  codec_->width = width;
  codec_->height = height;
  codec_->pix_fmt = AV_PIX_FMT_YUV420P;
  codec_->time_base = AVRational{1, fps};
  codec_->framerate = AVRational{fps, 1};
  codec_->gop_size = gop;
  codec_->max_b_frames = 0;
  codec_->color_range = AVCOL_RANGE_MPEG;
  codec_->colorspace = AVCOL_SPC_SMPTE170M;
  codec_->thread_count = 1;
  if (format_->oformat->flags & AVFMT_GLOBALHEADER) codec_->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  AVDictionary* options = nullptr;
  if (codec == VideoCodec::kAv1) {
    av_dict_set(&options, "preset", "12", 0);
    av_dict_set(&options, "crf", "30", 0);
    av_dict_set(&options, "svtav1-params", "lp=1", 0);
  } else {
    av_dict_set(&options, "preset", "veryfast", 0);
    av_dict_set(&options, "crf", "18", 0);
  }
  error = avcodec_open2(codec_, encoder, &options);
  av_dict_free(&options);
  if (error < 0) Fail(std::string("cannot open encoder ") + encoder_name, error);
  error = avcodec_parameters_from_context(stream_->codecpar, codec_);
  if (error < 0) Fail("cannot copy the encoder parameters", error);
  stream_->time_base = codec_->time_base;
  stream_->avg_frame_rate = codec_->framerate;

  frame_->format = AV_PIX_FMT_YUV420P;
  frame_->width = width;
  frame_->height = height;
  frame_->color_range = AVCOL_RANGE_MPEG;
  frame_->colorspace = AVCOL_SPC_SMPTE170M;
  error = av_frame_get_buffer(frame_, 0);
  if (error < 0) Fail("cannot allocate a frame", error);
  sws_ = sws_getContext(width, height, AV_PIX_FMT_RGB24, width, height, AV_PIX_FMT_YUV420P,
                        SWS_BILINEAR, nullptr, nullptr, nullptr);
  if (sws_ == nullptr) throw std::runtime_error("video: " + path_ + ": no RGB to yuv420p scaler");

  error = avio_open(&format_->pb, partial_.c_str(), AVIO_FLAG_WRITE);
  if (error < 0) Fail("cannot create " + partial_, error);
  error = avformat_write_header(format_, nullptr);
  if (error < 0) Fail("cannot write the mp4 header", error);
  header_written_ = true;
}

VideoWriter::~VideoWriter() {
  if (format_ != nullptr && format_->pb != nullptr) avio_closep(&format_->pb);
  if (!closed_) {
    std::error_code ignored;
    std::filesystem::remove(partial_, ignored);
  }
  sws_freeContext(sws_);
  av_packet_free(&packet_);
  av_frame_free(&frame_);
  avcodec_free_context(&codec_);
  avformat_free_context(format_);
}

void VideoWriter::Drain() {
  for (;;) {
    int error = avcodec_receive_packet(codec_, packet_);
    if (error == AVERROR(EAGAIN) || error == AVERROR_EOF) return;
    if (error < 0) Fail("encoding failed", error);
    av_packet_rescale_ts(packet_, codec_->time_base, stream_->time_base);
    packet_->stream_index = stream_->index;
    error = av_interleaved_write_frame(format_, packet_);
    if (error < 0) Fail("cannot write a packet", error);
  }
}

void VideoWriter::AddFrame(const std::uint8_t* rgb) {
  int error = av_frame_make_writable(frame_);
  if (error < 0) Fail("frame not writable", error);
  const std::uint8_t* source[1] = {rgb};
  const int stride[1] = {3 * width_};
  sws_scale(sws_, source, stride, 0, height_, frame_->data, frame_->linesize);
  frame_->pts = next_pts_++;
  error = avcodec_send_frame(codec_, frame_);
  if (error < 0) Fail("cannot encode frame " + std::to_string(next_pts_ - 1), error);
  Drain();
}

void VideoWriter::Close() {
  if (closed_) throw std::logic_error("video: " + path_ + " closed twice");
  int error = avcodec_send_frame(codec_, nullptr);
  if (error < 0) Fail("cannot flush the encoder", error);
  Drain();
  error = av_write_trailer(format_);
  if (error < 0) Fail("cannot write the mp4 trailer", error);
  error = avio_closep(&format_->pb);
  if (error < 0) Fail("cannot close " + partial_, error);
  std::error_code rename_error;
  std::filesystem::rename(partial_, path_, rename_error);
  if (rename_error) {
    throw std::runtime_error("video: cannot rename " + partial_ + " to " + path_ + ": " +
                             rename_error.message());
  }
  closed_ = true;
}

}  // namespace wiser::datasets

namespace wiser::datasets {
namespace {

// Owns the contexts of one concatenation; frees them on every path.
struct Concatenation {
  AVFormatContext* out = nullptr;
  AVFormatContext* in = nullptr;
  AVPacket* packet = nullptr;
  std::string partial;
  bool renamed = false;
  ~Concatenation() {
    if (in != nullptr) avformat_close_input(&in);
    if (out != nullptr) {
      if (out->pb != nullptr) avio_closep(&out->pb);
      avformat_free_context(out);
    }
    av_packet_free(&packet);
    if (!renamed && !partial.empty()) {
      std::error_code ignored;
      std::filesystem::remove(partial, ignored);
    }
  }
};

[[noreturn]] void ConcatFail(const std::string& path, const std::string& what, int error) {
  char reason[AV_ERROR_MAX_STRING_SIZE] = {0};
  if (error < 0) av_strerror(error, reason, sizeof(reason));
  throw std::runtime_error("video: " + path + ": " + what + (error < 0 ? std::string(": ") + reason : ""));
}

}  // namespace

std::vector<std::int64_t> ConcatenateVideos(const std::vector<std::string>& inputs,
                                            const std::string& path, int fps) {
  if (inputs.empty()) throw std::invalid_argument("video: " + path + ": nothing to concatenate");
  av_log_set_level(AV_LOG_ERROR);
  Concatenation c;
  c.partial = path + "." + std::to_string(::getpid()) + ".part";
  c.packet = av_packet_alloc();
  if (c.packet == nullptr) throw std::runtime_error("video: " + path + ": out of memory");
  int error = avformat_alloc_output_context2(&c.out, nullptr, "mp4", c.partial.c_str());
  if (error < 0 || c.out == nullptr) ConcatFail(path, "cannot set up the mp4 muxer", error);
  AVStream* stream = nullptr;
  const AVRational frame_base{1, fps};
  std::vector<std::int64_t> counts;
  std::int64_t frames_before = 0;
  for (const std::string& input : inputs) {
    error = avformat_open_input(&c.in, input.c_str(), nullptr, nullptr);
    if (error < 0) ConcatFail(input, "cannot open", error);
    if (c.in->nb_streams != 1 || c.in->streams[0]->codecpar->codec_type != AVMEDIA_TYPE_VIDEO) {
      ConcatFail(input, "is not one video stream", 0);
    }
    const AVStream* source = c.in->streams[0];
    const AVCodecParameters* par = source->codecpar;
    if (stream == nullptr) {
      stream = avformat_new_stream(c.out, nullptr);
      if (stream == nullptr) ConcatFail(path, "cannot add a stream", 0);
      error = avcodec_parameters_copy(stream->codecpar, par);
      if (error < 0) ConcatFail(path, "cannot copy the stream parameters", error);
      stream->codecpar->codec_tag = 0;
      stream->time_base = frame_base;
      stream->avg_frame_rate = AVRational{fps, 1};
      error = avio_open(&c.out->pb, c.partial.c_str(), AVIO_FLAG_WRITE);
      if (error < 0) ConcatFail(c.partial, "cannot create", error);
      error = avformat_write_header(c.out, nullptr);
      if (error < 0) ConcatFail(path, "cannot write the mp4 header", error);
    } else {
      const AVCodecParameters* first = stream->codecpar;
      const bool same_header =
          par->extradata_size == first->extradata_size &&
          (par->extradata_size == 0 ||
           std::memcmp(par->extradata, first->extradata, par->extradata_size) == 0);
      if (par->codec_id != first->codec_id || par->width != first->width ||
          par->height != first->height || par->format != first->format || !same_header) {
        ConcatFail(input, "its stream differs from " + inputs[0] +
                              "'s (codec, size, pixel format or codec header); only videos "
                              "encoded alike are joined",
                   0);
      }
    }
    std::int64_t count = 0;
    for (;;) {
      error = av_read_frame(c.in, c.packet);
      if (error == AVERROR_EOF) break;
      if (error < 0) ConcatFail(input, "cannot read a packet", error);
      // Frame units first (exact: the writer's time base is 1/fps), then the
      // muxer's time base.
      c.packet->pts = av_rescale_q(c.packet->pts, source->time_base, frame_base) + frames_before;
      c.packet->dts = av_rescale_q(c.packet->dts, source->time_base, frame_base) + frames_before;
      c.packet->duration = 1;
      c.packet->pos = -1;
      c.packet->stream_index = 0;
      av_packet_rescale_ts(c.packet, frame_base, stream->time_base);
      error = av_interleaved_write_frame(c.out, c.packet);
      if (error < 0) ConcatFail(path, "cannot write a packet", error);
      ++count;
    }
    avformat_close_input(&c.in);
    counts.push_back(count);
    frames_before += count;
  }
  error = av_write_trailer(c.out);
  if (error < 0) ConcatFail(path, "cannot write the mp4 trailer", error);
  error = avio_closep(&c.out->pb);
  if (error < 0) ConcatFail(c.partial, "cannot close", error);
  std::error_code rename_error;
  std::filesystem::rename(c.partial, path, rename_error);
  if (rename_error) {
    ConcatFail(path, "cannot rename " + c.partial + ": " + rename_error.message(), 0);
  }
  c.renamed = true;
  return counts;
}

}  // namespace wiser::datasets
