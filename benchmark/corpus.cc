#include "benchmark/corpus.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>

#include "benchmark/progress.h"
#include "benchmark/scene_facts.h"
#include "common/digest.h"
#include "common/file_io.h"
#include "scenes/inverse_kinematics.h"
#include "scenes/render/renderer.h"
#include "scenes/world.h"
#include "tasks/pictures.h"
#include "tasks/scene_setup.h"
#include "tasks/waypoint_planner.h"

namespace wiser::benchmark {
namespace {

using nlohmann::ordered_json;

constexpr int kScale = 2;  // frames are stored at half the main camera's size
constexpr double kFingerOpen = 0.04;
constexpr double kFingerOnCube = 0.5 * scenes::kCubeEdge;

// Whether the renderer draws `source`: tried once at the smallest size, so a
// picture it refuses (an emoji sequence the font has no single glyph for, a
// code point it lacks) is skipped at load, named on stderr, instead of ending
// the corpus mid-way. A missing font (std::runtime_error) still ends it.
bool Drawable(const nlohmann::json& id, const nlohmann::json& source) {
  try {
    tasks::RenderPicture(source, 16);
    return true;
  } catch (const std::invalid_argument& e) {
    std::cerr << "corpus: skipping picture " << id.dump() << ": " << e.what() << "\n";
    return false;
  }
}

// k distinct indices of [0, n).
std::vector<int> Distinct(std::mt19937_64& rng, int n, int k) {
  std::vector<int> out;
  while (static_cast<int>(out.size()) < k) {
    const int i = static_cast<int>(rng() % static_cast<std::uint64_t>(n));
    if (std::find(out.begin(), out.end(), i) == out.end()) out.push_back(i);
  }
  return out;
}

double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
}

// Pixel (at the main camera's full size) of a world point.
std::array<double, 2> Project(const scenes::CameraSpec& camera, const Eigen::Isometry3d& X_WC,
                              const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d p = X_WC.inverse() * p_W;
  return {camera.fx() * p.x() / p.z() + camera.cx(), camera.fy() * p.y() / p.z() + camera.cy()};
}

ordered_json Pixel(const std::array<double, 2>& px) {
  return ordered_json::array({std::round(px[0] * 10) / 10, std::round(px[1] * 10) / 10});
}

// Half-size frame: the mean of each 2 x 2 block, rounded.
void AppendHalfSize(const scenes::ImageRgb8& image, std::string* out) {
  const int w = image.width / kScale, h = image.height / kScale;
  const auto at = [&](int x, int y, int c) {
    return static_cast<int>(image.data[(static_cast<size_t>(y) * image.width + x) * 3 + c]);
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) {
        const int sum = at(2 * x, 2 * y, c) + at(2 * x + 1, 2 * y, c) + at(2 * x, 2 * y + 1, c) +
                        at(2 * x + 1, 2 * y + 1, c);
        out->push_back(static_cast<char>((sum + 2) / 4));
      }
    }
  }
}

// The scene part of a scene's record: its cubes (colour, rest pixel) and
// pictures (id, centre and corner pixels).
ordered_json SceneRecord(int index, const CorpusKnowledge& k, const std::vector<int>& colours,
                         const std::vector<int>& pictures, const scenes::CameraSpec& camera,
                         const Eigen::Isometry3d& X_WC,
                         const std::array<Eigen::Vector3d, scenes::kNumCubes>& cube_rest,
                         const std::array<Eigen::Vector3d, scenes::kNumPictures>& picture_centre) {
  ordered_json scene{
      {"scene", index}, {"cubes", ordered_json::array()}, {"pictures", ordered_json::array()}};
  for (int i = 0; i < scenes::kNumCubes; ++i) {
    const CorpusColour& c = k.colours[colours[i]];
    scene["cubes"].push_back(
        {{"colour", c.name},
         {"rgb", ordered_json::array({std::lround(c.rgb.x() * 255), std::lround(c.rgb.y() * 255),
                                      std::lround(c.rgb.z() * 255)})},
         {"rest_px", Pixel(Project(camera, X_WC, cube_rest[i]))}});
  }
  for (int j = 0; j < scenes::kNumPictures; ++j) {
    ordered_json corners = ordered_json::array();
    for (const auto& [dx, dy] :
         std::array<std::pair<double, double>, 4>{{{-1, -1}, {-1, 1}, {1, 1}, {1, -1}}}) {
      const Eigen::Vector3d c =
          picture_centre[j] + 0.5 * scenes::kPictureSize * Eigen::Vector3d(dx, dy, 0);
      corners.push_back(Pixel(Project(camera, X_WC, c)));
    }
    scene["pictures"].push_back({{"id", k.pictures[pictures[j]].at("id")},
                                 {"centre_px", Pixel(Project(camera, X_WC, picture_centre[j]))},
                                 {"corners_px", corners}});
  }
  return scene;
}

