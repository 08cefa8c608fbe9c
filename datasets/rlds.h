// The RLDS exporter (`wiser export --format rlds`): a TFDS dataset folder of
// TFRecord shards, one tf.train.Example per episode, with the steps fields
// RLDS defines, plus TFDS's dataset_info.json and features.json, which
// tfds.builder_from_directory (and so Octo's and OpenVLA's loaders) reads.
//
//   OUT/wiser_demos/1.0.0/dataset_info.json
//   OUT/wiser_demos/1.0.0/features.json
//   OUT/wiser_demos/1.0.0/wiser_demos-{split}.tfrecord-{i:05d}-of-{n:05d}
//
// A unit is one shard (--episodes-per-shard episodes of one split). Layout
// and field mapping in docs/datasets.md.
#pragma once

#include "datasets/exporter.h"

namespace wiser::datasets {

std::unique_ptr<DatasetExporter> MakeRldsExporter(const ExportOptions& options);

// The JPEG quality of the RLDS camera frames.
inline constexpr int kRldsJpegQuality = 95;

}  // namespace wiser::datasets
