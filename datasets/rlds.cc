#include "datasets/rlds.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "datasets/tfrecord_writer.h"
#include "example.pb.h"

namespace wiser::datasets {
namespace {

using Json = nlohmann::ordered_json;
namespace fs = std::filesystem;

constexpr const char* kName = "wiser_demos";
constexpr const char* kVersion = "1.0.0";

fs::path DatasetDir(const ExportOptions& options) {
  return fs::path(options.out_dir) / kName / kVersion;
}

std::string ShardName(const std::string& split, std::size_t index, std::size_t count) {
  char text[160];
  std::snprintf(text, sizeof text, "%s-%s.tfrecord-%05zu-of-%05zu", kName, split.c_str(), index,
                count);
  return text;
}

// The splits in episode order, each with its episodes' indices.
std::vector<std::pair<std::string, std::vector<std::size_t>>> Splits(
    const std::vector<DemoEpisodeRef>& episodes) {
  std::vector<std::pair<std::string, std::vector<std::size_t>>> splits;
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    if (splits.empty() || splits.back().first != episodes[i].split) {
      splits.push_back({episodes[i].split, {}});
    }
    splits.back().second.push_back(i);
  }
  return splits;
}

tensorflow::Feature& Add(tensorflow::Example* example, const std::string& key) {
  return (*example->mutable_features()->mutable_feature())[key];
}

void Floats(tensorflow::Example* example, const std::string& key, const std::vector<double>& v) {
  auto* list = Add(example, key).mutable_float_list();
  list->mutable_value()->Reserve(static_cast<int>(v.size()));
  for (double x : v) list->add_value(static_cast<float>(x));
}

void Int64s(tensorflow::Example* example, const std::string& key,
            const std::vector<std::int64_t>& v) {
  auto* list = Add(example, key).mutable_int64_list();
  for (std::int64_t x : v) list->add_value(x);
}

void Strings(tensorflow::Example* example, const std::string& key,
             const std::vector<std::string>& v) {
  auto* list = Add(example, key).mutable_bytes_list();
  for (const std::string& x : v) list->add_value(x);
}

void Jpegs(tensorflow::Example* example, const std::string& key,
           const std::vector<std::uint8_t>& frames, int count, int width, int height) {
  auto* list = Add(example, key).mutable_bytes_list();
  const std::size_t frame_bytes = static_cast<std::size_t>(width) * height * 3;
  cv::Mat bgr;
  std::vector<std::uint8_t> jpeg;
  const std::vector<int> params = {cv::IMWRITE_JPEG_QUALITY, kRldsJpegQuality};
  for (int f = 0; f < count; ++f) {
    const cv::Mat rgb(height, width, CV_8UC3,
                      const_cast<std::uint8_t*>(frames.data() + f * frame_bytes));
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    if (!cv::imencode(".jpg", bgr, jpeg, params)) {
      throw std::runtime_error("rlds: JPEG encoding failed for " + key + " frame " +
                               std::to_string(f));
    }
    list->add_value(reinterpret_cast<const char*>(jpeg.data()), jpeg.size());
  }
}

std::string EpisodeExample(const DemoEpisodeRef& ref, const tasks::DemoTrajectory& t) {
  tensorflow::Example example;
  const std::size_t n = static_cast<std::size_t>(t.frames);
  Jpegs(&example, "steps/observation/image", t.main_rgb, t.frames, t.main_width, t.main_height);
  Jpegs(&example, "steps/observation/wrist_image", t.wrist_rgb, t.frames, t.wrist_width,
        t.wrist_height);
  Floats(&example, "steps/observation/state", t.joint_positions);
  Floats(&example, "steps/observation/velocity", t.joint_velocities);
  Floats(&example, "steps/observation/tcp_pose", t.tcp_pose);
  Floats(&example, "steps/action", t.actions);
  std::vector<double> reward(n), discount(n, 1.0);
  std::vector<std::int64_t> first(n, 0), last(n, 0);
  for (std::size_t s = 0; s < n; ++s) reward[s] = t.success_flags.at(s) ? 1.0 : 0.0;
  if (n > 0) {
    first[0] = 1;
    last[n - 1] = 1;
  }
  Floats(&example, "steps/reward", reward);
  Floats(&example, "steps/discount", discount);
  Int64s(&example, "steps/is_first", first);
  Int64s(&example, "steps/is_last", last);
  Int64s(&example, "steps/is_terminal", last);  // a demonstration ends where the task is done
  Strings(&example, "steps/language_instruction", std::vector<std::string>(n, ref.instruction));
  Strings(&example, "episode_metadata/file_path", {ref.file + ":" + ref.group});
  Strings(&example, "episode_metadata/task_id", {ref.task_id});
  Strings(&example, "episode_metadata/split", {ref.split});
  Strings(&example, "episode_metadata/category", {ref.category});
  Strings(&example, "episode_metadata/outcome", {ref.outcome});
  Int64s(&example, "episode_metadata/start", {ref.episode});

  // Deterministic serialisation (map entries sorted by key), so the same
  // episode always gives the same bytes.
  std::string bytes;
  {
    google::protobuf::io::StringOutputStream stream(&bytes);
    google::protobuf::io::CodedOutputStream coded(&stream);
    coded.SetSerializationDeterministic(true);
    if (!example.SerializeToCodedStream(&coded)) {
      throw std::runtime_error("rlds: cannot serialise the Example of " + ref.task_id);
    }
  }
  return bytes;
}

Json Tensor(const char* dtype, std::vector<int> dims, const std::string& description) {
  Json dimensions = Json::array();
  for (int d : dims) dimensions.push_back(std::to_string(d));
  Json shape = dims.empty() ? Json::object() : Json{{"dimensions", dimensions}};
  return Json{{"pythonClassName", dims.empty() ? "tensorflow_datasets.core.features.scalar.Scalar"
                                               : "tensorflow_datasets.core.features.tensor_feature.Tensor"},
              {"tensor", {{"shape", shape}, {"dtype", dtype}, {"encoding", "none"}}},
              {"description", description}};
}

Json Image(int width, int height, const std::string& description) {
  return Json{{"pythonClassName", "tensorflow_datasets.core.features.image_feature.Image"},
              {"image",
               {{"shape", {{"dimensions", {std::to_string(height), std::to_string(width), "3"}}}},
                {"dtype", "uint8"},
                {"encodingFormat", "jpeg"}}},
              {"description", description}};
}

Json Text(const std::string& description) {
  return Json{{"pythonClassName", "tensorflow_datasets.core.features.text_feature.Text"},
              {"text", Json::object()},
              {"description", description}};
}

Json Dict(Json features) {
  return Json{{"pythonClassName", "tensorflow_datasets.core.features.features_dict.FeaturesDict"},
              {"featuresDict", {{"features", std::move(features)}}}};
}

Json FeaturesJson(int main_w, int main_h, int wrist_w, int wrist_h) {
  Json observation{
      {"image", Image(main_w, main_h, "Main camera RGB (main_rgb).")},
      {"wrist_image", Image(wrist_w, wrist_h, "Wrist camera RGB (wrist_rgb).")},
      {"state", Tensor("float32", {9}, "Joint positions: 7 arm joints, 2 fingers (rad, m).")},
      {"velocity", Tensor("float32", {9}, "Joint velocities.")},
      {"tcp_pose", Tensor("float32", {7}, "TCP pose x, y, z, qw, qx, qy, qz.")}};
  Json steps{
      {"observation", Dict(observation)},
      {"action", Tensor("float32", {8}, "pd_joint_pos: 7 absolute joint targets, gripper in [-1, 1].")},
      {"reward", Tensor("float32", {}, "1 when the target cube rests on its goal after the step.")},
      {"discount", Tensor("float32", {}, "Always 1.")},
      {"is_first", Tensor("bool", {}, "True on the first step.")},
      {"is_last", Tensor("bool", {}, "True on the last step.")},
      {"is_terminal", Tensor("bool", {}, "True on the last step: demonstrations end done.")},
      {"language_instruction", Text("The task's instruction.")}};
  Json metadata{{"file_path", Text("Source HDF5 file and group.")},
                {"task_id", Text("WISER task id, split/category/index.")},
                {"split", Text("train or test.")},
                {"category", Text("Task category.")},
                {"outcome", Text("success or failure.")},
                {"start", Tensor("int64", {}, "Start index within the task (0: reset pose).")}};
  return Dict(Json{
      {"steps",
       {{"pythonClassName", "tensorflow_datasets.core.features.dataset_feature.Dataset"},
        {"sequence", {{"feature", Dict(steps)}, {"length", "-1"}}}}},
      {"episode_metadata", Dict(metadata)}});
}

}  // namespace