// One scene: its description record and its frames.
void MakeScene(const CorpusOptions& o, const CorpusKnowledge& k, int index,
               const std::string& cache) {
  std::mt19937_64 rng(tasks::MixSeed(static_cast<std::uint64_t>(o.seed), "wiser-mini-corpus",
                                     static_cast<std::uint64_t>(index)));
  const std::vector<int> pictures = Distinct(rng, static_cast<int>(k.pictures.size()), 3);
  const std::vector<int> colours = Distinct(rng, static_cast<int>(k.colours.size()), 4);
  scenes::SceneDescription d;
  for (int c : colours) d.cubes.push_back({k.colours[c].name, k.colours[c].rgb});
  for (int p : pictures) {
    d.pictures.push_back({k.pictures[p].at("id").get<std::string>(),
                          tasks::CachedPicture(k.pictures[p].at("source"), cache)});
  }
  const auto world = scenes::World::Build(d);
  scenes::RobotKinematics kin(world);
  const scenes::JointVector reset = [] {
    scenes::JointVector q;
    std::copy(scenes::kResetJoints.begin(), scenes::kResetJoints.end(), q.begin());
    return q;
  }();
  kin.SetJoints(reset);
  const Eigen::Matrix3d R_down = tasks::TopDownGraspRotation(kin, reset);
  const std::vector<Eigen::Isometry3d> reset_poses = kin.VisualPoses();

  // Body index of each cube and picture, and their jittered layout.
  std::array<int, scenes::kNumCubes> cube_body{};
  std::array<int, scenes::kNumPictures> picture_body{};
  const auto& segments = world->segments();
  for (size_t b = 0; b < segments.size(); ++b) {
    if (segments[b].kind == scenes::SegmentKind::kCube) cube_body[segments[b].slot] = b;
    if (segments[b].kind == scenes::SegmentKind::kPicture) picture_body[segments[b].slot] = b;
  }
  std::array<Eigen::Vector3d, scenes::kNumCubes> cube_rest;
  std::array<Eigen::Vector3d, scenes::kNumPictures> picture_centre;
  for (int i = 0; i < scenes::kNumCubes; ++i) {
    cube_rest[i] = scenes::CubeRestPosition(i) +
                   Eigen::Vector3d(Uniform(rng, -0.03, 0.03), Uniform(rng, -0.02, 0.02), 0);
  }
  for (int j = 0; j < scenes::kNumPictures; ++j) {
    picture_centre[j] =
        Eigen::Vector3d(scenes::kPictureX + Uniform(rng, -0.02, 0.02),
                        scenes::kPictureY[j] + Uniform(rng, -0.015, 0.015), scenes::kPictureZ);
  }

  const scenes::CameraSpec camera = world->main_camera();
  const Eigen::Isometry3d X_WC = world->X_WMainCamera();
  scenes::Renderer renderer(world->visuals());
  std::string frames;
  ordered_json labels = ordered_json::array();
  static const char* const kModes[] = {"reach", "hold", "over", "idle"};
  for (int f = 0; f < o.frames; ++f) {
    const double r = Uniform(rng, 0, 1);
    const int mode = r < 0.3 ? 0 : r < 0.5 ? 1 : r < 0.85 ? 2 : 3;
    const int cube = static_cast<int>(rng() % scenes::kNumCubes);
    const int picture = static_cast<int>(rng() % scenes::kNumPictures);
    Eigen::Vector3d tcp;
    double finger = kFingerOpen;
    int held = -1;
    scenes::JointVector q = reset;
    if (mode == 0) {
      tcp = cube_rest[cube] + Eigen::Vector3d(Uniform(rng, -0.01, 0.01), Uniform(rng, -0.01, 0.01),
                                              Uniform(rng, 0.0, 0.12));
    } else if (mode == 1) {
      tcp = {Uniform(rng, -0.2, 0.15), Uniform(rng, -0.3, 0.3), Uniform(rng, 0.05, 0.18)};
      held = cube;
    } else if (mode == 2) {
      tcp = picture_centre[picture] +
            Eigen::Vector3d(Uniform(rng, -0.035, 0.035), Uniform(rng, -0.035, 0.035), 0);
      tcp.z() = scenes::kGoalZ + std::max(0.0, Uniform(rng, -0.02, 0.06));
      held = cube;
    }
    if (mode == 3) {
      for (int j = 0; j < scenes::kNumArmJoints; ++j) q[j] += 0.15 * Uniform(rng, -1, 1);
      finger = Uniform(rng, 0, 1) < 0.5 ? kFingerOpen : 0.0;
      q[7] = q[8] = finger;
      q = world->ClampToLimits(q);
    } else {
      if (held >= 0)
        finger = kFingerOnCube;
      else if (Uniform(rng, 0, 1) < 0.3)
        finger = kFingerOnCube;
      Eigen::Isometry3d X_target = Eigen::Isometry3d::Identity();
      X_target.linear() = R_down;
      X_target.translation() = tcp;
      scenes::IkResult ik = scenes::SolveTcpPose(kin, world->joints(), X_target, reset);
      q = ik.q;
      q[7] = q[8] = finger;
    }
    kin.SetJoints(q);
    const Eigen::Vector3d p_tcp = kin.TcpPose().translation();
    std::vector<Eigen::Isometry3d> poses = kin.VisualPoses();
    std::array<Eigen::Vector3d, scenes::kNumCubes> cube_at = cube_rest;
    if (held >= 0) cube_at[held] = p_tcp;
    for (int i = 0; i < scenes::kNumCubes; ++i) {
      Eigen::Isometry3d X = reset_poses[cube_body[i]];
      X.translation() = cube_at[i];
      poses[cube_body[i]] = X;
    }
    for (int j = 0; j < scenes::kNumPictures; ++j) {
      Eigen::Isometry3d X = reset_poses[picture_body[j]];
      X.translation() = picture_centre[j];
      poses[picture_body[j]] = X;
    }
    const auto rgb = renderer.Render(camera, X_WC, poses, {}).rgb;
    AppendHalfSize(rgb, &frames);

    int under = -1;
    for (int j = 0; j < scenes::kNumPictures; ++j) {
      const Eigen::Vector3d dp = p_tcp - picture_centre[j];
      if (std::abs(dp.x()) <= 0.5 * scenes::kPictureSize &&
          std::abs(dp.y()) <= 0.5 * scenes::kPictureSize) {
        under = j;
      }
    }
    ordered_json cubes_px = ordered_json::array();
    for (int i = 0; i < scenes::kNumCubes; ++i) {
      cubes_px.push_back(Pixel(Project(camera, X_WC, cube_at[i])));
    }
    ordered_json joints = ordered_json::array();
    for (double v : q) joints.push_back(std::round(v * 1e5) / 1e5);
    labels.push_back({{"frame", f},
                      {"mode", kModes[mode]},
                      {"tcp_px", Pixel(Project(camera, X_WC, p_tcp))},
                      {"ground_px", Pixel(Project(camera, X_WC, {p_tcp.x(), p_tcp.y(), 0.0}))},
                      {"tcp_height", std::round(p_tcp.z() * 1e4) / 1e4},
                      {"gripper_closed", finger < kFingerOpen},
                      {"held", held},
                      {"under", under},
                      {"cubes_px", cubes_px},
                      {"q", joints}});
  }

  ordered_json scene =
      SceneRecord(index, k, colours, pictures, camera, X_WC, cube_rest, picture_centre);
  scene["frames"] = labels;
  const std::filesystem::path base = std::filesystem::path(o.out_dir) / "scenes" / [&] {
    std::ostringstream name;
    name << std::setw(6) << std::setfill('0') << index;
    return name.str();
  }();
  common::WriteFileAtomically(base.string() + ".rgb", frames);
  common::WriteFileAtomically(base.string() + ".json", scene.dump() + "\n");
}

}  // namespace

