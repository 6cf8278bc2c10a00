#include "infer/frame_source.h"

#include "core/util/check.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libswscale/swscale.h>
}

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <memory>
#include <set>

namespace host3r::infer {

namespace fs = core::fs;

std::vector<int> evenly_spaced_indices(int count, int num_frames) {
  std::vector<int> out;
  if (count <= 0) return out;
  if (num_frames <= 0 || num_frames >= count) {
    for (int i = 0; i < count; ++i) out.push_back(i);
    return out;
  }
  if (num_frames == 1) return {0};
  for (int k = 0; k < num_frames; ++k) {
    const int i = static_cast<int>(std::lround(static_cast<double>(k) * (count - 1) / (num_frames - 1)));
    if (out.empty() || out.back() != i) out.push_back(i);
  }
  return out;
}

namespace {
// Trailing decimal digits of the stem, or -1.
int64_t trailing_number(const std::string& stem) {
  size_t b = stem.size();
  while (b > 0 && std::isdigit(static_cast<unsigned char>(stem[b - 1]))) --b;
  if (b == stem.size() || stem.size() - b > 17) return -1;
  return std::stoll(stem.substr(b));
}
}  // namespace

std::vector<std::pair<int64_t, fs::path>> list_numbered_files(const fs::path& dir) {
  if (!fs::is_directory(dir)) core::throw_input_error("{}: not a directory", dir.string());
  std::map<int64_t, fs::path> by_id;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    const int64_t id = trailing_number(entry.path().stem().string());
    if (id < 0) continue;
    auto [it, inserted] = by_id.emplace(id, entry.path());
    if (!inserted)
      core::throw_input_error("{}: files {} and {} have the same frame number {}", dir.string(),
                              it->second.filename().string(), entry.path().filename().string(), id);
  }
  return {by_id.begin(), by_id.end()};
}

bool is_video_file(const fs::path& path) {
  if (!fs::is_regular_file(path)) return false;
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  static const std::set<std::string> kVideo = {".mp4", ".mov", ".avi", ".mkv", ".webm", ".m4v", ".mpg",
                                                ".mpeg", ".wmv", ".flv", ".nut", ".ts", ".y4m"};
  return kVideo.count(ext) != 0;
}

