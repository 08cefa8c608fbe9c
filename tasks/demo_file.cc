#include "tasks/demo_file.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include <hdf5.h>
#include <libdeflate.h>

namespace wiser::tasks {
namespace {

constexpr int kSchemaVersion = 1;
// Level 2 keeps a trajectory at about 2.7 MB. Measured with `wiser bench
// demos --jobs 1 --count 12`: level 1 (libdeflate's fastest matchfinder) is
// slower on these images (0.25 s against 0.17 s per demo) for a slightly
// larger file; higher levels save little and cost more than rendering.
constexpr int kDeflateLevel = 2;

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw std::runtime_error("demos: " + path + ": " + what);
}

// Closes an HDF5 handle when it leaves scope.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(Handle&& other) noexcept : id_(other.id_), close_(other.close_) { other.id_ = -1; }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

void SilenceHdf5() {
  // Our own messages name the file and the dataset; HDF5's stack dump on
  // stderr would only repeat them.
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

// Creation properties of a group or dataset without the modification and
// access times HDF5 records by default, so the same trajectories give the
// same file bytes (and file digests name contents, not the hour).
Handle UntimedCreation(hid_t property_class) {
  Handle properties(H5Pcreate(property_class), H5Pclose);
  H5Pset_obj_track_times(properties.get(), 0);
  return properties;
}

// Variable-length UTF-8 strings: h5py reads them as Python str.
void WriteStringAttribute(hid_t object, const std::string& name, const std::string& value,
                          const std::string& path) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attribute(
      H5Acreate2(object, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
      H5Aclose);
  const char* text = value.c_str();
  if (!attribute.ok() || H5Awrite(attribute.get(), type.get(), &text) < 0) {
    Fail(path, "cannot write attribute '" + name + "'");
  }
}

template <typename T>
void WriteNumberAttribute(hid_t object, const std::string& name, hid_t type, const T* values,
                          hsize_t count, const std::string& path) {
  Handle space(count == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &count, nullptr), H5Sclose);
  Handle attribute(H5Acreate2(object, name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                   H5Aclose);
  if (!attribute.ok() || H5Awrite(attribute.get(), type, values) < 0) {
    Fail(path, "cannot write attribute '" + name + "'");
  }
}

template <typename T>
void WriteDataset(hid_t group, const std::string& name, hid_t type, const std::vector<T>& data,
                  const std::vector<hsize_t>& dims, const std::string& path) {
  hsize_t count = 1;
  for (const hsize_t d : dims) count *= d;
  if (count != data.size()) {
    Fail(path, "dataset '" + name + "' has " + std::to_string(data.size()) + " values for " +
                   std::to_string(count) + " cells");
  }
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  const Handle properties = UntimedCreation(H5P_DATASET_CREATE);
  Handle dataset(H5Dcreate2(group, name.c_str(), type, space.get(), H5P_DEFAULT, properties.get(),
                            H5P_DEFAULT),
                 H5Dclose);
  if (!dataset.ok() || (count > 0 && H5Dwrite(dataset.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                                              data.data()) < 0)) {
    Fail(path, "cannot write dataset '" + name + "'");
  }
}

// An image dataset [T, H, W(, C)] chunked in frames or tiles of
// data.tile_rows x data.tile_cols pixels, with the filters of
// CompressDemoImages (shuffle for multi-byte types, then deflate), written
// from its already compressed chunks; empty ones (tiles of zeros) are left
// unwritten and read as the fill value 0.
void WriteCompressedDataset(hid_t group, const std::string& name, hid_t type,
                            std::size_t element_size, const CompressedDemoImages::Dataset& data,
                            const std::vector<hsize_t>& dims, const std::string& path) {
  const hsize_t rows = static_cast<hsize_t>(data.tile_rows);
  const hsize_t cols = static_cast<hsize_t>(data.tile_cols);
  if (dims[0] > 0 && (rows == 0 || cols == 0 || dims[1] % rows != 0 || dims[2] % cols != 0)) {
    Fail(path, "dataset '" + name + "' has tiles of " + std::to_string(rows) + "x" +
                   std::to_string(cols) + " pixels that do not divide its frames");
  }
  const hsize_t tiles_down = rows == 0 ? 1 : dims[1] / rows;
  const hsize_t tiles_across = cols == 0 ? 1 : dims[2] / cols;
  if (data.chunks.size() != dims[0] * tiles_down * tiles_across) {
    Fail(path, "dataset '" + name + "' has " + std::to_string(data.chunks.size()) +
                   " compressed chunks for " + std::to_string(dims[0]) + " frames of " +
                   std::to_string(tiles_down * tiles_across));
  }
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  const Handle properties = UntimedCreation(H5P_DATASET_CREATE);
  if (dims[0] > 0) {
    std::vector<hsize_t> chunk = dims;
    chunk[0] = 1;
    chunk[1] = rows;
    chunk[2] = cols;
    H5Pset_chunk(properties.get(), static_cast<int>(chunk.size()), chunk.data());
    if (element_size > 1) H5Pset_shuffle(properties.get());
    H5Pset_deflate(properties.get(), kDeflateLevel);
    // Chunks never written read as this (HDF5's default, stated).
    const std::uint64_t zero = 0;
    H5Pset_fill_value(properties.get(), type, &zero);
  }
  Handle dataset(H5Dcreate2(group, name.c_str(), type, space.get(), H5P_DEFAULT, properties.get(),
                            H5P_DEFAULT),
                 H5Dclose);
  if (!dataset.ok()) Fail(path, "cannot create dataset '" + name + "'");
  std::vector<hsize_t> offset(dims.size(), 0);
  std::size_t c = 0;
  for (hsize_t t = 0; t < dims[0]; ++t) {
    offset[0] = t;
    for (hsize_t y = 0; y < tiles_down; ++y) {
      offset[1] = y * rows;
      for (hsize_t x = 0; x < tiles_across; ++x, ++c) {
        offset[2] = x * cols;
        const std::vector<std::uint8_t>& bytes = data.chunks[c];
        if (bytes.empty()) continue;
        // Filter mask 0: every filter of the pipeline was applied.
        if (H5Dwrite_chunk(dataset.get(), H5P_DEFAULT, 0, offset.data(), bytes.size(),
                           bytes.data()) < 0) {
          Fail(path, "cannot write frame " + std::to_string(t) + " of dataset '" + name + "'");
        }
      }
    }
  }
}

struct CompressorDeleter {
  void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

// Whether the n > 0 bytes at p are all 0 (glibc's vectorised memcmp: p
// equals itself shifted by one byte, and starts with 0).
bool AllZero(const std::uint8_t* p, std::size_t n) {
  return p[0] == 0 && std::memcmp(p, p + 1, n - 1) == 0;
}

// Frames of `height` x `width` pixels of `pixel_bytes` bytes each, cut into
// tiles of `tile_rows` x `tile_cols` pixels, each compressed as HDF5's
// shuffle (for element_size > 1) and deflate filters would, tiles of zeros
// left empty.
CompressedDemoImages::Dataset CompressTiles(libdeflate_compressor* compressor,
                                            const std::uint8_t* data, std::size_t size, int frames,
                                            int height, int width, std::size_t pixel_bytes,
                                            int tile_rows, int tile_cols, const char* name) {
  const std::size_t frame_bytes = static_cast<std::size_t>(height) * width * pixel_bytes;
  if (size != static_cast<std::size_t>(frames) * frame_bytes) {
    throw std::invalid_argument("demos: " + std::string(name) + " holds " + std::to_string(size) +
                                " bytes, not " + std::to_string(frames) + " frames x " +
                                std::to_string(frame_bytes));
  }
  const int down = height / tile_rows, across = width / tile_cols;
  const std::size_t row_bytes = static_cast<std::size_t>(tile_cols) * pixel_bytes;
  const std::size_t tile_bytes = row_bytes * tile_rows;
  CompressedDemoImages::Dataset out;
  out.tile_rows = tile_rows;
  out.tile_cols = tile_cols;
  out.chunks.resize(static_cast<std::size_t>(frames) * down * across);
  const std::size_t bound = libdeflate_zlib_compress_bound(compressor, tile_bytes);
  const std::unique_ptr<std::uint8_t[]> tile(new std::uint8_t[tile_bytes]);
  const std::unique_ptr<std::uint8_t[]> scratch(new std::uint8_t[bound]);
  std::size_t c = 0;
  for (int t = 0; t < frames; ++t) {
    const std::uint8_t* frame = data + static_cast<std::size_t>(t) * frame_bytes;
    for (int y = 0; y < down; ++y) {
      for (int x = 0; x < across; ++x, ++c) {
        const std::uint8_t* corner = frame +
                                     static_cast<std::size_t>(y) * tile_rows * width * pixel_bytes +
                                     static_cast<std::size_t>(x) * row_bytes;
        const std::size_t stride = static_cast<std::size_t>(width) * pixel_bytes;
        bool zero = true;
        for (int r = 0; zero && r < tile_rows; ++r) zero = AllZero(corner + r * stride, row_bytes);
        if (zero) continue;
        for (int r = 0; r < tile_rows; ++r) {
          std::memcpy(tile.get() + r * row_bytes, corner + r * stride, row_bytes);
        }
        const std::size_t written =
            libdeflate_zlib_compress(compressor, tile.get(), tile_bytes, scratch.get(), bound);
        if (written == 0) {
          throw std::runtime_error("demos: libdeflate failed on " + std::string(name));
        }
        out.chunks[c].assign(scratch.get(), scratch.get() + written);
      }
    }
  }
  return out;
}

// Frames of `frame_bytes` bytes each, compressed one by one as HDF5's shuffle
// (for element_size > 1) and deflate filters would.
CompressedDemoImages::Dataset CompressFrames(libdeflate_compressor* compressor,
                                             const std::uint8_t* data, std::size_t size, int frames,
                                             int height, int width, std::size_t element_size,
                                             std::size_t pixel_bytes, const char* name) {
  const std::size_t frame_bytes = static_cast<std::size_t>(height) * width * pixel_bytes;
  if (size != static_cast<std::size_t>(frames) * frame_bytes) {
    throw std::invalid_argument("demos: " + std::string(name) + " holds " + std::to_string(size) +
                                " bytes, not " + std::to_string(frames) + " frames x " +
                                std::to_string(frame_bytes));
  }
  CompressedDemoImages::Dataset out;
  out.tile_rows = height;
  out.tile_cols = width;
  out.chunks.resize(frames);
  std::vector<std::uint8_t> shuffled(element_size > 1 ? frame_bytes : 0);
  const std::size_t bound = libdeflate_zlib_compress_bound(compressor, frame_bytes);
  // Not a vector: its zero-filling would cost as much as the compression.
  const std::unique_ptr<std::uint8_t[]> scratch(new std::uint8_t[bound]);
  for (int t = 0; t < frames; ++t) {
    const std::uint8_t* frame = data + static_cast<std::size_t>(t) * frame_bytes;
    if (element_size > 1) {
      // HDF5's shuffle: byte k of every element, for k = 0, 1, ...
      const std::size_t elements = frame_bytes / element_size;
      for (std::size_t k = 0; k < element_size; ++k) {
        std::uint8_t* to = shuffled.data() + k * elements;
        for (std::size_t e = 0; e < elements; ++e) to[e] = frame[e * element_size + k];
      }
      frame = shuffled.data();
    }
    const std::size_t written =
        libdeflate_zlib_compress(compressor, frame, frame_bytes, scratch.get(), bound);
    if (written == 0) throw std::runtime_error("demos: libdeflate failed on " + std::string(name));
    out.chunks[t].assign(scratch.get(), scratch.get() + written);
  }
  return out;
}

std::string ReadStringAttribute(hid_t object, const std::string& name, const std::string& where) {
  Handle attribute(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!attribute.ok()) Fail(where, "missing attribute '" + name + "'");
  Handle memory(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(memory.get(), H5T_VARIABLE);
  H5Tset_cset(memory.get(), H5T_CSET_UTF8);
  char* text = nullptr;
  if (H5Aread(attribute.get(), memory.get(), &text) < 0 || text == nullptr) {
    Fail(where, "cannot read string attribute '" + name + "'");
  }
  std::string value(text);
  H5free_memory(text);
  return value;
}

template <typename T>
std::vector<T> ReadDataset(hid_t group, const std::string& name, hid_t type,
                           std::vector<hsize_t>* dims, const std::string& where) {
  Handle dataset(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dataset.ok()) Fail(where, "missing dataset '" + name + "'");
  Handle space(H5Dget_space(dataset.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> d(std::max(rank, 0));
  H5Sget_simple_extent_dims(space.get(), d.data(), nullptr);
  hsize_t count = 1;
  for (const hsize_t x : d) count *= x;
  std::vector<T> data(count);
  if (count > 0 && H5Dread(dataset.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0) {
    Fail(where, "cannot read dataset '" + name + "'");
  }
  if (dims != nullptr) *dims = d;
  return data;
}

}  // namespace

std::string DemoTrajectory::GroupName() const {
  char name[64];
  std::snprintf(name, sizeof name, "task_%02d_start_%d", id.index, episode);
  return name;
}

CompressedDemoImages CompressDemoImages(const DemoTrajectory& t) {
  std::unique_ptr<libdeflate_compressor, CompressorDeleter> compressor(
      libdeflate_alloc_compressor(kDeflateLevel));
  if (compressor == nullptr) throw std::runtime_error("demos: cannot allocate a compressor");
  CompressedDemoImages images;
  images.main_rgb = CompressFrames(compressor.get(), t.main_rgb.data(), t.main_rgb.size(), t.frames,
                                   t.main_height, t.main_width, 1, 3, "main_rgb");
  images.wrist_rgb = CompressFrames(compressor.get(), t.wrist_rgb.data(), t.wrist_rgb.size(),
                                    t.frames, t.wrist_height, t.wrist_width, 1, 3, "wrist_rgb");
  // Black outside the robot: tiles of zeros cost a check instead of deflate's
  // pass over them (about half the robot-only images' compression time).
  const bool tiled =
      t.main_height % kRobotOnlyTileRows == 0 && t.main_width % kRobotOnlyTileCols == 0;
  images.main_robot_only_rgb = CompressTiles(
      compressor.get(), t.main_robot_only_rgb.data(), t.main_robot_only_rgb.size(), t.frames,
      t.main_height, t.main_width, 3, tiled ? kRobotOnlyTileRows : t.main_height,
      tiled ? kRobotOnlyTileCols : t.main_width, "main_robot_only_rgb");
  images.main_segmentation = CompressFrames(
      compressor.get(), reinterpret_cast<const std::uint8_t*>(t.main_segmentation.data()),
      t.main_segmentation.size() * sizeof(std::uint16_t), t.frames, t.main_height, t.main_width,
      sizeof(std::uint16_t), sizeof(std::uint16_t), "main_segmentation");
  return images;
}

DemoFileWriter::DemoFileWriter(const std::string& path, const DemoFileInfo& info)
    : path_(path), partial_(path + ".partial") {
  SilenceHdf5();
  std::filesystem::remove(partial_);
  {
    // The root group too is created without times (a file creation list is
    // a group creation list).
    const Handle properties = UntimedCreation(H5P_FILE_CREATE);
    file_ = H5Fcreate(partial_.c_str(), H5F_ACC_TRUNC, properties.get(), H5P_DEFAULT);
  }
  if (file_ < 0) Fail(partial_, "cannot create the file");
  const int schema = kSchemaVersion;
  WriteNumberAttribute(file_, "schema_version", H5T_NATIVE_INT, &schema, 1, partial_);
  WriteStringAttribute(file_, "category", info.category, partial_);
  WriteStringAttribute(file_, "split", SplitName(info.split), partial_);
  WriteStringAttribute(file_, "catalog_version", info.catalog_version, partial_);
  WriteStringAttribute(file_, "segments", info.segments_json, partial_);
}

DemoFileWriter::~DemoFileWriter() {
  if (file_ >= 0) H5Fclose(file_);
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(partial_, ec);
  }
}

void DemoFileWriter::Add(const DemoTrajectory& t, const CompressedDemoImages& images) {
  const std::string where = partial_ + ":" + t.GroupName();
  const Handle properties = UntimedCreation(H5P_GROUP_CREATE);
  Handle group(H5Gcreate2(file_, t.GroupName().c_str(), H5P_DEFAULT, properties.get(), H5P_DEFAULT),
               H5Gclose);
  if (!group.ok()) Fail(where, "cannot create the group (duplicate trajectory?)");
  const hid_t g = group.get();
  const hsize_t T = static_cast<hsize_t>(t.frames);
  const hsize_t mh = t.main_height, mw = t.main_width, wh = t.wrist_height, ww = t.wrist_width;
  WriteStringAttribute(g, "task_id", t.id.ToString(), where);
  WriteStringAttribute(g, "instruction", t.instruction, where);
  WriteStringAttribute(g, "outcome", t.success ? "success" : "failure", where);
  WriteStringAttribute(g, "final_state_hash", t.final_state_hash, where);
  WriteNumberAttribute(g, "seed", H5T_NATIVE_UINT64, &t.seed, 1, where);
  WriteNumberAttribute(g, "episode", H5T_NATIVE_INT, &t.episode, 1, where);
  WriteNumberAttribute(g, "physics_version", H5T_NATIVE_INT, &t.physics_version, 1, where);
  if (t.robot != "panda") WriteStringAttribute(g, "robot", t.robot, where);
  WriteNumberAttribute(g, "start_joint_positions", H5T_NATIVE_DOUBLE,
                       t.start_joint_positions.data(), t.start_joint_positions.size(), where);
  WriteCompressedDataset(g, "main_rgb", H5T_NATIVE_UINT8, 1, images.main_rgb, {T, mh, mw, 3},
                         where);
  WriteCompressedDataset(g, "wrist_rgb", H5T_NATIVE_UINT8, 1, images.wrist_rgb, {T, wh, ww, 3},
                         where);
  WriteCompressedDataset(g, "main_robot_only_rgb", H5T_NATIVE_UINT8, 1, images.main_robot_only_rgb,
                         {T, mh, mw, 3}, where);
  WriteCompressedDataset(g, "main_segmentation", H5T_NATIVE_UINT16, sizeof(std::uint16_t),
                         images.main_segmentation, {T, mh, mw}, where);
  WriteDataset(g, "joint_positions", H5T_NATIVE_DOUBLE, t.joint_positions, {T, 9}, where);
  WriteDataset(g, "joint_velocities", H5T_NATIVE_DOUBLE, t.joint_velocities, {T, 9}, where);
  WriteDataset(g, "actions", H5T_NATIVE_DOUBLE, t.actions, {T, static_cast<hsize_t>(t.action_size)},
               where);
  WriteDataset(g, "tcp_pose", H5T_NATIVE_DOUBLE, t.tcp_pose, {T, 7}, where);
  WriteDataset(g, "grasp", H5T_NATIVE_UINT8, t.grasp, {T}, where);
  WriteDataset(g, "reach", H5T_NATIVE_UINT8, t.reach, {T}, where);
  WriteDataset(g, "success", H5T_NATIVE_UINT8, t.success_flags, {T}, where);
}

void DemoFileWriter::Commit() {
  if (H5Fclose(file_) < 0) {
    file_ = -1;
    Fail(partial_, "closing the file failed");
  }
  file_ = -1;
  std::filesystem::rename(partial_, path_);
  committed_ = true;
}

std::vector<std::string> ListDemoTrajectories(const std::string& path) {
  SilenceHdf5();
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) Fail(path, "not a readable HDF5 file");
  hsize_t count = 0;
  H5Gget_num_objs(file.get(), &count);
  std::vector<std::string> names;
  for (hsize_t i = 0; i < count; ++i) {
    char name[256];
    if (H5Gget_objname_by_idx(file.get(), i, name, sizeof name) > 0) names.emplace_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

DemoTrajectory ReadDemoTrajectory(const std::string& path, const std::string& group_name,
                                  bool with_images) {
  SilenceHdf5();
  const std::string where = path + ":" + group_name;
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) Fail(path, "not a readable HDF5 file");
  Handle group(H5Gopen2(file.get(), group_name.c_str(), H5P_DEFAULT), H5Gclose);
  if (!group.ok()) Fail(where, "no such trajectory");
  const hid_t g = group.get();
  DemoTrajectory t;
  t.id = TaskId::Parse(ReadStringAttribute(g, "task_id", where));
  t.instruction = ReadStringAttribute(g, "instruction", where);
  t.success = ReadStringAttribute(g, "outcome", where) == "success";
  t.final_state_hash = ReadStringAttribute(g, "final_state_hash", where);
  {
    Handle a(H5Aopen(g, "seed", H5P_DEFAULT), H5Aclose);
    if (!a.ok() || H5Aread(a.get(), H5T_NATIVE_UINT64, &t.seed) < 0) Fail(where, "bad 'seed'");
    Handle b(H5Aopen(g, "episode", H5P_DEFAULT), H5Aclose);
    if (!b.ok() || H5Aread(b.get(), H5T_NATIVE_INT, &t.episode) < 0) Fail(where, "bad 'episode'");
    t.physics_version = 1;  // files from before the attribute
    if (H5Aexists(g, "physics_version") > 0) {
      Handle v(H5Aopen(g, "physics_version", H5P_DEFAULT), H5Aclose);
      if (!v.ok() || H5Aread(v.get(), H5T_NATIVE_INT, &t.physics_version) < 0) {
        Fail(where, "bad 'physics_version'");
      }
    }
    t.start_joint_positions.resize(9);
    Handle c(H5Aopen(g, "start_joint_positions", H5P_DEFAULT), H5Aclose);
    if (!c.ok() || H5Aread(c.get(), H5T_NATIVE_DOUBLE, t.start_joint_positions.data()) < 0) {
      Fail(where, "bad 'start_joint_positions'");
    }
  }
  std::vector<hsize_t> dims;
  t.actions = ReadDataset<double>(g, "actions", H5T_NATIVE_DOUBLE, &dims, where);
  t.frames = dims.empty() ? 0 : static_cast<int>(dims[0]);
  if (dims.size() == 2) t.action_size = static_cast<int>(dims[1]);
  if (H5Aexists(g, "robot") > 0) t.robot = ReadStringAttribute(g, "robot", where);
  t.joint_positions = ReadDataset<double>(g, "joint_positions", H5T_NATIVE_DOUBLE, nullptr, where);
  t.joint_velocities =
      ReadDataset<double>(g, "joint_velocities", H5T_NATIVE_DOUBLE, nullptr, where);
  t.tcp_pose = ReadDataset<double>(g, "tcp_pose", H5T_NATIVE_DOUBLE, nullptr, where);
  t.grasp = ReadDataset<std::uint8_t>(g, "grasp", H5T_NATIVE_UINT8, nullptr, where);
  t.reach = ReadDataset<std::uint8_t>(g, "reach", H5T_NATIVE_UINT8, nullptr, where);
  t.success_flags = ReadDataset<std::uint8_t>(g, "success", H5T_NATIVE_UINT8, nullptr, where);
  if (with_images) {
    t.main_rgb = ReadDataset<std::uint8_t>(g, "main_rgb", H5T_NATIVE_UINT8, &dims, where);
    if (dims.size() == 4) {
      t.main_height = static_cast<int>(dims[1]);
      t.main_width = static_cast<int>(dims[2]);
    }
    t.wrist_rgb = ReadDataset<std::uint8_t>(g, "wrist_rgb", H5T_NATIVE_UINT8, &dims, where);
    if (dims.size() == 4) {
      t.wrist_height = static_cast<int>(dims[1]);
      t.wrist_width = static_cast<int>(dims[2]);
    }
    t.main_robot_only_rgb =
        ReadDataset<std::uint8_t>(g, "main_robot_only_rgb", H5T_NATIVE_UINT8, nullptr, where);
    t.main_segmentation =
        ReadDataset<std::uint16_t>(g, "main_segmentation", H5T_NATIVE_UINT16, nullptr, where);
  }
  return t;
}

}  // namespace wiser::tasks
