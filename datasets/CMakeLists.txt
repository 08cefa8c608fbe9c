# wiser_datasets: the demonstration set in the formats training code reads
# (`wiser export`): LeRobot datasets (Parquet + mp4) and RLDS (TFRecord of
# tf.train.Example through protobuf, JPEG frames through OpenCV).
# Reads `wiser demos` files through wiser_tasks; links no simulator code at
# run time beyond that library. Parquet is written here (parquet_writer.h),
# its Thrift footer through libthrift; video through FFmpeg's libraries.
pkg_check_modules(THRIFT REQUIRED IMPORTED_TARGET thrift)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil libswscale)
# tf.train.Example (example.proto, TensorFlow's field numbers) for RLDS.
find_package(Protobuf REQUIRED)
protobuf_generate_cpp(EXAMPLE_PROTO_SOURCES EXAMPLE_PROTO_HEADERS example.proto)
add_library(wiser_datasets
  ${EXAMPLE_PROTO_SOURCES}
  demo_source.cc
  exporter.cc
  lerobot_features.cc
  lerobot_v21.cc
  lerobot_v30.cc
  parquet_writer.cc
  rlds.cc
  tfrecord_writer.cc
  video_writer.cc
)
target_include_directories(wiser_datasets PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(wiser_datasets
  PUBLIC wiser_tasks nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::THRIFT PkgConfig::LIBAV PkgConfig::HDF5 PkgConfig::DEFLATE
          protobuf::libprotobuf opencv::core opencv::imgproc opencv::imgcodecs)
wiser_headers(wiser_datasets)