namespace {
std::string av_error(int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(code, buf, sizeof(buf));
  return buf;
}

struct FormatCloser {
  void operator()(AVFormatContext* f) const { avformat_close_input(&f); }
};
struct CodecFreer {
  void operator()(AVCodecContext* c) const { avcodec_free_context(&c); }
};
struct FrameFreer {
  void operator()(AVFrame* f) const { av_frame_free(&f); }
};
struct PacketFreer {
  void operator()(AVPacket* p) const { av_packet_free(&p); }
};
struct SwsFreer {
  void operator()(SwsContext* s) const { sws_freeContext(s); }
};

std::unique_ptr<AVFormatContext, FormatCloser> open_video(const fs::path& path, int* stream_index) {
  AVFormatContext* raw = nullptr;
  if (int rc = avformat_open_input(&raw, path.c_str(), nullptr, nullptr); rc < 0)
    core::throw_input_error("{}: cannot open video: {}", path.string(), av_error(rc));
  std::unique_ptr<AVFormatContext, FormatCloser> fmt(raw);
  if (int rc = avformat_find_stream_info(fmt.get(), nullptr); rc < 0)
    core::throw_input_error("{}: cannot read stream info: {}", path.string(), av_error(rc));
  const int s = av_find_best_stream(fmt.get(), AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  if (s < 0) core::throw_input_error("{}: no video stream", path.string());
  *stream_index = s;
  return fmt;
}
}  // namespace

std::vector<core::ImageU8> read_video_frames(const fs::path& path, int num_frames, std::vector<int64_t>* ids,
                                             int* count_out) {
  int stream = -1;
  int count = 0;
  {
    auto fmt = open_video(path, &stream);
    std::unique_ptr<AVPacket, PacketFreer> pkt(av_packet_alloc());
    while (av_read_frame(fmt.get(), pkt.get()) >= 0) {
      if (pkt->stream_index == stream) ++count;
      av_packet_unref(pkt.get());
    }
  }
  if (count == 0) core::throw_input_error("{}: the video stream has no frames", path.string());
  const std::vector<int> wanted = evenly_spaced_indices(count, num_frames);
  auto fmt = open_video(path, &stream);
  const AVCodecParameters* par = fmt->streams[stream]->codecpar;
  const AVCodec* codec = avcodec_find_decoder(par->codec_id);
  if (codec == nullptr)
    core::throw_input_error("{}: no decoder for codec '{}'", path.string(), avcodec_get_name(par->codec_id));
  std::unique_ptr<AVCodecContext, CodecFreer> ctx(avcodec_alloc_context3(codec));
  avcodec_parameters_to_context(ctx.get(), par);
  ctx->thread_count = 1;
  if (int rc = avcodec_open2(ctx.get(), codec, nullptr); rc < 0)
    core::throw_input_error("{}: cannot open decoder: {}", path.string(), av_error(rc));
  std::unique_ptr<AVPacket, PacketFreer> pkt(av_packet_alloc());
  std::unique_ptr<AVFrame, FrameFreer> frame(av_frame_alloc());
  std::unique_ptr<SwsContext, SwsFreer> sws;
  std::vector<core::ImageU8> out;
  if (ids) ids->clear();
  size_t next = 0;
  int decoded = 0;
  auto drain = [&]() {
    while (next < wanted.size()) {
      const int rc = avcodec_receive_frame(ctx.get(), frame.get());
      if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return;
      if (rc < 0) core::throw_input_error("{}: decoding failed: {}", path.string(), av_error(rc));
      if (decoded == wanted[next]) {
        const int w = frame->width, h = frame->height;
        sws.reset(sws_getCachedContext(sws.release(), w, h, static_cast<AVPixelFormat>(frame->format), w, h,
                                       AV_PIX_FMT_RGB24, SWS_BILINEAR, nullptr, nullptr, nullptr));
        HOST3R_CHECK_MSG(sws != nullptr, "swscale context for {}x{}", w, h);
        core::ImageU8 img(w, h, 3);
        uint8_t* dst[4] = {img.data.data(), nullptr, nullptr, nullptr};
        int dst_stride[4] = {3 * w, 0, 0, 0};
        sws_scale(sws.get(), frame->data, frame->linesize, 0, h, dst, dst_stride);
        out.push_back(std::move(img));
        if (ids) ids->push_back(decoded);
        ++next;
      }
      ++decoded;
      av_frame_unref(frame.get());
    }
  };
  while (next < wanted.size() && av_read_frame(fmt.get(), pkt.get()) >= 0) {
    if (pkt->stream_index == stream) {
      if (int rc = avcodec_send_packet(ctx.get(), pkt.get()); rc < 0 && rc != AVERROR(EAGAIN))
        core::throw_input_error("{}: decoding failed: {}", path.string(), av_error(rc));
      drain();
    }
    av_packet_unref(pkt.get());
  }
  avcodec_send_packet(ctx.get(), nullptr);
  drain();
  if (next < wanted.size())
    core::throw_input_error("{}: {} packets but only {} frames decoded (wanted index {})", path.string(), count,
                            decoded, wanted[next]);
  if (count_out) *count_out = count;
  return out;
}

std::vector<InputFrame> load_frames(const fs::path& frames, const fs::path& mask_dir, int num_frames) {
  std::vector<InputFrame> out;
  if (is_video_file(frames)) {
    std::vector<int64_t> ids;
    std::vector<core::ImageU8> images = read_video_frames(frames, num_frames, &ids);
    for (size_t k = 0; k < images.size(); ++k) out.push_back({ids[k], std::move(images[k]), {}});
  } else {
    const auto files = list_numbered_files(frames);
    if (files.empty()) core::throw_input_error("{}: no numbered image files", frames.string());
    for (int k : evenly_spaced_indices(static_cast<int>(files.size()), num_frames))
      out.push_back({files[k].first, core::read_image_u8(files[k].second, 3), {}});
  }
  if (!mask_dir.empty()) {
    std::map<int64_t, fs::path> masks;
    for (auto& [id, p] : list_numbered_files(mask_dir)) masks.emplace(id, p);
    for (InputFrame& f : out) {
      auto it = masks.find(f.id);
      if (it == masks.end()) core::throw_input_error("{}: no mask for frame {}", mask_dir.string(), f.id);
      core::ImageU8 m = core::read_image_u8(it->second, 1);
      if (m.width != f.rgb.width || m.height != f.rgb.height)
        core::throw_input_error("{}: mask is {}x{}, frame {} is {}x{}", it->second.string(), m.width, m.height,
                                f.id, f.rgb.width, f.rgb.height);
      for (uint8_t& v : m.data) v = v ? 255 : 0;
      f.mask = std::move(m);
    }
  }
  return out;
}

}  // namespace host3r::infer