CorpusKnowledge LoadCorpusKnowledge(const std::string& path) {
  std::ifstream in(path);
  if (!in)
    throw CorpusInputError("--knowledge: cannot read '" + path +
                           "'; make it with mini/knowledge.py");
  nlohmann::json k;
  try {
    in >> k;
  } catch (const nlohmann::json::exception& e) {
    throw CorpusInputError("--knowledge: '" + path + "' is not JSON: " + e.what());
  }
  if (!k.contains("pictures") || !k["pictures"].is_array() || !k.contains("colours") ||
      !k["colours"].is_array()) {
    throw CorpusInputError("--knowledge: '" + path + "' has no 'pictures' and 'colours' arrays");
  }
  CorpusKnowledge out;
  for (const auto& p : k["pictures"]) {
    const auto& s = p.at("source");
    if ((s.contains("emoji") || s.contains("text") || s.contains("shape")) &&
        Drawable(p.value("id", nlohmann::json()), s)) {
      out.pictures.push_back(p);
    } else {
      ++out.skipped_pictures;
    }
  }
  for (const auto& c : k["colours"]) {
    const auto& rgb = c.at("rgb");
    out.colours.push_back(
        {c.at("name").get<std::string>(),
         Eigen::Vector3f(rgb.at(0).get<float>(), rgb.at(1).get<float>(), rgb.at(2).get<float>()) /
             255.0f});
  }
  if (out.pictures.size() < scenes::kNumPictures || out.colours.size() < scenes::kNumCubes) {
    throw CorpusInputError("--knowledge: '" + path + "' has " +
                           std::to_string(out.pictures.size()) + " drawable pictures and " +
                           std::to_string(out.colours.size()) + " colours; need at least 3 and 4");
  }
  return out;
}

