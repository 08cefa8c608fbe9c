// An mp4 writer for one camera's frames, through FFmpeg's libavcodec,
// libavformat and libswscale as Debian packages them.
//
// Frames come in as packed RGB (uint8, H x W x 3) and are encoded as yuv420p
// (BT.601, limited range: what swscale converts RGB to by default and what
// decoders assume for an untagged stream), one frame every 1/fps s with
// presentation times 0, 1, 2, ... in a 1/fps time base. Codecs:
//   kH264: libx264, preset veryfast, CRF 18, keyframe every `gop` frames
//   kAv1:  libsvtav1 (LeRobot's default), preset 12, CRF 30, keyframe every `gop`
// The encoder runs on the calling thread only (x264 threads=1, SVT-AV1 lp=1):
// the exporter parallelises over episodes in processes.
//
// The file is written to "<path>.<pid>.part" and renamed by Close(). Not
// thread-safe; one writer per file.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

struct AVCodecContext;
struct AVFormatContext;
struct AVFrame;
struct AVPacket;
struct AVStream;
struct SwsContext;

namespace wiser::datasets {

enum class VideoCodec { kH264, kAv1 };

// "h264" / "av1"; the LeRobot info.json name of the codec.
const char* VideoCodecName(VideoCodec codec);
// Parses "h264" / "av1"; throws std::invalid_argument naming the valid ones.
VideoCodec ParseVideoCodec(const std::string& name);

// Joins mp4 files of one video stream each, written by VideoWriter with the
// same size, codec and settings, into one mp4 at `path` without re-encoding,
// as LeRobot's own concatenate_video_files does: every packet is copied, its
// timestamps moved by the frames of the files before it, so input k's frame t
// is presented at (frames before k + t) / fps s. Returns each input's frame
// count. Written to "<path>.<pid>.part" and renamed. Throws
// std::runtime_error naming the file (unreadable, or a stream unlike the
// first input's: another codec, size or codec header).
std::vector<std::int64_t> ConcatenateVideos(const std::vector<std::string>& inputs,
                                            const std::string& path, int fps);

class VideoWriter {
 public:
  // Opens the encoder and the file. width and height must be even. Throws
  // std::runtime_error naming the path and FFmpeg's reason (an encoder this
  // FFmpeg lacks included).
  VideoWriter(std::string path, int width, int height, int fps, VideoCodec codec, int gop = 2);
  ~VideoWriter();  // an unclosed file is removed
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // Encodes one frame of width x height x 3 bytes.
  void AddFrame(const std::uint8_t* rgb);
  // Flushes the encoder, writes the trailer and renames the file into place.
  void Close();

 private:
  void Drain();  // writes every packet the encoder has ready
  void Fail(const std::string& what, int error);

  std::string path_, partial_;
  int width_, height_;
  std::int64_t next_pts_ = 0;
  AVFormatContext* format_ = nullptr;
  AVCodecContext* codec_ = nullptr;
  AVStream* stream_ = nullptr;
  AVFrame* frame_ = nullptr;
  AVPacket* packet_ = nullptr;
  SwsContext* sws_ = nullptr;
  bool header_written_ = false, closed_ = false;
};

}  // namespace wiser::datasets