namespace {

// One unit per shard: --episodes-per-shard episodes of one split.
class RldsExporter : public DatasetExporter {
 public:
  using DatasetExporter::DatasetExporter;

  std::vector<ExportUnit> Plan(const Episodes& episodes) const override {
    std::vector<ExportUnit> units;
    const std::size_t per_shard = static_cast<std::size_t>(std::max(1, options_.episodes_per_shard));
    for (const auto& [split, indices] : Splits(episodes)) {
      const std::size_t shards = (indices.size() + per_shard - 1) / per_shard;
      for (std::size_t s = 0; s < shards; ++s) {
        ExportUnit unit;
        unit.name = ShardName(split, s, shards);
        for (std::size_t k = s * per_shard; k < std::min(indices.size(), (s + 1) * per_shard); ++k) {
          unit.episodes.push_back(indices[k]);
        }
        units.push_back(std::move(unit));
      }
    }
    return units;
  }

  Json WriteUnit(const ExportUnit& unit, const Episodes& episodes) const override {
    const fs::path dir = DatasetDir(options_);
    fs::create_directories(dir);
    TfRecordWriter writer((dir / unit.name).string());
    Json cameras;
    std::int64_t steps = 0;
    for (std::size_t i : unit.episodes) {
      const DemoEpisodeRef& ref = episodes.at(i);
      const tasks::DemoTrajectory t = ReadDemoEpisode(ref);
      writer.Write(EpisodeExample(ref, t));
      cameras = Json::array({t.main_width, t.main_height, t.wrist_width, t.wrist_height});
      steps += t.frames;
    }
    writer.Close();
    return Json{{"split", episodes.at(unit.episodes.at(0)).split},
                {"episodes", unit.episodes.size()},
                {"steps", steps},
                {"bytes", writer.bytes()},
                {"cameras", cameras}};
  }