CorpusSummary MakeCorpus(const CorpusOptions& o) {
  const CorpusKnowledge k = LoadCorpusKnowledge(o.knowledge);
  const std::string cache = o.picture_cache.empty()
                                ? (std::filesystem::path(o.out_dir) / "pictures").string()
                                : o.picture_cache;
  std::filesystem::create_directories(std::filesystem::path(o.out_dir) / "scenes");
  ordered_json header{{"schema", "wiser-mini-corpus-1"},
                      {"knowledge_sha256", common::FileSha256Digest(o.knowledge)},
                      {"seed", o.seed},
                      {"scenes", o.scenes},
                      {"frames_per_scene", o.frames},
                      {"frame_width", scenes::kMainCameraWidth / kScale},
                      {"frame_height", scenes::kMainCameraHeight / kScale},
                      {"pixel_scale", kScale},
                      {"pictures_drawable", k.pictures.size()},
                      {"pictures_skipped", k.skipped_pictures},
                      {"colours", k.colours.size()}};
  const std::string header_path = (std::filesystem::path(o.out_dir) / "corpus.json").string();
  if (std::filesystem::exists(header_path)) {
    std::ifstream in(header_path);
    const ordered_json old = ordered_json::parse(in);
    if (old != header) {
      throw CorpusInputError("--out: '" + o.out_dir +
                             "' holds a corpus made with other parameters (" + header_path +
                             "); use another folder");
    }
  }
  common::WriteFileAtomically(header_path, header.dump(2) + "\n");
  WriteSceneFacts(cache, scenes::SceneDescription{}.wrist_width,
                  (std::filesystem::path(o.out_dir) / "scene_facts.json").string());
  std::vector<int> todo;
  for (int s = 0; s < o.scenes; ++s) {
    std::ostringstream name;
    name << std::setw(6) << std::setfill('0') << s;
    const auto base = std::filesystem::path(o.out_dir) / "scenes" / name.str();
    if (!std::filesystem::exists(base.string() + ".rgb") ||
        !std::filesystem::exists(base.string() + ".json")) {
      todo.push_back(s);
    }
  }
  Progress progress("corpus", o.scenes, o.scenes - todo.size());
  for (size_t i = 0; i < todo.size(); ++i) {
    MakeScene(o, k, todo[i], cache);
    progress.Update(i + 1);
  }
  progress.Finish();
  return {static_cast<int>(k.pictures.size()), static_cast<int>(k.colours.size()),
          k.skipped_pictures};
}

}  // namespace wiser::benchmark
