#include "datasets/demo_source.h"

#include <hdf5.h>
#include <libdeflate.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace wiser::datasets {
namespace {

[[noreturn]] void Fail(const std::string& where, const std::string& what) {
  throw std::runtime_error("export: " + where + ": " + what);
}

struct Hid {
  hid_t id;
  herr_t (*close)(hid_t);
  Hid(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  ~Hid() {
    if (id >= 0) close(id);
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
};

struct DecompressorDeleter {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};

// Reads an image dataset [T, H, W, 3] uint8; sets *height, *width.
std::vector<std::uint8_t> ReadFrames(hid_t group, const char* name, int* height, int* width,
                                     const std::string& where) {
  Hid dataset(H5Dopen2(group, name, H5P_DEFAULT), H5Dclose);
  if (dataset.id < 0) Fail(where, std::string("missing dataset '") + name + "'");
  Hid space(H5Dget_space(dataset.id), H5Sclose);
  hsize_t dims[4] = {0, 0, 0, 0};
  if (H5Sget_simple_extent_ndims(space.id) != 4 ||
      H5Sget_simple_extent_dims(space.id, dims, nullptr) != 4 || dims[3] != 3) {
    Fail(where, std::string("dataset '") + name + "' is not [T, H, W, 3]");
  }
  *height = static_cast<int>(dims[1]);
  *width = static_cast<int>(dims[2]);
  const std::size_t frame_bytes = dims[1] * dims[2] * 3;
  std::vector<std::uint8_t> data(dims[0] * frame_bytes);

  // Fast path: one frame per chunk, deflate as the only filter (how wiser
  // demos writes them). Anything else goes through HDF5's own read.
  Hid plist(H5Dget_create_plist(dataset.id), H5Pclose);
  hsize_t chunk[4] = {0, 0, 0, 0};
  bool fast = H5Pget_layout(plist.id) == H5D_CHUNKED && H5Pget_chunk(plist.id, 4, chunk) == 4 &&
              chunk[0] == 1 && chunk[1] == dims[1] && chunk[2] == dims[2] && chunk[3] == 3 &&
              H5Pget_nfilters(plist.id) == 1;
  if (fast) {
    unsigned flags = 0, config = 0;
    std::size_t n = 0;
    fast = H5Pget_filter2(plist.id, 0, &flags, &n, nullptr, 0, nullptr, &config) ==
           H5Z_FILTER_DEFLATE;
  }
  if (!fast) {
    if (!data.empty() &&
        H5Dread(dataset.id, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0) {
      Fail(where, std::string("cannot read dataset '") + name + "'");
    }
    return data;
  }
  std::unique_ptr<libdeflate_decompressor, DecompressorDeleter> inflater(
      libdeflate_alloc_decompressor());
  if (!inflater) Fail(where, "cannot allocate a decompressor");
  std::vector<std::uint8_t> compressed;
  for (hsize_t t = 0; t < dims[0]; ++t) {
    const hsize_t offset[4] = {t, 0, 0, 0};
    hsize_t size = 0;
    if (H5Dget_chunk_storage_size(dataset.id, offset, &size) < 0) {
      Fail(where, std::string("no chunk for frame ") + std::to_string(t) + " of '" + name + "'");
    }
    compressed.resize(size);
    std::uint32_t filter_mask = 0;
    if (H5Dread_chunk(dataset.id, H5P_DEFAULT, offset, &filter_mask, compressed.data()) < 0) {
      Fail(where, std::string("cannot read frame ") + std::to_string(t) + " of '" + name + "'");
    }
    std::uint8_t* out = data.data() + t * frame_bytes;
    if (filter_mask & 1u) {  // deflate was skipped for this chunk: stored as is
      if (size != frame_bytes) Fail(where, std::string("bad raw chunk in '") + name + "'");
      std::copy(compressed.begin(), compressed.end(), out);
      continue;
    }
    std::size_t written = 0;
    if (libdeflate_zlib_decompress(inflater.get(), compressed.data(), size, out, frame_bytes,
                                   &written) != LIBDEFLATE_SUCCESS ||
        written != frame_bytes) {
      Fail(where, std::string("frame ") + std::to_string(t) + " of '" + name +
                      "' does not inflate to " + std::to_string(frame_bytes) + " bytes");
    }
  }
  return data;
}

}  // namespace

std::vector<DemoEpisodeRef> ListDemoEpisodes(const std::string& demos_dir) {
  const std::filesystem::path dir(demos_dir);
  const std::string index_path = (dir / "index.json").string();
  std::ifstream in(index_path);
  if (!in) {
    Fail(index_path, "missing: DEMOS must be a folder written by `wiser demos` (it lists the files)");
  }
  nlohmann::json index;
  try {
    index = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    Fail(index_path, std::string("not JSON: ") + e.what());
  }
  if (!index.contains("files") || !index["files"].is_array() || index["files"].empty()) {
    Fail(index_path, "lists no files");
  }
  std::vector<DemoEpisodeRef> refs;
  for (const auto& f : index["files"]) {
    const std::string file = f.at("file").get<std::string>();
    const std::string path = (dir / file).string();
    if (!std::filesystem::exists(path)) Fail(index_path, "lists " + file + ", which is missing");
    for (const auto& t : f.at("trajectories")) {
      DemoEpisodeRef r;
      r.path = path;
      r.file = file;
      r.group = t.at("group").get<std::string>();
      r.category = f.at("category").get<std::string>();
      r.split = f.at("split").get<std::string>();
      r.task_id = t.at("task_id").get<std::string>();
      r.instruction = t.at("instruction").get<std::string>();
      r.outcome = t.at("outcome").get<std::string>();
      r.episode = t.at("episode").get<int>();
      r.frames = t.at("frames").get<int>();
      refs.push_back(std::move(r));
    }
  }
  std::stable_sort(refs.begin(), refs.end(), [](const DemoEpisodeRef& a, const DemoEpisodeRef& b) {
    const bool a_train = a.split == "train", b_train = b.split == "train";
    if (a_train != b_train) return a_train;
    if (a.split != b.split) return a.split < b.split;
    if (a.file != b.file) return a.file < b.file;
    return a.group < b.group;
  });
  return refs;
}

tasks::DemoTrajectory ReadDemoEpisode(const DemoEpisodeRef& ref, bool cameras) {
  tasks::DemoTrajectory t = tasks::ReadDemoTrajectory(ref.path, ref.group, false);
  const std::string where = ref.path + ":" + ref.group;
  if (t.frames != ref.frames) {
    Fail(where, std::to_string(t.frames) + " frames; index.json says " +
                    std::to_string(ref.frames));
  }
  if (!cameras) return t;
  Hid file(H5Fopen(ref.path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (file.id < 0) Fail(ref.path, "not a readable HDF5 file");
  Hid group(H5Gopen2(file.id, ref.group.c_str(), H5P_DEFAULT), H5Gclose);
  if (group.id < 0) Fail(where, "no such trajectory");
  t.main_rgb = ReadFrames(group.id, "main_rgb", &t.main_height, &t.main_width, where);
  t.wrist_rgb = ReadFrames(group.id, "wrist_rgb", &t.wrist_height, &t.wrist_width, where);
  return t;
}

}  // namespace wiser::datasets