  void Finish(const Episodes& episodes, const std::vector<ExportUnit>& units,
                const std::vector<Json>& records) const override {
    const fs::path dir = DatasetDir(options_);
    fs::create_directories(dir);
    // TFDS's DatasetInfo as JSON (int64 fields as strings, as protobuf's JSON
    // mapping writes them).
    std::map<std::string, std::pair<std::vector<std::string>, std::uint64_t>> per_split;
    for (std::size_t u = 0; u < units.size(); ++u) {
      auto& [lengths, bytes] = per_split[records[u].at("split").get<std::string>()];
      lengths.push_back(std::to_string(records[u].at("episodes").get<std::size_t>()));
      bytes += records[u].at("bytes").get<std::uint64_t>();
      if (records[u].at("cameras") != records[0].at("cameras")) {
        throw std::runtime_error("rlds: shard " + units[u].name + " has other camera sizes than " +
                                 units[0].name + "; one dataset has one size per camera");
      }
    }
    Json splits = Json::array();
    for (const auto& [split, indices] : Splits(episodes)) {
      const auto& [lengths, bytes] = per_split.at(split);
      splits.push_back({{"name", split},
                        {"numBytes", std::to_string(bytes)},
                        {"shardLengths", lengths},
                        {"filepathTemplate", "{DATASET}-{SPLIT}.{FILEFORMAT}-{SHARD_X_OF_Y}"}});
    }
    Json info{{"name", kName},
              {"version", kVersion},
              {"fileFormat", "tfrecord"},
              {"moduleName", "wiser_demos"},
              {"description",
               "WISER expert demonstrations (wiser demos), one episode per Example, steps at 20 Hz."},
              {"releaseNotes", {{kVersion, "wiser export"}}},
              {"splits", splits}};
    const Json& c = records.at(0).at("cameras");
    WriteFileReplacing((dir / "dataset_info.json").string(), info.dump(2) + "\n");
    WriteFileReplacing((dir / "features.json").string(),
                       FeaturesJson(c[0], c[1], c[2], c[3]).dump(2) + "\n");
  }
};

}  // namespace

std::unique_ptr<DatasetExporter> MakeRldsExporter(const ExportOptions& options) {
  return std::make_unique<RldsExporter>(options);
}

}  // namespace wiser::datasets
